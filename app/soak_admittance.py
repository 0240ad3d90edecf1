"""The soak's random admittances: valid use, kept where stability was measured.

Each translational axis is drawn independently: ``D_d`` uniform in
``D_D_RANGE``, ``M_d = Lambda_b D_d`` with ``Lambda_b`` uniform in
``LAMBDA_B_RANGE``, ``K_d`` one of ``K_D_CHOICES`` (the same on the three
axes). z is judged by the controller's own measured envelope (the loop refuses
what lies outside it: the soak counts those as ``envelope_refusals``). The
controller has no measured envelope in x and y, so the x and y values are
redrawn until the x/y envelope ``XY_ENVELOPE`` (``studies.xy_envelope``: the
sweep's scenario and classifier along x and along y, free space) accepts them
by the controller's own rule (``controller.envelope``: every grid node around
the value stable), with the refusals beside the maps that name it
(``app.envelope_assets.MAP_REFUSALS``).
"""

from __future__ import annotations

import functools

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.envelope import AdmittanceEnvelope
from controller.errors import InvalidParameter

from app.envelope_assets import envelope_asset

#: The x/y envelope in ``assets/`` (written by ``uv run python -m studies.xy_envelope``).
XY_ENVELOPE = "envelope_xy.json"
#: Drawn desired damping [N s/m].
D_D_RANGE = (60.0, 600.0)
#: Drawn ``M_d / D_d`` [s].
LAMBDA_B_RANGE = (0.02, 0.2)
#: Drawn desired stiffness [N/m] (0 twice: free drag as often as both springs).
K_D_CHOICES = (0.0, 0.0, 200.0, 1000.0)
#: Redraws of x/y before giving up (an envelope that accepts nothing drawn is a bug to report).
MAX_REDRAWS = 200


@functools.lru_cache(maxsize=1)
def xy_envelope() -> AdmittanceEnvelope:
    """The measured x/y envelope (read once per process)."""
    envelope = envelope_asset(XY_ENVELOPE)
    if envelope is None:
        raise InvalidParameter(f"assets/{XY_ENVELOPE} is missing (written by "
                               "uv run python -m studies.xy_envelope)")
    if set(envelope.covers) != {"x", "y"}:
        raise InvalidParameter(f"assets/{XY_ENVELOPE} must cover x and y, covers {envelope.covers}")
    return envelope


def _draw(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    d = rng.uniform(*D_D_RANGE, 3)
    return d * rng.uniform(*LAMBDA_B_RANGE, 3), d


def random_admittance(rng: np.random.Generator) -> AdmittanceParameters:
    """One random admittance of valid use (module docstring)."""
    m, d = _draw(rng)
    k = float(rng.choice(K_D_CHOICES))
    envelope = xy_envelope()
    for _ in range(MAX_REDRAWS):
        params = AdmittanceParameters(M_d=m, D_d=d, K_d=np.full(3, k), M_rot=np.full(3, 0.15),
                                      D_rot=np.full(3, 1.5), K_rot=np.zeros(3))
        if envelope.verdict(params).accepted:
            return params
        m_xy, d_xy = _draw(rng)
        m[:2], d[:2] = m_xy[:2], d_xy[:2]
    raise InvalidParameter(f"no x/y admittance drawn with K_d = {k:g} N/m in {MAX_REDRAWS} tries "
                           f"lies in assets/{XY_ENVELOPE}: the soak's ranges and the map disagree")


__all__ = ["D_D_RANGE", "K_D_CHOICES", "LAMBDA_B_RANGE", "XY_ENVELOPE", "random_admittance",
           "xy_envelope"]
