"""The identified recipe's prior weight sigma_tau, chosen by cross-validation.

The joint inertial + friction fit (``fit.fit_observer_model``) is a MAP estimate
whose data rows weigh ``1 / sigma_tau`` against the nominal URDF's prior. The
data's misfit per independent sample (``fit.misfit_per_independent_sample``) is
the weight white noise of that size would earn; a misfit that the regressor's
columns can take up (a friction the model class lacks, the sensors' drift, on an
excitation whose accelerations barely excite an inertia) moves the parameters it
aliases into further than the data can support. Which weight generalises is
measured: the fit's structure (sign shape, ``v_s``, load joints) is fitted on the
first ``FIT_SHARE`` of the excitation at each ``FACTORS`` times the measured
misfit, and the weight whose model leaves the least torque on the rest (RMS over
the joints, ``residual.held_out_residual``) is the one the whole excitation is fitted
with. The held-out excitation of ``run_identification`` stays unseen.
"""

from __future__ import annotations

import logging

import numpy as np

from controller.identification import DynamicsLeastSquares, model_with_parameters
from controller.model import ArmModel

from .residual import held_out_residual

log = logging.getLogger(__name__)

#: The share of the fitted excitation the candidate weights are fitted on (the
#: rest grades them), and the candidates: these times the measured misfit.
FIT_SHARE = 2.0 / 3.0
FACTORS = tuple(float(f) for f in 2.0 ** np.arange(-2, 6))


def cross_validated_prior_weight(
    nominal: ArmModel, q, dq, ddq, tau, rigid, misfit: float, smoothing_velocity,
    sign_shape: str, load_dependent,
) -> tuple[float, dict]:
    """The sigma_tau [N m] of ``FACTORS * misfit`` whose fit on the first
    ``FIT_SHARE`` of the samples predicts the rest best; see the module docstring.

    Args:
        nominal: the nominal model (the prior).
        q, dq, ddq, tau: the processed excitation (N, n).
        rigid: the nominal rigid-body torque of the motion (N, n) [N m] (the
            load column's regressor, ``fit_observer_model``'s).
        misfit: the measured misfit per independent sample [N m].
        smoothing_velocity, sign_shape, load_dependent: the friction structure.

    Returns:
        The chosen sigma_tau [N m] and, per candidate (its value in N m, 4
        significant digits), the validation residual's RMS over the joints [N m].
    """
    k = int(FIT_SHARE * q.shape[0])
    fit, rest = slice(0, k), slice(k, None)
    scores = {}
    for factor in FACTORS:
        sigma = factor * misfit
        result = DynamicsLeastSquares(nominal, q[fit], dq[fit], ddq[fit], tau[fit],
                                      torque_noise_std=sigma, load_torque=rigid[fit]).fit(
            smoothing_velocity, sign_shape, load_dependent, consistent=True)
        arm = model_with_parameters(nominal, result.inertial)
        left = held_out_residual(arm, result.friction, q[rest], dq[rest], ddq[rest], tau[rest])
        scores[sigma] = float(np.sqrt(np.mean(np.square(left))))
    chosen = min(scores, key=scores.get)
    log.info("cross-validated sigma_tau %.3g N m (%.3g times the misfit): validation RMS %s N m",
             chosen, chosen / misfit, {f"{s:.3g}": round(v, 5) for s, v in scores.items()})
    return chosen, {f"{s:.4g}": v for s, v in scores.items()}


__all__ = ["FACTORS", "FIT_SHARE", "cross_validated_prior_weight"]
