"""Identify the observer's model on the plant: friction (eq. 8) and inertia.

Section 5.1 and footnote 2 of the paper: "the parameter identification
experiment is performed by controlling the manipulator to track predefined
trajectories via PID controller with joint position, velocity, and torque
recorded", then least squares.  Here:

1. The plant (model error and sensor noise as configured, by default ON)
   tracks a sum of sines per joint around ``GEN3_HOME`` (moderate speed,
   both velocity signs, inside the joint ranges, smooth start from rest)
   with a motor-side PD plus a feedforward through the springs
   (``phi_d = q_d + tau_ff / k_f`` with the *nominal* inverse dynamics).
2. ``q, dq, tau_t`` (the noisy joint torque sensors) are recorded at 1 kHz.
3. Offline, all signals get the same zero-phase low-pass (non-causal is fine
   here) and ``ddq`` is the Savitzky-Golay derivative of ``dq``.
4. ``controller.identification.DynamicsLeastSquares`` fits the inertial and
   friction parameters in one regularised least squares.  The friction
   *structure* (the smoothing speed ``v_s`` of the Coulomb sign, per joint,
   and its shape, tanh or saturated-linear) is chosen by the fit residual
   over a grid (``fit_observer_model``).  On this plant the saturated shape
   wins: MuJoCo's ``frictionloss`` is a soft constraint, a steep damper that
   saturates at ``f_c``, and a held arm spends its time in that creep regime.

The result is written to ``assets/observer_model.json`` and read back by
``load_observer_model`` (experiments, dashboard).  The observer never sees
the plant's true parameters; the ground truth is used here only to *report*
how close the identified gravity is.

File format (``FORMAT``), all arrays per joint 1..7:

* ``friction``: ``viscous`` [N m s/rad], ``coulomb`` [N m],
  ``smoothing_velocity`` [rad/s] (``controller.observer.JointFriction``).
* ``inertial_parameters``: 7 rows of pinocchio's 10 dynamic parameters of
  each joint body, ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz,
  I_zz]`` in the joint frame, inertia about the joint origin
  [kg, kg m, kg m^2] (joint 7 carries the bracelet and the gripper).
* ``nominal_inertial_parameters``: the same for the nominal URDF.
* ``fit``: residual RMS per joint [N m] with the identified and with the
  nominal model (no friction), regressor rank, physical consistency per body
  (pseudo-inertia positive definite; not enforced, the regularisation keeps
  the bodies near nominal and M(q) positive definite), and the friction
  structure selection.
* ``validation``: gravity torque error against the plant's truth at random
  poses [N m] (reporting only).
* ``provenance``: the command, seed, duration, plant settings and
  excitation that produced the file (no date, so reruns are byte-identical).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from scipy import signal

from app.paths import asset_path
from controller.errors import InvalidParameter, VdcError
from controller.identification import (
    DynamicsFit,
    DynamicsLeastSquares,
    model_with_parameters,
    nominal_parameters,
    physically_consistent,
)
from controller.model import GEN3_HOME, GEN3_JOINT_STIFFNESS, ArmModel, nominal_arm_model
from controller.observer import SIGN_SHAPES, JointFriction

log = logging.getLogger(__name__)

FORMAT = "vdc-lab observer model 1"
DEFAULT_MODEL_PATH = asset_path("observer_model.json")
PARAMETER_ORDER = ("m", "m*cx", "m*cy", "m*cz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")

#: Motor-side PD gains [N m/rad], [N m s/rad]: about 15-25 rad/s on the
#: links, well damped on the rotors (I_m ~ 0.2-0.3 kg m^2).
PD_STIFFNESS = np.array([600.0, 600.0, 400.0, 400.0, 150.0, 150.0, 100.0])
PD_DAMPING = np.array([60.0, 60.0, 40.0, 40.0, 15.0, 15.0, 10.0])
#: Excitation: per joint, three sines of these total amplitudes [rad] (the
#: speed stays below ~0.6 rad/s, the joint limits 2/4/6 far away).
EXCITATION_AMPLITUDE = np.array([0.6, 0.5, 0.6, 0.5, 0.7, 0.6, 0.8])
EXCITATION_OMEGA_RANGE = (0.3, 1.1)  # [rad/s]
RAMP_S = 2.0  # smooth start and end [s]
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


@dataclass(frozen=True)
class ExcitationTrajectory:
    """Sum of sines per joint: ``q_d = q_c + w(t) sum_j a_ij sin(omega_ij t + phase_ij)``.

    ``w(t)`` ramps smoothly from 0 to 1 over ``ramp`` seconds at the start
    and back at the end, so the arm starts and stops at rest at ``q_c``.

    Attributes:
        center: q_c [rad] (7,).
        amplitude: a_ij [rad] (3, 7).
        omega: omega_ij [rad/s] (3, 7).
        phase: [rad] (3, 7).
        duration: [s].
        ramp: [s].
    """

    center: np.ndarray
    amplitude: np.ndarray
    omega: np.ndarray
    phase: np.ndarray
    duration: float
    ramp: float = RAMP_S

    @classmethod
    def random(cls, duration: float, seed: int, center=GEN3_HOME) -> "ExcitationTrajectory":
        rng = np.random.default_rng(seed)
        omega = rng.uniform(*EXCITATION_OMEGA_RANGE, (3, 7))
        phase = rng.uniform(0.0, 2.0 * np.pi, (3, 7))
        amplitude = np.tile(EXCITATION_AMPLITUDE / 3.0, (3, 1))
        return cls(np.array(center, dtype=float), amplitude, omega, phase, float(duration))

    def _window(self, t: float) -> tuple[float, float, float]:
        """w, dw/dt, d2w/dt2 of the smooth (cosine) ramp."""
        r = self.ramp
        if t <= 0.0 or t >= self.duration:
            return 0.0, 0.0, 0.0
        if t < r:
            s, sign = t, 1.0
        elif t > self.duration - r:
            s, sign = self.duration - t, -1.0
        else:
            return 1.0, 0.0, 0.0
        k = np.pi / r
        c, sn = np.cos(k * s), np.sin(k * s)
        return 0.5 - 0.5 * c, sign * 0.5 * k * sn, 0.5 * k * k * c

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d [rad], dq_d [rad/s], ddq_d [rad/s^2] at ``t`` [s]."""
        arg = self.omega * t + self.phase
        s = (self.amplitude * np.sin(arg)).sum(0)
        ds = (self.amplitude * self.omega * np.cos(arg)).sum(0)
        dds = -(self.amplitude * self.omega**2 * np.sin(arg)).sum(0)
        w, dw, ddw = self._window(t)
        return self.center + w * s, w * ds + dw * s, w * dds + 2 * dw * ds + ddw * s

    def to_dict(self) -> dict:
        return {
            "center_rad": self.center.tolist(),
            "amplitude_rad": self.amplitude.tolist(),
            "omega_rad_s": self.omega.tolist(),
            "phase_rad": self.phase.tolist(),
            "duration_s": self.duration,
            "ramp_s": self.ramp,
        }


class JointTracker:
    """Motor-side PD with a feedforward through the joint springs (footnote 2).

    ``tau = tau_ff + K_p (phi_d - phi) + K_d (dphi_d - dphi)`` with
    ``tau_ff = M ddq_d + C dq_d + G`` of the nominal model at the desired
    state and ``phi_d = q_d + tau_ff / k_f`` (eq. 6 at the desired link
    torque).  Also used to *hold* the arm at a pose (``q_d`` constant).
    """

    def __init__(
        self,
        arm: ArmModel | None = None,
        stiffness: np.ndarray = PD_STIFFNESS,
        damping: np.ndarray = PD_DAMPING,
        joint_stiffness: np.ndarray = GEN3_JOINT_STIFFNESS,
    ) -> None:
        self.arm = arm or nominal_arm_model()
        self._data = self.arm.model.createData()
        self.kp = np.asarray(stiffness, dtype=float)
        self.kd = np.asarray(damping, dtype=float)
        self.k_f = np.asarray(joint_stiffness, dtype=float)

    def torque(self, q_d, dq_d, ddq_d, phi, dphi) -> np.ndarray:
        """Motor torque [N m] for the desired link state and the motor encoders."""
        tau_ff = pin.rnea(self.arm.model, self._data, q_d, dq_d, ddq_d)
        phi_d = q_d + tau_ff / self.k_f
        return tau_ff + self.kp * (phi_d - phi) + self.kd * (dq_d - dphi)


def record_excitation(
    plant,
    trajectory: ExcitationTrajectory,
    tracker: JointTracker | None = None,
    progress: bool = False,
):
    """Track ``trajectory`` on ``plant`` from rest; returns arrays (N, 7) q, dq, tau_t."""
    tracker = tracker or JointTracker()
    meas = plant.reset(trajectory.sample(0.0)[0])
    n = int(round(trajectory.duration / plant.dt))
    q, dq, tau = (np.empty((n, 7)) for _ in range(3))
    ticks = range(n)
    if progress:
        from tqdm import tqdm

        ticks = tqdm(ticks, desc="excitation", unit="tick", mininterval=0.5)
    for k in ticks:
        q_d, dq_d, ddq_d = trajectory.sample(meas.t)
        meas = plant.step(tracker.torque(q_d, dq_d, ddq_d, meas.phi, meas.dphi))
        q[k], dq[k], tau[k] = meas.q, meas.dq, meas.tau_t
    return q, dq, tau


def process(q, dq, tau, dt: float = 1e-3, cutoff_hz: float = PROCESS_CUTOFF_HZ,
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


def fit_observer_model(
    nominal: ArmModel, q, dq, ddq, tau, torque_noise_std: float = 0.1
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

    coarse = np.asarray(SMOOTHING_CANDIDATES)
    step = coarse[1] / coarse[0]
    fits, summary = {}, {}
    for shape in SIGN_SHAPES:
        best = best_of(np.repeat(coarse[:, None], nominal.nv, axis=1), shape)
        best = best_of(best[None, :] * step ** np.linspace(-1.0, 1.0, 9)[:, None], shape)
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


def _gravity_validation(plant, arm: ArmModel, nominal: ArmModel, seed: int, n: int = 40) -> dict:
    """RMS gravity-torque error [N m] vs the plant's truth at random poses."""
    rng = np.random.default_rng(seed + 1)
    d_id, d_nom = arm.model.createData(), nominal.model.createData()
    err_id, err_nom = [], []
    for _ in range(n):
        q = GEN3_HOME + rng.uniform(-0.6, 0.6, 7)
        plant.reset(q)
        truth = plant.gravity_torque()
        err_id.append(pin.computeGeneralizedGravity(arm.model, d_id, q) - truth)
        err_nom.append(pin.computeGeneralizedGravity(nominal.model, d_nom, q) - truth)
    rms = lambda e: np.sqrt(np.mean(np.square(e), axis=0)).tolist()  # noqa: E731
    return {
        "poses": n,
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
            (``noise_seed``); the plant's model error keeps its own seed.
        plant_parameters: ``PlantParameters``; the defaults (model error and
            noise on) if None.
        command: the command line to record as provenance.
        progress: show a progress bar (tqdm).
    """
    from app.plant import Gen3Plant, load_default_plant_parameters

    if not (np.isfinite(duration_s) and duration_s >= 10.0):
        raise InvalidParameter(f"duration_s must be >= 10 s, got {duration_s!r}")
    params = plant_parameters if plant_parameters is not None else load_default_plant_parameters()
    params = replace(params, noise_seed=int(seed), obstacle_enabled=False)
    trajectory = ExcitationTrajectory.random(duration_s, seed)
    plant = Gen3Plant(params, q0=trajectory.sample(0.0)[0])
    nominal = nominal_arm_model()
    log.info("excitation: %.0f s on the plant (model_error=%s, torque noise %.3g N m)",
             duration_s, params.model_error, params.torque_sensor_noise)
    q, dq, tau = record_excitation(plant, trajectory, progress=progress)
    if np.abs(dq).max() > 1.2:
        log.warning("excitation reached %.2f rad/s", np.abs(dq).max())
    qs, dqs, ddqs, taus = process(q, dq, tau, plant.dt)
    best, selection = fit_observer_model(nominal, qs, dqs, ddqs, taus)
    arm = model_with_parameters(nominal, best.inertial)
    document = _document(best, nominal, params, trajectory, duration_s, seed, command)
    document["fit"]["friction_structure_selection"] = selection
    document["validation"] = _gravity_validation(plant, arm, nominal, seed)
    return IdentificationResult(fit=best, arm=arm, document=document)


def _document(fit: DynamicsFit, nominal: ArmModel, params, trajectory, duration_s, seed, command):
    plant_settings = params.to_dict()
    # The observer must not know the plant's friction or inertia: record only
    # the settings that define the experiment, not the true values.
    provenance_plant = {
        k: plant_settings[k]
        for k in ("model_error", "model_error_seed", "noise_seed", "torque_sensor_noise",
                  "physics_substeps")
    }
    return {
        "format": FORMAT,
        "about": (
            "Fixed model of the generalized-momentum observer (eqs. 8, 14-17): link-side "
            "friction and inertial parameters identified by least squares on plant data "
            "(section 5.1, footnote 2). See app/identify.py for the fields."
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
            "function": f"app.tools.identify.run_identification(duration_s={duration_s}, seed={seed})",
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


def save_observer_model(result: IdentificationResult, path: str | Path | None = None) -> Path:
    """Write ``result.document`` as JSON (default ``assets/observer_model.json``)."""
    path = Path(path) if path is not None else DEFAULT_MODEL_PATH
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_dumps(_rounded(result.document)) + "\n")
    return path


def _dumps(obj: Any, indent: str = "") -> str:
    """JSON with one line per list of numbers (readable, diff-friendly)."""
    inner = indent + "  "
    if isinstance(obj, dict):
        items = [f"{inner}{json.dumps(k)}: {_dumps(v, inner)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(obj, list) and any(isinstance(v, (list, dict)) for v in obj):
        return "[\n" + ",\n".join(inner + _dumps(v, inner) for v in obj) + "\n" + indent + "]"
    return json.dumps(obj)


def _rounded(obj: Any) -> Any:
    # 12 significant digits: stable text across platforms, far below the
    # identification's own uncertainty.
    if isinstance(obj, float):
        return float(f"{obj:.12g}")
    if isinstance(obj, dict):
        return {k: _rounded(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_rounded(v) for v in obj]
    return obj


def load_observer_model(path: str | Path | None = None) -> tuple[ArmModel, JointFriction]:
    """The observer's model: (ArmModel with identified inertia, JointFriction).

    Args:
        path: JSON written by ``vdc-lab identify``; ``assets/observer_model.json``
            by default.

    Raises:
        VdcError: the file is missing, malformed or of another format.
    """
    path = Path(path) if path is not None else DEFAULT_MODEL_PATH
    try:
        doc = json.loads(path.read_text())
    except OSError as exc:
        raise InvalidParameter(
            f"cannot read the observer model {path}: {exc} (run `vdc-lab identify`)"
        ) from exc
    except json.JSONDecodeError as exc:
        raise InvalidParameter(f"{path} is not valid JSON: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InvalidParameter(f"{path} is not a '{FORMAT}' file")
    try:
        friction = JointFriction.from_dict(doc["friction"])
        pi = np.asarray(doc["inertial_parameters"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise InvalidParameter(f"{path}: malformed observer model: {exc}") from exc
    return model_with_parameters(nominal_arm_model(), pi), friction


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


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    sys.exit(main())
