"""Passivity-based impedance of a flexible-joint arm with joint-torque feedback (DLR).

Albu-Schaeffer, Ott and Hirzinger, IJRR 26(1), 2007; Ott, Albu-Schaeffer,
Kugi and Hirzinger, T-RO 24(2), 2008. Two loops:

* the joint-torque feedback of ``controller.torque_feedback``: the motors
  behave as ``B_th th_ddot + tau_J = u`` with a smaller apparent inertia and
  less friction;
* the impedance on the motor side, at the static-equivalent link position
  ``q_bar(th)``, the solution of ``k (th - q_bar) = g(q_bar)`` (a few
  fixed-point steps ``q_bar <- th - k^-1 g(q_bar)`` from the last tick's)::

      u = J(q_bar)^T (K (x_d (-) x(q_bar)) + D (v_d - J(q_bar) th_dot) - f_d)
          + g(q_bar) + (I - J^T J#^T) (k_n (q_ref - q_bar) - d_n th_dot)

  Only motor quantities are fed back (collocated), and gravity is
  compensated on ``q_bar``: that keeps the closed loop passive.

It reads no force: the arm keeps its own inertia (with the rotors' reduced to
``B_th``), and the joint springs stay in series with ``K`` (at rest
``q - q_bar = k^-1 J^T f``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .admittance import AdmittanceParameters
from .cartesian_baseline import CartesianBaseline, TaskSettings
from .control_law import Limitation
from .gains import VdcGains
from .model import ArmModel
from .torque_feedback import JointTorqueFeedback, TorqueFeedbackSettings

#: Fixed-point steps of ``q_bar`` per tick (warm-started; the map contracts by
#: about ``|dg/dq| / k``, under 0.01 on the Gen3).
STATIC_EQUIVALENT_STEPS = 2

#: What this law does not render (``controller.control_law.Limitation``).
TORQUE_FEEDBACK_LIMITATIONS = (
    Limitation("M_d", "not rendered: the tool keeps the links' own inertia, with the rotors' "
                      "reflected inertia scaled down by the torque feedback (no force feedback)"),
    Limitation("M_rot", "not rendered: the arm's own rotational inertia (no force feedback)"),
    Limitation("f_e", "not read: the push acts on the arm through the spring-damper only"),
    Limitation("K_d", "rendered on the static-equivalent motor position, so the joint springs' "
                      "deflection under the push adds in series; link friction is not fed back"),
)


class TorqueFeedbackImpedance(CartesianBaseline):
    """The law of the module docstring (``ControlLaw``).

    Args:
        arm, gains, admittance, task, dt: as ``CartesianBaseline``.
        torque_feedback: the torque loop's settings; the joint stiffness it
            assumes is ``gains.priors.kf_nominal`` and, unless the settings
            give one, the rotor inertia the VDC's prior ``gains.priors.theta_b0[:, 0]``
            (both per joint of the arm, ``VdcGains.for_robot``).
    """

    name = "torque_feedback_impedance"
    limitations = TORQUE_FEEDBACK_LIMITATIONS

    def __init__(self, arm: ArmModel, gains: VdcGains, admittance: AdmittanceParameters,
                 task: TaskSettings | None = None,
                 torque_feedback: TorqueFeedbackSettings | None = None, dt: float = 1e-3) -> None:
        super().__init__(arm, gains, admittance, task, dt)
        settings = TorqueFeedbackSettings() if torque_feedback is None else torque_feedback
        self.feedback = JointTorqueFeedback(settings, self._kf, gains.priors.theta_b0[:, 0])
        self.q_bar = np.zeros(self.n)

    def _reset_state(self, q, dq, phi, dphi) -> None:
        self.q_bar[:] = q
        self._static_equivalent(phi)

    def _static_equivalent(self, phi: np.ndarray) -> None:
        for _ in range(STATIC_EQUIVALENT_STEPS):
            g = pin.computeGeneralizedGravity(self.model, self.data, self.q_bar)
            self.q_bar[:] = phi - g / self._kf

    def _torques(self, q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d, tau_t) -> np.ndarray:
        self._static_equivalent(phi)
        q_bar = self.q_bar
        g = pin.computeGeneralizedGravity(self.model, self.data, q_bar)
        self.kinematics(q_bar)
        self._measure_twist(dphi)
        self._twist_r[:3] = xd_dot
        self._twist_r[3:] = 0.0
        wrench = self._K * self.pose_error(x_d) + self._D * (self._twist_r - self._twist) - f_d
        u = self.J.T @ wrench + g + self.posture_torque(q_bar, dphi)
        tau_j = self._kf * (phi - q) if tau_t is None else tau_t
        return self.feedback.motor_torque(u, tau_j, self._kf * (dphi - dq))


__all__ = ["STATIC_EQUIVALENT_STEPS", "TORQUE_FEEDBACK_LIMITATIONS", "TorqueFeedbackImpedance"]
