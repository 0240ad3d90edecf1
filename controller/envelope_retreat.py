"""Where to retreat to when an admittance oscillates: the nearest admissible envelope node.

``nearest_admissible(envelope, params, up_to)`` returns ``params`` with the
translational M_d, D_d, K_d of every axis the envelope judges moved to the
nearest grid node that was stable in free space and against every surface up
to ``up_to`` [N/m] (``AdmittanceEnvelope.admissible`` uses the design
stiffness; a larger ``up_to`` asks for a node that also held against the
stiffer surfaces the sweep tried). An axis whose point is already on such a
node keeps its values.

"Nearest" is measured in grid steps: each coordinate of the envelope
(D_d, M_d/D_d, K_d/D_d, eq. 20) is turned into a fractional index of its
grid by linear interpolation, so one step of D_d (a factor 2) weighs as much
as one of M_d/D_d; a point outside the swept range is clipped to its edge.
A node sits on the grid exactly, so the envelope accepts it (its cell is
the node alone, ``controller.envelope``). With ``margin`` n > 0 only nodes
whose every grid neighbour up to n steps along any one coordinate was
stable too count (the stable set eroded by n steps; beyond the grid's edge
counts as stable): a node on the envelope's border was judged on the
sweep's small excitation, and may keep an oscillation already under way.
A node inside one of the envelope's refusals (``controller.envelope_refusal``)
counts as unstable. Pure: no state.
"""

from __future__ import annotations

import numpy as np

from .admittance import AdmittanceParameters
from .envelope import AXES, AdmittanceEnvelope
from .errors import InvalidParameter


def _stable_up_to(envelope: AdmittanceEnvelope, axis: str, up_to: float,
                  margin: int = 0) -> np.ndarray:
    env = envelope.axes[axis]
    use = env.stiffness <= up_to
    ok = np.all(env.verdict[use] == "stable", axis=0) & ~envelope.refused_nodes(axis)
    if margin > 0:
        from scipy import ndimage

        cross = ndimage.generate_binary_structure(ok.ndim, 1)
        ok = ndimage.binary_erosion(ok, cross, iterations=margin, border_value=1)
    return ok


def _fractional_index(grid: np.ndarray, x: float) -> float:
    return float(np.interp(x, grid, np.arange(len(grid), dtype=float)))


def nearest_admissible(envelope: AdmittanceEnvelope, params: AdmittanceParameters,
                       up_to: float | None = None, margin: int = 0) -> AdmittanceParameters | None:
    """``params`` moved to the nearest node stable up to ``up_to`` [N/m] on
    every judged axis, ``margin`` grid steps inside the stable set (module
    docstring); None when an axis has no such node.

    ``up_to`` None: the envelope's design stiffness.
    """
    if not isinstance(envelope, AdmittanceEnvelope):
        raise InvalidParameter(f"expected AdmittanceEnvelope, got {type(envelope).__name__}")
    if not isinstance(params, AdmittanceParameters):
        raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
    up_to = envelope.design_stiffness if up_to is None else float(up_to)
    if isinstance(margin, bool) or not isinstance(margin, (int, np.integer)) or margin < 0:
        raise InvalidParameter(f"margin must be a whole number of grid steps >= 0, got {margin!r}")
    M, D, K = (np.array(v, dtype=float).reshape(3) for v in (params.M_d, params.D_d, params.K_d))
    for axis in envelope.covers:
        env, i = envelope.axes[axis], AXES.index(axis)
        ok = _stable_up_to(envelope, axis, up_to, int(margin))
        if not ok.any():
            return None
        grids = (env.D_d, env.Lambda_b, env.Lambda_a)
        point = np.array([_fractional_index(g, x) for g, x in zip(grids, env.ratios(params))])
        nodes = np.argwhere(ok)
        best = nodes[np.argmin(np.sum((nodes - point) ** 2, axis=1))]
        if np.allclose(best, point, atol=1e-9):
            continue  # already on an admissible node
        d, lb, la = (float(g[j]) for g, j in zip(grids, best))
        D[i], M[i], K[i] = d, lb * d, la * d
    return params.replace(M_d=M, D_d=D, K_d=K)


def retreat_description(before: AdmittanceParameters, after: AdmittanceParameters) -> str:
    """"z M/D/K 2.5/25/1500 -> 10/100/2000" for the axes that changed."""
    parts = []
    for i, axis in enumerate(AXES):
        old = (before.M_d[i], before.D_d[i], before.K_d[i])
        new = (after.M_d[i], after.D_d[i], after.K_d[i])
        if not np.allclose(old, new):
            parts.append(f"{axis} M/D/K {'/'.join(f'{v:.4g}' for v in old)} -> "
                         f"{'/'.join(f'{v:.4g}' for v in new)}")
    return ", ".join(parts) or "unchanged"


__all__ = ["nearest_admissible", "retreat_description"]
