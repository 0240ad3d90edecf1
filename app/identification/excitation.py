"""The identification experiment's motion: excitation trajectory and joint tracker.

Section 5.1 and footnote 2 of the paper: "the parameter identification
experiment is performed by controlling the manipulator to track predefined
trajectories via PID controller with joint position, velocity, and torque
recorded". ``ExcitationTrajectory`` is a seeded sum of sines per joint
around the arm's home pose (both velocity signs, inside the joint ranges, smooth
start and stop at rest); ``JointTracker`` is a motor-side PD with a
feedforward through the springs; ``record_excitation`` runs one on a plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.model import ArmModel, nominal_arm_model
from controller.robot import load_robot

#: Per arm, the tracker's motor-side PD gains and the excitation's total
#: amplitude per joint are the description's ``identification`` entries
#: (``assets/robots/<name>.json``; on the Gen3 about 15-25 rad/s on the links,
#: well damped on the rotors, speeds below ~0.6 rad/s).
EXCITATION_OMEGA_RANGE = (0.3, 1.1)  # [rad/s]
RAMP_S = 2.0  # smooth start and end [s]


@dataclass(frozen=True)
class ExcitationTrajectory:
    """Sum of sines per joint: ``q_d = q_c + w(t) sum_j a_ij sin(omega_ij t + phase_ij)``.

    ``w(t)`` ramps smoothly from 0 to 1 over ``ramp`` seconds at the start
    and back at the end, so the arm starts and stops at rest at ``q_c``.

    Attributes:
        center: q_c [rad] (n,).
        amplitude: a_ij [rad] (3, n).
        omega: omega_ij [rad/s] (3, n).
        phase: [rad] (3, n).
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
    def random(cls, duration: float, seed: int, robot="gen3") -> "ExcitationTrajectory":
        """Seeded sines around ``robot``'s home, of its ``identification.excitation_amplitude``."""
        r = load_robot(robot)
        rng = np.random.default_rng(seed)
        omega = rng.uniform(*EXCITATION_OMEGA_RANGE, (3, r.n_joints))
        phase = rng.uniform(0.0, 2.0 * np.pi, (3, r.n_joints))
        amplitude = np.tile(r.identification["excitation_amplitude"] / 3.0, (3, 1))
        return cls(np.array(r.home, dtype=float), amplitude, omega, phase, float(duration))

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

    def __init__(self, robot="gen3", arm: ArmModel | None = None) -> None:
        """The tracker of ``robot``: its nominal model, its description's
        ``identification.pd_stiffness`` / ``pd_damping`` and joint stiffness."""
        r = load_robot(robot)
        self.arm = arm or nominal_arm_model(r)
        self._data = self.arm.model.createData()
        self.kp = np.array(r.identification["pd_stiffness"])
        self.kd = np.array(r.identification["pd_damping"])
        self.k_f = np.array(r.joint_stiffness)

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
    """Track ``trajectory`` on ``plant`` from rest; returns arrays (N, n) q, dq, tau_t.

    The torque sensors are zeroed first, as on a real arm: held still at the
    centre ``q_c`` for ``zeroing_s`` [s], the mean of ``tau_t - G_nominal(q_c)``
    is taken off every returned torque (the sensors' bias, plus the nominal
    model's gravity error at ``q_c``; ``Simulation`` zeroes the same way at
    the same pose). ``zeroing_s=0``: raw readings.
    """
    tracker = tracker or JointTracker(plant.robot)
    meas = plant.reset(trajectory.sample(0.0)[0])
    q_c = trajectory.sample(0.0)[0]
    n_joints = q_c.size
    offset = np.zeros(n_joints)
    hold = int(round(zeroing_s / plant.dt))
    if hold:
        readings = np.empty((hold, n_joints))
        zero = np.zeros(n_joints)
        for k in range(hold):
            meas = plant.step(tracker.torque(q_c, zero, zero, meas.phi, meas.dphi))
            readings[k] = meas.tau_t
        model = tracker.arm.model
        gravity = pin.computeGeneralizedGravity(model, model.createData(), meas.q)
        # The second half: the hold's start-up transient has died out by then.
        offset = readings[hold // 2:].mean(axis=0) - gravity
    t0 = meas.t
    n = int(round(trajectory.duration / plant.dt))
    q, dq, tau = (np.empty((n, n_joints)) for _ in range(3))
    ticks = range(n)
    if progress:
        from tqdm import tqdm

        ticks = tqdm(ticks, desc="excitation", unit="tick", mininterval=0.5)
    for k in ticks:
        q_d, dq_d, ddq_d = trajectory.sample(meas.t - t0)
        meas = plant.step(tracker.torque(q_d, dq_d, ddq_d, meas.phi, meas.dphi))
        q[k], dq[k], tau[k] = meas.q, meas.dq, meas.tau_t - offset
    return q, dq, tau
