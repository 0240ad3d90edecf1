"""The identified recipe's prior weight sigma_tau, chosen by cross-validation
with the one-standard-error rule.

The joint inertial + friction fit (``fit.fit_observer_model``) is a MAP estimate
whose data rows weigh ``1 / sigma_tau`` against the nominal URDF's prior. The
data's misfit per independent sample (``fit.misfit_per_independent_sample``) is
the weight white noise of that size would earn; a misfit that the regressor's
columns can take up (a friction the model class lacks, the sensors' drift, on an
excitation whose accelerations barely excite an inertia) moves the parameters it
aliases into further than the data can support. Which weight generalises is
measured: the fit's structure (sign shape, ``v_s``, load joints) is fitted on the
first ``FIT_SHARE`` of the excitation at each ``FACTORS`` times the measured
misfit, and each candidate's model is graded by the torque it leaves on the rest
(RMS over the samples and joints, ``residual.held_out_torque_left``).

The rule is the one-standard-error rule of cross-validation (Breiman, Friedman,
Olshen and Stone, *Classification and Regression Trees*, 1984, sec. 3.4.3;
Hastie, Tibshirani and Friedman, *The Elements of Statistical Learning*, 2nd ed.,
2009, sec. 7.10): among the candidates whose validation RMS is within one
standard error of the least, take the most regularised one, the largest
sigma_tau (the most prior). Differences below what the validation data resolve
then do not pull the inertia away from the URDF. The standard error
(``rms_standard_error``) counts the validation residual's correlation in time as
``misfit_per_independent_sample`` does: the per-sample squared residual (mean
over the joints) holds ``N / tau_int`` independent samples (``tau_int`` its
integrated autocorrelation time, ``residual.autocorrelation_time``); the standard
error of its mean, by the delta method, gives the RMS's. The whole excitation is
then fitted with the chosen weight; the held-out excitation of
``run_identification`` stays unseen.
"""

from __future__ import annotations

import logging

import numpy as np

from controller.errors import InvalidParameter
from controller.identification import DynamicsLeastSquares, model_with_parameters
from controller.model import ArmModel

from .residual import autocorrelation_time, held_out_torque_left

log = logging.getLogger(__name__)

#: The share of the fitted excitation the candidate weights are fitted on (the
#: rest grades them), and the candidates: these times the measured misfit.
FIT_SHARE = 2.0 / 3.0
FACTORS = tuple(float(f) for f in 2.0 ** np.arange(-2, 6))
#: What the shipped models record as the rule (``fit.friction_structure_selection``).
RULE = ("one standard error (Breiman et al. 1984; Hastie, Tibshirani and Friedman 2009, "
        "sec. 7.10): the largest sigma_tau whose validation RMS is within one standard "
        "error of the least")


def rms_standard_error(left: np.ndarray) -> tuple[float, float]:
    """The RMS over samples and joints of ``left`` (N, n) [N m] and its standard
    error [N m], the samples correlated in time.

    ``e_t``, the mean over the joints of ``left_t ** 2``, has the mean ``RMS ** 2``;
    its standard error is ``std(e) sqrt(tau_int / N)`` (``tau_int`` its integrated
    autocorrelation time, at least 1), and the RMS's ``SE(mean e) / (2 RMS)``.
    """
    left = np.asarray(left, dtype=float)
    if left.ndim != 2 or left.shape[0] < 3:
        raise InvalidParameter(f"need a residual of shape (N >= 3, n), got {left.shape}")
    e = np.mean(left ** 2, axis=1)
    rms = float(np.sqrt(e.mean()))
    tau_int = max(1.0, float(autocorrelation_time(e[:, None])[0]))
    se_mean = float(np.std(e, ddof=1)) * np.sqrt(tau_int / e.size)
    return rms, (se_mean / (2.0 * rms) if rms > 0.0 else 0.0)


def one_standard_error_choice(scores: dict, standard_errors: dict):
    """The key of ``scores`` (candidate sigma_tau -> validation RMS) the rule
    picks: the largest whose score is at most the least plus the least's
    standard error (``standard_errors``, same keys). Keys compare as floats."""
    if not scores or set(scores) != set(standard_errors):
        raise InvalidParameter(f"need the same non-empty candidates in scores and standard "
                               f"errors, got {sorted(scores)} and {sorted(standard_errors)}")
    least = min(scores, key=scores.get)
    threshold = scores[least] + standard_errors[least]
    return max((s for s, v in scores.items() if v <= threshold), key=float)


def cross_validated_prior_weight(
    nominal: ArmModel, q, dq, ddq, tau, rigid, misfit: float, smoothing_velocity,
    sign_shape: str, load_dependent,
) -> tuple[float, dict]:
    """The sigma_tau [N m] of ``FACTORS * misfit`` the one-standard-error rule picks
    from the fits on the first ``FIT_SHARE`` of the samples graded on the rest;
    see the module docstring.

    Args:
        nominal: the nominal model (the prior).
        q, dq, ddq, tau: the processed excitation (N, n).
        rigid: the nominal rigid-body torque of the motion (N, n) [N m] (the
            load column's regressor, ``fit_observer_model``'s).
        misfit: the measured misfit per independent sample [N m].
        smoothing_velocity, sign_shape, load_dependent: the friction structure.

    Returns:
        The chosen sigma_tau [N m] and a record: per candidate (its value in N m,
        4 significant digits) the validation RMS over the joints
        (``validation_rms_Nm``) and its standard error
        (``validation_standard_error_Nm``); the least's candidate (``least_Nm``),
        the threshold (``threshold_Nm``: the least plus its standard error) and
        the ``rule``.
    """
    k = int(FIT_SHARE * q.shape[0])
    fit, rest = slice(0, k), slice(k, None)
    scores, errors = {}, {}
    for factor in FACTORS:
        sigma = factor * misfit
        result = DynamicsLeastSquares(nominal, q[fit], dq[fit], ddq[fit], tau[fit],
                                      torque_noise_std=sigma, load_torque=rigid[fit]).fit(
            smoothing_velocity, sign_shape, load_dependent, consistent=True)
        arm = model_with_parameters(nominal, result.inertial)
        left = held_out_torque_left(arm, result.friction, q[rest], dq[rest], ddq[rest],
                                    tau[rest])
        scores[sigma], errors[sigma] = rms_standard_error(left)
    chosen = one_standard_error_choice(scores, errors)
    least = min(scores, key=scores.get)
    log.info("cross-validated sigma_tau %.3g N m (%.3g times the misfit; the least %.3g N m, "
             "one standard error %.3g N m): validation RMS %s N m", chosen, chosen / misfit,
             least, errors[least], {f"{s:.3g}": round(v, 5) for s, v in scores.items()})
    return chosen, {
        "validation_rms_Nm": {f"{s:.4g}": v for s, v in scores.items()},
        "validation_standard_error_Nm": {f"{s:.4g}": v for s, v in errors.items()},
        "least_Nm": least, "threshold_Nm": scores[least] + errors[least], "rule": RULE,
    }


__all__ = ["FACTORS", "FIT_SHARE", "RULE", "cross_validated_prior_weight",
           "one_standard_error_choice", "rms_standard_error"]
