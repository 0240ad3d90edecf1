"""Rigid operational-space impedance (Hogan 1985; Khatib 1987), sent to the motors.

The Cartesian impedance as Franka's ``cartesian_impedance_example_controller``
and mjctrl's ``opspace`` write it, computed on the rigid model at the link
angles ``q`` and commanded as the motor torque, as if the joints were stiff::

    F   = K (x_d (-) x) + D (v_d - J th_dot) - f_d             task wrench at {E}
    tau = J^T F + C(q, dq) dq + g(q) + (I - J^T J#^T) tau_null
    tau_null = k_n (q_ref - q) - d_n th_dot

with ``K``, ``D`` per task axis from the admittance
(``controller.cartesian_baseline.task_gains``) and the damped pseudo-inverse
``J#``.  Of the two velocities a law that assumes stiff joints may read,
the damping takes the motor's ``th_dot`` (collocated with the torque): fed
from the link velocity ``dq`` through the springs it went unstable from
``D_d`` of about 100 N s/m on the default plant (docs/controllers.md).  It reads no force: the push acts on the arm, and the arm answers with
its spring-damper and its own inertia.  The joint springs and the motors'
inertia and friction are not in its model: on the flexible plant the rendered
stiffness is the series of ``K`` and the joints' compliance
``(K^-1 + J k_f^-1 J^T)^-1``, and static friction leaves a dead band.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .admittance import AdmittanceParameters
from .cartesian_baseline import CartesianBaseline, TaskSettings
from .control_law import Limitation
from .gains import VdcGains
from .model import ArmModel
from .validation import choice

#: The velocity the damping acts on: the motors' (collocated) or the links'.
DAMPING_VELOCITIES = ("motor", "link")

#: What this law does not render (``controller.control_law.Limitation``).
OPERATIONAL_SPACE_LIMITATIONS = (
    Limitation("M_d", "not rendered: the tool keeps the arm's own task-space inertia and the "
                      "rotors' reflected inertia (no force feedback, no inertia shaping)"),
    Limitation("M_rot", "not rendered: the arm's own rotational inertia (no force feedback)"),
    Limitation("f_e", "not read: the push acts on the arm through the spring-damper only"),
    Limitation("K_d", "blurred by the motors' full static friction (no torque loop, no "
                      "integral action); the spring acts on the link-side pose, so at rest the "
                      "joint springs do not add in series, but they shape the dynamics, which "
                      "the rigid model ignores"),
)


class OperationalSpaceImpedance(CartesianBaseline):
    """The rigid Cartesian impedance of the module docstring (``ControlLaw``).

    Args:
        arm, gains, admittance, task, dt: as ``CartesianBaseline`` (the shared
            limits, the admittance, orientation hold and posture settings, [s]).
        damping_velocity: one of ``DAMPING_VELOCITIES`` (module docstring).
    """

    name = "operational_space_impedance"
    limitations = OPERATIONAL_SPACE_LIMITATIONS

    def __init__(self, arm: ArmModel, gains: VdcGains, admittance: AdmittanceParameters,
                 task: TaskSettings | None = None, dt: float = 1e-3,
                 damping_velocity: str = "motor") -> None:
        super().__init__(arm, gains, admittance, task, dt)
        self.damping_velocity = choice(damping_velocity, "damping_velocity", DAMPING_VELOCITIES)

    def _torques(self, q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d, tau_t) -> np.ndarray:
        self.kinematics(q)
        v = dphi if self.damping_velocity == "motor" else dq
        self._measure_twist(v)
        self._twist_r[:3] = xd_dot
        self._twist_r[3:] = 0.0
        wrench = self._K * self.pose_error(x_d) + self._D * (self._twist_r - self._twist) - f_d
        tau = self.J.T @ wrench + pin.nonLinearEffects(self.model, self.data, q, dq)
        return tau + self.posture_torque(q, v)


__all__ = ["DAMPING_VELOCITIES", "OPERATIONAL_SPACE_LIMITATIONS", "OperationalSpaceImpedance"]
