"""Identify the observer's model on the plant: friction (eq. 8) and inertia.

``vdc-lab identify`` runs the excitation of ``app.identification.excitation`` on the
plant (model error and sensor noise as configured, by default on), records
``q, dq, tau_t`` at 1 kHz, filters them offline (zero-phase low-pass,
Savitzky-Golay ``ddq``) and fits the inertial and friction parameters in one
regularised least squares (``controller.identification``). The friction
*structure* (per-joint sign smoothing ``v_s`` and its shape, tanh or
saturated-linear) is chosen by the fit residual over a grid. The result is
written with ``app.observer_model.save_observer_model`` (format described
there). The plant's true parameters are used only to *report* how close the
identified gravity is.
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy import signal

from app.observer_model import FORMAT, PARAMETER_ORDER, save_observer_model
from app.plant import CONTROL_PERIOD
from controller.identification import (
    DynamicsFit,
    DynamicsLeastSquares,
    identify_friction,
    model_with_parameters,
    nominal_parameters,
    physically_consistent,
)
from controller.model import ArmModel, nominal_arm_model
from controller.robot import load_robot
from controller.observer import SIGN_SHAPES, JointFriction, smoothed_sign
from controller.validation import finite_number

from .excitation import (PD_DAMPING, PD_STIFFNESS, RAMP_S, ZEROING_S, ExcitationTrajectory,
                         record_excitation)

log = logging.getLogger(__name__)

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



def process(q, dq, tau, dt: float = CONTROL_PERIOD, cutoff_hz: float = PROCESS_CUTOFF_HZ,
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


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """What ``run_identification`` found.

    Attributes:
        fit: the least-squares result (inertial parameters, friction, RMS).
        arm: the nominal model with the identified inertial parameters.
        document: the JSON document written by ``save_observer_model``.
    """

    fit: DynamicsFit
    arm: ArmModel
    document: dict

    @property
    def friction(self) -> JointFriction:
        return self.fit.friction


def smoothing_candidates(min_smoothing: float = 0.0) -> np.ndarray:
    """``SMOOTHING_CANDIDATES`` at or above ``min_smoothing`` [rad/s] (at least one)."""
    grid = np.asarray(SMOOTHING_CANDIDATES)
    kept = grid[grid >= min_smoothing]
    return kept if kept.size else grid[-1:]


def velocity_quantum(q: np.ndarray, dt: float = CONTROL_PERIOD) -> float:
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


def fit_observer_model(
    nominal: ArmModel, q, dq, ddq, tau, torque_noise_std: float = 0.1,
    min_smoothing: float = 0.0,
) -> tuple[DynamicsFit, dict]:
    """Joint inertial + friction fit; friction structure chosen by residual.

    For each sign shape of ``SIGN_SHAPES``: each candidate ``v_s`` of
    ``SMOOTHING_CANDIDATES`` is fitted for all joints at once, each joint
    keeps the ``v_s`` with its smallest residual, that choice is refined
    within one candidate step, and the shape is fitted with that vector.
    The shape with the smaller total residual wins.  ``torque_noise_std``
    [N m] weighs the data against the nominal prior (``identify_dynamics``).
    Returns the fit and a summary of the structure selection.
    """
    problem = DynamicsLeastSquares(nominal, q, dq, ddq, tau, torque_noise_std=torque_noise_std)
    fit = problem.fit

    def best_of(candidates: np.ndarray, shape: str) -> np.ndarray:
        # candidates: (n_candidates, 7); per joint the row with least residual.
        residuals = [fit(vs, shape).residual_rms for vs in candidates]
        return candidates[np.argmin(np.array(residuals), axis=0), np.arange(candidates.shape[1])]

    coarse = smoothing_candidates(min_smoothing)
    step = SMOOTHING_CANDIDATES[1] / SMOOTHING_CANDIDATES[0]
    fits, summary = {}, {}
    for shape in SIGN_SHAPES:
        best = best_of(np.repeat(coarse[:, None], nominal.nv, axis=1), shape)
        best = best_of(np.maximum(best[None, :] * step ** np.linspace(-1.0, 1.0, 9)[:, None],
                                  min_smoothing), shape)
        fits[shape] = fit(best, shape)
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
    nominal: ArmModel, q, dq, ddq, tau, min_smoothing: float = 0.0
) -> tuple[JointFriction, dict]:
    """The "nominal_inertia" observer recipe: eq. 8 fitted on ``tau - RNEA_nominal(q, dq, ddq)``.

    Section 5.1: the dynamics come from the vendor (here the nominal URDF)
    and only the friction is identified, by least squares
    (``controller.identification.identify_friction``). Sign shape and per-joint
    ``v_s`` are chosen by residual over ``SMOOTHING_CANDIDATES`` as in
    ``fit_observer_model``. Returns the friction and a summary.
    """
    data = nominal.model.createData()
    tau_model = np.array([pin.rnea(nominal.model, data, q[k], dq[k], ddq[k])
                          for k in range(q.shape[0])])
    left = tau - tau_model

    def residual(fr: JointFriction) -> np.ndarray:
        sign = smoothed_sign(dq, 1.0 / fr.smoothing_velocity, fr.sign_shape)
        return np.sqrt(np.mean((left - fr.viscous * dq - fr.coulomb * sign) ** 2, axis=0))

    best, summary = {}, {}
    for shape in SIGN_SHAPES:
        grid = smoothing_candidates(min_smoothing)
        fits = [identify_friction(q, dq, tau, tau_model, smoothing_velocity=vs, sign_shape=shape)
                for vs in grid]
        res = np.array([residual(fr) for fr in fits])
        vs = grid[np.argmin(res, axis=0)]
        best[shape] = identify_friction(q, dq, tau, tau_model, smoothing_velocity=vs,
                                        sign_shape=shape)
        summary[shape] = {"smoothing_velocity": vs.tolist(),
                          "residual_rms": residual(best[shape]).tolist()}
    chosen = min(best, key=lambda k: float(np.sum(np.square(summary[k]["residual_rms"]))))
    summary["chosen"] = chosen
    log.info("nominal_inertia recipe: %s sign, residual RMS %s N m", chosen,
             np.round(summary[chosen]["residual_rms"], 3))
    return best[chosen], summary


def _gravity_validation(plant, arm: ArmModel, nominal: ArmModel, seed: int, n: int = 40,
                        zeroed: bool = False) -> dict:
    """RMS gravity-torque error [N m] vs the plant's truth at random poses.

    ``zeroed``: the torque sensors were zeroed at ``GEN3_HOME``
    (``record_excitation``), so a model's gravity is only defined up to its
    value there, and what is graded is the change ``G(q) - G(GEN3_HOME)``
    against the truth's.
    """
    rng = np.random.default_rng(seed + 1)
    d_id, d_nom = arm.model.createData(), nominal.model.createData()

    def gravities(q):
        plant.reset(q)
        return (pin.computeGeneralizedGravity(arm.model, d_id, q).copy(),
                pin.computeGeneralizedGravity(nominal.model, d_nom, q).copy(),
                plant.gravity_torque())

    home = load_robot("gen3").home  # the identification runs on the Gen3
    g_id0, g_nom0, truth0 = gravities(home) if zeroed else (0.0, 0.0, 0.0)
    err_id, err_nom = [], []
    for _ in range(n):
        g_id, g_nom, truth = gravities(home + rng.uniform(-0.6, 0.6, len(home)))
        err_id.append((g_id - g_id0) - (truth - truth0))
        err_nom.append((g_nom - g_nom0) - (truth - truth0))
    rms = lambda e: np.sqrt(np.mean(np.square(e), axis=0)).tolist()  # noqa: E731
    return {
        "poses": n,
        "relative_to": "GEN3_HOME (the torque-sensor zeroing pose)" if zeroed else "absolute",
        "gravity_error_rms_identified_Nm": rms(err_id),
        "gravity_error_rms_nominal_Nm": rms(err_nom),
    }


def run_identification(
    duration_s: float = 60.0,
    seed: int = 0,
    plant_parameters=None,
    command: str | None = None,
    progress: bool = False,
) -> IdentificationResult:
    """Run the excitation on the plant and fit the observer's model.

    Args:
        duration_s: excitation length [s] (>= 10).
        seed: seed of the excitation trajectory and of the sensor noise
            (``simulation.noise_seed``); the plant's model error keeps its own seed.
        plant_parameters: ``PlantParameters``; the defaults (model error and
            noise on) if None.
        command: the command line to record as provenance.
        progress: show a progress bar (tqdm).
    """
    from app.plant import Gen3Plant, load_default_plant_parameters

    duration_s = finite_number(duration_s, "duration_s [s]", 10.0)
    params = plant_parameters if plant_parameters is not None else load_default_plant_parameters()
    params = params.replace(simulation=params.simulation.replace(noise_seed=int(seed)),
                            obstacle=params.obstacle.replace(enabled=False))
    trajectory = ExcitationTrajectory.random(duration_s, seed)
    plant = Gen3Plant(params, q0=trajectory.sample(0.0)[0])
    nominal = nominal_arm_model()
    log.info("excitation: %.0f s on the plant (model_error=%s, torque noise %.3g N m)",
             duration_s, params.model_error.enabled, params.torque_sensors.noise)
    # Ideal sensors have no bias to zero (and the zeroing would only move the
    # nominal model's gravity error at q_c into the data).
    zeroing_s = 0.0 if params.simulation.ideal_sensors else ZEROING_S
    q, dq, tau = record_excitation(plant, trajectory, progress=progress, zeroing_s=zeroing_s)
    if np.abs(dq).max() > 1.2:
        log.warning("excitation reached %.2f rad/s", np.abs(dq).max())
    qs, dqs, ddqs, taus = process(q, dq, tau, plant.dt)
    quantum = velocity_quantum(q, plant.dt)
    log.info("encoder velocity quantum %.3g rad/s (smallest v_s tried)", quantum)
    # The joint fit keeps the full grid: with v_s held above the quantum the
    # inertial block absorbed the friction misfit (a negative link-3 mass on
    # the default plant); only the paper recipe's friction gets the floor.
    best, selection = fit_observer_model(nominal, qs, dqs, ddqs, taus)
    paper_friction, paper_selection = fit_friction_on_nominal(nominal, qs, dqs, ddqs, taus,
                                                              min_smoothing=quantum)
    arm = model_with_parameters(nominal, best.inertial)
    document = _document(best, nominal, params, trajectory, duration_s, seed, command)
    document["friction_nominal_inertia"] = paper_friction.to_dict()
    document["fit"]["friction_structure_selection"] = selection
    document["fit"]["friction_nominal_inertia_selection"] = paper_selection
    document["validation"] = _gravity_validation(plant, arm, nominal, seed,
                                                 zeroed=zeroing_s > 0)
    document["provenance"]["torque_zeroing_s"] = zeroing_s
    document["provenance"]["processing"]["velocity_quantum_rad_s"] = quantum
    return IdentificationResult(fit=best, arm=arm, document=document)


def _document(fit: DynamicsFit, nominal: ArmModel, params, trajectory, duration_s, seed, command):
    plant_settings = params.to_dict()
    # The observer must not know the plant's friction or inertia: record only
    # the settings that define the experiment, not the true values.
    provenance_plant = {
        "model_error": {k: plant_settings["model_error"][k] for k in ("enabled", "seed")},
        "simulation": plant_settings["simulation"],
        "torque_sensors": {"noise": plant_settings["torque_sensors"]["noise"]},
    }
    return {
        "format": FORMAT,
        "about": (
            "Fixed model of the generalized-momentum observer (eqs. 8, 14-17): link-side "
            "friction and inertial parameters identified by least squares on plant data "
            "(section 5.1, footnote 2). See app/observer_model.py for the fields."
        ),
        "units": {
            "friction.viscous": "N m s/rad",
            "friction.coulomb": "N m",
            "friction.smoothing_velocity": "rad/s, per joint (sign(dq) ~ tanh(dq / v_s) or "
            "clip(dq / v_s, -1, 1), per friction.sign_shape)",
            "inertial_parameters": "per joint body, pinocchio order "
            + ", ".join(PARAMETER_ORDER)
            + " in the joint frame, inertia about the joint origin [kg, kg m, kg m^2]",
            "residual_rms": "N m",
        },
        "friction": fit.friction.to_dict(),
        "inertial_parameters": fit.inertial.tolist(),
        "nominal_inertial_parameters": nominal_parameters(nominal).tolist(),
        "fit": {
            "residual_rms_identified": fit.residual_rms.tolist(),
            "residual_rms_nominal_no_friction": fit.nominal_residual_rms.tolist(),
            "regressor_rank": fit.rank,
            "physically_consistent": physically_consistent(fit.inertial).tolist(),
        },
        "provenance": {
            "command": command or f"vdc-lab identify --seed {seed}",
            "function": ("app.identification.run_identification("
                         f"duration_s={duration_s}, seed={seed})"),
            "seed": seed,
            "duration_s": duration_s,
            "plant": provenance_plant,
            "controller": {
                "pd_stiffness_Nm_rad": PD_STIFFNESS.tolist(),
                "pd_damping_Nms_rad": PD_DAMPING.tolist(),
            },
            "processing": {
                "lowpass_hz": PROCESS_CUTOFF_HZ,
                "savgol_window_s": SAVGOL_WINDOW_S,
                "decimate": DECIMATE,
                "trim_s": RAMP_S,
                "smoothing_candidates_rad_s": [SMOOTHING_CANDIDATES[0], SMOOTHING_CANDIDATES[-1],
                                               len(SMOOTHING_CANDIDATES)],
            },
            "excitation": trajectory.to_dict(),
        },
    }


def main(argv: list[str] | None = None) -> int:
    """``vdc-lab identify [--out FILE] [--seed N] [--duration S]``."""
    parser = argparse.ArgumentParser(prog="vdc-lab identify", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None,
                        help="JSON file (default assets/observer_model.json)")
    parser.add_argument("--seed", type=int, default=0, help="excitation and noise seed (default 0)")
    parser.add_argument("--duration", type=float, default=60.0,
                        help="excitation length [s] (default 60)")
    args = parser.parse_args(argv)
    parts = ["vdc-lab identify", f"--seed {args.seed}"]
    if args.duration != 60.0:
        parts.append(f"--duration {args.duration:g}")
    if args.out is not None:
        parts.append(f"--out {args.out}")
    result = run_identification(args.duration, args.seed, command=" ".join(parts), progress=True)
    path = save_observer_model(result, args.out)
    fr = result.friction
    print(f"wrote {path}")
    print("viscous [N m s/rad]:", np.round(fr.viscous, 3).tolist())
    print("coulomb [N m]:      ", np.round(fr.coulomb, 3).tolist())
    print(f"sign: {fr.sign_shape}, v_s [rad/s]:", np.round(fr.smoothing_velocity, 6).tolist())
    print("residual RMS [N m]: ", np.round(result.fit.residual_rms, 3).tolist())
    val = result.document["validation"]
    for which in ("identified", "nominal"):
        rms = np.round(val[f"gravity_error_rms_{which}_Nm"], 3).tolist()
        print(f"gravity error RMS [N m] {which}:", rms)
    return 0


__all__ = ["IdentificationResult", "fit_observer_model", "main", "process", "run_identification"]
