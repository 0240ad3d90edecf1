"""The identification experiment's motion: excitation trajectory and joint tracker.

Section 5.1 and footnote 2 of the paper: "the parameter identification
experiment is performed by controlling the manipulator to track predefined
trajectories via PID controller with joint position, velocity, and torque
recorded". ``ExcitationTrajectory`` is a seeded sum of sines per joint
around ``GEN3_HOME`` (both velocity signs, inside the joint ranges, smooth
start and stop at rest); ``JointTracker`` is a motor-side PD with a
feedforward through the springs; ``record_excitation`` runs one on a plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.model import ArmModel, nominal_arm_model
from controller.robot import load_robot

#: The identification runs on the Gen3 (``vdc-lab identify``).
_GEN3 = load_robot("gen3")
N_JOINTS = _GEN3.n_joints

#: Motor-side PD gains [N m/rad], [N m s/rad]: about 15-25 rad/s on the
#: links, well damped on the rotors (I_m ~ 0.2-0.3 kg m^2).
PD_STIFFNESS = np.array([600.0, 600.0, 400.0, 400.0, 150.0, 150.0, 100.0])
PD_DAMPING = np.array([60.0, 60.0, 40.0, 40.0, 15.0, 15.0, 10.0])
#: Excitation: per joint, three sines of these total amplitudes [rad] (the
#: speed stays below ~0.6 rad/s, the joint limits 2/4/6 far away).
EXCITATION_AMPLITUDE = np.array([0.6, 0.5, 0.6, 0.5, 0.7, 0.6, 0.8])
EXCITATION_OMEGA_RANGE = (0.3, 1.1)  # [rad/s]
RAMP_S = 2.0  # smooth start and end [s]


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
    def random(cls, duration: float, seed: int, center=_GEN3.home) -> "ExcitationTrajectory":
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
        joint_stiffness: np.ndarray = _GEN3.joint_stiffness,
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


#: Torque-sensor zeroing before the excitation [s]: held at rest at q_c.
ZEROING_S = 0.5


def record_excitation(
    plant,
    trajectory: ExcitationTrajectory,
    tracker: JointTracker | None = None,
    progress: bool = False,
    zeroing_s: float = ZEROING_S,
):
    """Track ``trajectory`` on ``plant`` from rest; returns arrays (N, 7) q, dq, tau_t.

    The torque sensors are zeroed first, as on a real arm: held still at the
    centre ``q_c`` for ``zeroing_s`` [s], the mean of ``tau_t - G_nominal(q_c)``
    is taken off every returned torque (the sensors' bias, plus the nominal
    model's gravity error at ``q_c``; ``Simulation`` zeroes the same way at
    the same pose). ``zeroing_s=0``: raw readings.
    """
    tracker = tracker or JointTracker()
    meas = plant.reset(trajectory.sample(0.0)[0])
    q_c = trajectory.sample(0.0)[0]
    offset = np.zeros(N_JOINTS)
    hold = int(round(zeroing_s / plant.dt))
    if hold:
        readings = np.empty((hold, N_JOINTS))
        zero = np.zeros(N_JOINTS)
        for k in range(hold):
            meas = plant.step(tracker.torque(q_c, zero, zero, meas.phi, meas.dphi))
            readings[k] = meas.tau_t
        model = tracker.arm.model
        gravity = pin.computeGeneralizedGravity(model, model.createData(), meas.q)
        # The second half: the hold's start-up transient has died out by then.
        offset = readings[hold // 2:].mean(axis=0) - gravity
    t0 = meas.t
    n = int(round(trajectory.duration / plant.dt))
    q, dq, tau = (np.empty((n, N_JOINTS)) for _ in range(3))
    ticks = range(n)
    if progress:
        from tqdm import tqdm

        ticks = tqdm(ticks, desc="excitation", unit="tick", mininterval=0.5)
    for k in ticks:
        q_d, dq_d, ddq_d = trajectory.sample(meas.t - t0)
        meas = plant.step(tracker.torque(q_d, dq_d, ddq_d, meas.phi, meas.dphi))
        q[k], dq[k], tau[k] = meas.q, meas.dq, meas.tau_t - offset
    return q, dq, tau
