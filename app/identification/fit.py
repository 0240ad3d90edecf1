"""The identification's offline part: processing, the friction fits, their validation.

Everything here works on recorded arrays ``q, dq, tau_t`` only (no plant):
the zero-phase processing of ``process``, the joint inertial + friction fit
(``fit_observer_model``, the "identified" recipe), the friction fitted on the
nominal rigid-body model (``fit_friction_on_nominal``, the "nominal_inertia"
recipe), each for one friction model class of ``FRICTION_MODELS`` (eq. 8, or
the load-dependent Coulomb level), graded by ``residual.held_out_residual``
(the torque a fitted model leaves unexplained on data it was not fitted on).
"""

from __future__ import annotations

import logging

import numpy as np
from scipy import signal

from controller.identification import (DynamicsFit, DynamicsLeastSquares, identify_friction,
                                       model_with_parameters, regressor_rows)
from controller.model import ArmModel
from controller.observer import SIGN_SHAPES, JointFriction, ObserverParameters

from .excitation import RAMP_S
from .prior_weight import cross_validated_prior_weight
from .residual import autocorrelation_time, rigid_body_torque

log = logging.getLogger(__name__)

#: The sample period of the recorded data [s]: the observer's (the 1 kHz loop).
SAMPLE_PERIOD = ObserverParameters.dt
#: Offline processing: zero-phase low-pass [Hz], Savitzky-Golay window [s],
#: decimation of the fit (samples are correlated at 1 kHz anyway).
#: 60 Hz keeps the sharp friction transitions at velocity reversals (a
#: lower cut-off smears them and the fit residual doubles); dq comes from the
#: encoders without noise and the torque noise is unbiased.
PROCESS_CUTOFF_HZ = 60.0
SAVGOL_WINDOW_S = 0.015
DECIMATE = 8
#: Coulomb sign smoothings v_s [rad/s] tried by the fit, per joint.  A
#: regularised Coulomb friction creeps like a steep damper f_c v / v_s below
#: v_s, with a v_s that differs per joint (the plant's: 3e-5 .. 1e-2 rad/s).
SMOOTHING_CANDIDATES = tuple(float(v) for v in np.geomspace(1e-5, 3e-2, 24))
#: The sigma_tau [N m] of the joint fit's structure scan (linear fits), before the
#: data's own misfit is measured (``misfit_per_independent_sample``).
SCAN_TORQUE_NOISE_STD = 0.1



def process(q, dq, tau, dt: float = SAMPLE_PERIOD, cutoff_hz: float = PROCESS_CUTOFF_HZ,
            decimate: int = DECIMATE, trim_s: float = RAMP_S):
    """Zero-phase filtering and differentiation, then trimming and decimation.

    The same 4th-order Butterworth (forward-backward) on q, dq and tau keeps
    them in phase; ``ddq`` is the Savitzky-Golay (cubic) derivative of the
    filtered ``dq``.  ``trim_s`` [s] is cut at both ends (start-up ramp and
    filter edges).  Returns q, dq, ddq, tau (M, 7).
    """
    sos = signal.butter(4, cutoff_hz, fs=1.0 / dt, output="sos")
    qf = signal.sosfiltfilt(sos, q, axis=0)
    dqf = signal.sosfiltfilt(sos, dq, axis=0)
    tauf = signal.sosfiltfilt(sos, tau, axis=0)
    window = int(round(SAVGOL_WINDOW_S / dt)) | 1
    ddq = signal.savgol_filter(dqf, window, 3, deriv=1, delta=dt, axis=0)
    trim = int(round(trim_s / dt))
    sl = slice(trim, q.shape[0] - trim, decimate)
    return qf[sl], dqf[sl], ddq[sl], tauf[sl]


def smoothing_candidates(min_smoothing: float = 0.0) -> np.ndarray:
    """``SMOOTHING_CANDIDATES`` at or above ``min_smoothing`` [rad/s] (at least one)."""
    grid = np.asarray(SMOOTHING_CANDIDATES)
    kept = grid[grid >= min_smoothing]
    return kept if kept.size else grid[-1:]


def velocity_quantum(q: np.ndarray, dt: float = SAMPLE_PERIOD) -> float:
    """The smallest velocity step the encoders resolve [rad/s]: the smallest
    non-zero change of ``q`` between ticks over ``dt`` (0 for smooth data).

    A sign smoothing ``v_s`` below it would flip the observer's Coulomb term
    on single encoder counts, so the fit keeps ``v_s`` at or above it.
    """
    steps = np.abs(np.diff(q, axis=0)).ravel()
    steps = steps[steps > 0.0]
    if steps.size == 0:
        return 0.0
    # Counts: steps cluster at multiples of the resolution; smooth data has none.
    smallest = float(np.percentile(steps, 0.1))
    return smallest / dt if np.mean(np.isclose(steps % smallest, 0.0, atol=1e-3 * smallest)
                                    | np.isclose(steps % smallest, smallest,
                                                 atol=1e-3 * smallest)) > 0.9 else 0.0


def misfit_per_joint(residual: np.ndarray) -> np.ndarray:
    """The sigma_tau [N m] each joint's residual (column of ``residual`` (N, n))
    supports: its RMS times the square root of its integrated autocorrelation
    time (``autocorrelation_time``).

    The least squares weighs N rows as N independent errors of ``sigma_tau``;
    a residual correlated over ``tau_int`` samples holds about ``N / tau_int``
    independent ones, so the same total weight on N rows is
    ``rms * sqrt(tau_int)`` per row. White sensor noise gives its own RMS (the
    data then outweigh the nominal prior); a systematic misfit the model class
    lacks (a friction ripple, the sensors' drift) gives a large one (the prior
    then keeps what the data cannot tell apart from it).
    """
    residual = np.asarray(residual, dtype=float)
    rms = np.sqrt(np.mean(residual ** 2, axis=0))
    return rms * np.sqrt(autocorrelation_time(residual))


def misfit_per_independent_sample(residual: np.ndarray) -> float:
    """The RMS over the joints of ``misfit_per_joint(residual)`` [N m]: one
    sigma_tau for all joints."""
    return float(np.sqrt(np.mean(misfit_per_joint(residual) ** 2)))


def fit_observer_model(
    nominal: ArmModel, q, dq, ddq, tau, torque_noise_std: float | None = None,
    min_smoothing: float = 0.0, load_dependent: bool = False,
) -> tuple[DynamicsFit, dict]:
    """Joint inertial + friction fit; friction structure chosen by residual.

    ``load_dependent``: the friction class with the Coulomb level
    ``f_c + mu |tau_t|`` (``JointFriction.load``), else eq. 8; its load
    column holds the nominal rigid-body torque of the measured motion, not
    the measured torque (``controller.identification.identify_friction``).

    For each sign shape of ``SIGN_SHAPES``: each candidate ``v_s`` of
    ``SMOOTHING_CANDIDATES`` is fitted for all joints at once, each joint
    keeps the ``v_s`` with its smallest residual (linear fits), that choice is
    refined within one candidate step, and the shape is fitted with that vector
    over physical bodies only (log-Cholesky, ``DynamicsLeastSquares.fit``).
    The shape with the smaller total residual wins.  ``torque_noise_std``
    [N m] weighs the data against the nominal prior (``identify_dynamics``);
    None: from the data, the multiple of the misfit the scan's best linear fit
    (at ``SCAN_TORQUE_NOISE_STD``) leaves (``misfit_per_independent_sample``)
    the one-standard-error rule picks by cross-validation on the excitation
    (``prior_weight.cross_validated_prior_weight``).
    Returns the fit and a summary of the structure selection (and of the weight's).
    """
    rows = regressor_rows(nominal, q, dq, ddq)
    rigid = rigid_body_torque(nominal, q, dq, ddq)

    def problem_at(sigma: float) -> DynamicsLeastSquares:
        return DynamicsLeastSquares(nominal, q, dq, ddq, tau, torque_noise_std=sigma,
                                    regressor=rows, load_torque=rigid)

    problem = problem_at(SCAN_TORQUE_NOISE_STD if torque_noise_std is None else torque_noise_std)

    def best_of(candidates: np.ndarray, shape: str) -> np.ndarray:
        # candidates: (n_candidates, 7); per joint the row with least residual.
        residuals = [problem.fit(vs, shape, load_dependent).residual_rms for vs in candidates]
        return candidates[np.argmin(np.array(residuals), axis=0), np.arange(candidates.shape[1])]

    coarse = smoothing_candidates(min_smoothing)
    step = SMOOTHING_CANDIDATES[1] / SMOOTHING_CANDIDATES[0]
    structure = {}
    for shape in SIGN_SHAPES:
        best = best_of(np.repeat(coarse[:, None], nominal.nv, axis=1), shape)
        structure[shape] = best_of(np.maximum(best[None, :] * step ** np.linspace(-1.0, 1.0, 9)
                                              [:, None], min_smoothing), shape)
    summary = {}
    if torque_noise_std is None:
        linear = {shape: problem.fit(vs, shape, load_dependent) for shape, vs in structure.items()}
        shape = min(linear, key=lambda k: float(np.sum(linear[k].residual_rms ** 2)))
        arm = model_with_parameters(nominal, linear[shape].inertial)
        misfit = misfit_per_independent_sample(
            tau - rigid_body_torque(arm, q, dq, ddq) - linear[shape].friction.torque(dq, rigid))
        torque_noise_std, record = cross_validated_prior_weight(
            nominal, q, dq, ddq, tau, rigid, misfit, structure[shape], shape, load_dependent)
        log.info("measured misfit %.3g N m, cross-validated sigma_tau %.3g N m", misfit,
                 torque_noise_std)
        summary["misfit_per_independent_sample_Nm"] = misfit
        summary.update({f"prior_weight_{key}": value for key, value in record.items()})
        problem = problem_at(torque_noise_std)
    summary["torque_noise_std_Nm"] = torque_noise_std
    fits = {}
    for shape, best in structure.items():
        # The scan keeps the linear solve (fast); the chosen structure is fitted over
        # physical bodies only (``DynamicsLeastSquares.fit(consistent=True)``).
        fits[shape] = problem.fit(best, shape, load_dependent, consistent=True)
        summary[shape] = {
            "smoothing_velocity": best.tolist(),
            "residual_rms": fits[shape].residual_rms.tolist(),
        }
        log.info("%s sign, v_s %s rad/s: residual RMS %s N m", shape,
                 np.array2string(best, precision=2), np.round(fits[shape].residual_rms, 3))
    chosen = min(fits, key=lambda k: float(np.sum(fits[k].residual_rms ** 2)))
    summary["chosen"] = chosen
    return fits[chosen], summary


def fit_friction_on_nominal(
    nominal: ArmModel, q, dq, ddq, tau, min_smoothing: float = 0.0, load_dependent: bool = False,
) -> tuple[JointFriction, dict]:
    """The "nominal_inertia" observer recipe: the friction fitted on
    ``tau - RNEA_nominal(q, dq, ddq)``.

    Section 5.1: the dynamics come from the vendor (here the nominal URDF)
    and only the friction is identified, by least squares
    (``controller.identification.identify_friction``). Sign shape and per-joint
    ``v_s`` are chosen by residual over ``SMOOTHING_CANDIDATES`` as in
    ``fit_observer_model`` (``load_dependent`` as there). Returns the
    friction and a summary.
    """
    tau_model = rigid_body_torque(nominal, q, dq, ddq)
    left = tau - tau_model

    def residual(fr: JointFriction) -> np.ndarray:
        return np.sqrt(np.mean((left - fr.torque(dq, tau)) ** 2, axis=0))

    best, summary = {}, {}
    for shape in SIGN_SHAPES:
        grid = smoothing_candidates(min_smoothing)
        fits = [identify_friction(q, dq, tau, tau_model, smoothing_velocity=vs, sign_shape=shape,
                                  load_dependent=load_dependent, load_torque=tau_model)
                for vs in grid]
        res = np.array([residual(fr) for fr in fits])
        vs = grid[np.argmin(res, axis=0)]
        best[shape] = identify_friction(q, dq, tau, tau_model, smoothing_velocity=vs,
                                        sign_shape=shape, load_dependent=load_dependent,
                                        load_torque=tau_model)
        summary[shape] = {"smoothing_velocity": vs.tolist(),
                          "residual_rms": residual(best[shape]).tolist()}
    chosen = min(best, key=lambda k: float(np.sum(np.square(summary[k]["residual_rms"]))))
    summary["chosen"] = chosen
    log.info("nominal_inertia recipe: %s sign, residual RMS %s N m", chosen,
             np.round(summary[chosen]["residual_rms"], 3))
    return best[chosen], summary


#: ``load_joints``: the share of the excitation fitted (the rest validates), and
#: how much smaller a joint's validation residual must be for it to keep ``mu``.
SELECTION_FIT_SHARE = 2.0 / 3.0
SELECTION_MARGIN = 0.01


def load_joints(nominal: ArmModel, q, dq, ddq, tau, friction: JointFriction) -> np.ndarray:
    """Which joints' friction the load term describes better than eq. 8 (mask (n,)).

    Model selection on the fitting data alone: eq. 8 and the load-dependent
    class, with the sign structure of ``friction`` (eq. 8's chosen fit), are
    fitted on the nominal rigid-body residual of the first
    ``SELECTION_FIT_SHARE`` of the samples; a joint keeps ``mu`` where the load
    class leaves a residual at least ``SELECTION_MARGIN`` smaller on the rest.
    Where the load torque barely varies, ``mu`` and ``f_c`` cannot be told
    apart, and ``mu`` would fit another effect the class lacks (a position
    ripple, the sign's shape at reversals) instead of the load.
    """
    tau_model = rigid_body_torque(nominal, q, dq, ddq)
    k = int(SELECTION_FIT_SHARE * q.shape[0])
    fit, rest = slice(0, k), slice(k, None)
    structure = dict(smoothing_velocity=friction.smoothing_velocity, sign_shape=friction.sign_shape)
    residual = {}
    for load in (False, True):
        fr = identify_friction(q[fit], dq[fit], tau[fit], tau_model[fit], load_dependent=load,
                               load_torque=tau_model[fit], **structure)
        left = tau[rest] - tau_model[rest] - fr.torque(dq[rest], tau[rest])
        residual[load] = np.sqrt(np.mean(left ** 2, axis=0))
    mask = residual[True] < (1.0 - SELECTION_MARGIN) * residual[False]
    log.info("load term kept on joints %s (validation RMS eq. 8 %s, load %s N m)",
             (np.flatnonzero(mask) + 1).tolist(), np.round(residual[False], 3),
             np.round(residual[True], 3))
    return mask
