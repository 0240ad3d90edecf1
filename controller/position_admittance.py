"""Position-based admittance, as ros2_controllers' ``admittance_controller`` builds it.

Three stages, one tick each (how a Gen3 or a UR is run in position mode):

1. a virtual mass-spring-damper driven by the measured wrench gives the
   reference pose (semi-implicit Euler, per world axis)::

       M a_a + D (v_a - v_d) + K (x_a - x_d) = f_e - f_d

   and the same on the rotation vector of ``R_a R_d^T`` for a compliant
   orientation axis (a held one stays at ``R_d``); an axis with ``M = 0``
   is first order, ``v_a = v_d + (f - K (x_a - x_d)) / D``;
2. differential inverse kinematics on the reference joint angles ``q_r``
   with the damped least-squares inverse ``J#`` of ``J(q_r)``::

       dq_r = J# ([v_a; w_a] + k_ik [x_a - x(q_r); log(R_a R(q_r)^T)])
              + (I - J# J) k_n (q_ref - q_r) / d_n

3. a motor-side joint position loop with gravity compensation (the drive's
   PID, collocated with the motor), on the motor reference that holds the
   link at ``q_r`` against gravity, ``th_r = q_r + k^-1 g(q_r)``::

       tau_m = k_p (th_r - th) + k_i int(th_r - th) + k_d (dq_r - th_dot) + g(q_r)

It renders ``M_d`` through the measured wrench, as far as the force
estimate's lag and the joint loop's bandwidth allow; the joint springs'
deflection under the push (``k^-1 J^T f``) is not in ``th_r`` and adds in
series with ``K_d``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .admittance import AdmittanceParameters
from .cartesian_baseline import CartesianBaseline, TaskSettings, damped_pinv
from .control_law import Limitation
from .errors import InvalidParameter
from .gains import SettingsGroup, VdcGains
from .gains._group import JOINTS
from .model import ArmModel

#: ``k_i / k_p`` of the joint loop when unset [1/s] (the integral's corner frequency).
INTEGRAL_RATE = 2.5
#: ``integral_limit`` per unit of the joint's hard torque limit when unset [-]
#: (2/21: 10 N m on a 105 N m joint).
INTEGRAL_SHARE = 2.0 / 21.0

#: What this law does not render (``controller.control_law.Limitation``).
POSITION_ADMITTANCE_LIMITATIONS = (
    Limitation("K_d", "rendered in series with the joint springs: the joint loop holds the "
                      "motors at the reference, and the links deflect by k^-1 J^T f under a push"),
    Limitation("M_d", "rendered only below the joint loop's bandwidth and through the force "
                      "estimate's lag; above it the tool keeps the arm's own inertia"),
)


@dataclass(frozen=True, eq=False)
class JointLoopSettings(SettingsGroup):
    """The motor-side position loop and the inverse kinematics.

    The per-joint gains left None are the arm's, by one rule for any number
    of joints (``for_arm``): the VDC's motor gains of the arm
    (``VdcGains.for_robot``), so every law shares its motor-loop bandwidth
    and damping ratio.

    Attributes:
        k_p: position gain (n,) [N m/rad]; None: the VDC's motor gain ``FeedbackGains.k_pphi``.
        k_d: velocity gain (n,) [N m s/rad]; None: ``FeedbackGains.k_vphi``.
        k_i: integral gain (n,) [N m/(rad s)]; None: ``INTEGRAL_RATE`` times ``k_p``.
        integral_limit: clamp of ``k_i int(th_r - th)`` (n,) [N m], anti wind-up;
            None: ``INTEGRAL_SHARE`` of the joint's hard torque limit (the description's).
        ik_gain: ``k_ik`` of the inverse kinematics [1/s] (stage 2).
    """

    _NAMESPACE = "joint_loop"
    _ARRAYS = {"k_p": ((JOINTS,), 0.0, True), "k_d": ((JOINTS,), 0.0, False),
               "k_i": ((JOINTS,), 0.0, False), "integral_limit": ((JOINTS,), 0.0, False)}
    _NUMBERS = {"ik_gain": (0.0, False)}
    k_p: np.ndarray | None = None
    k_d: np.ndarray | None = None
    k_i: np.ndarray | None = None
    integral_limit: np.ndarray | None = None
    ik_gain: float = 50.0

    def for_arm(self, arm: ArmModel, gains: VdcGains) -> "JointLoopSettings":
        """These settings with every per-joint gain left None set by the rule of
        the class docstring for ``arm`` with ``gains``; ``InvalidParameter`` if
        a gain given has another number of joints."""
        if self.n_joints not in (None, arm.nv):
            raise InvalidParameter(f"joint_loop has gains for {self.n_joints} joints, the "
                                   f"{arm.robot.name} has {arm.nv}")
        k_p = gains.feedback.k_pphi if self.k_p is None else self.k_p
        return self.replace(
            k_p=k_p, k_d=gains.feedback.k_vphi if self.k_d is None else self.k_d,
            k_i=INTEGRAL_RATE * k_p if self.k_i is None else self.k_i,
            integral_limit=(INTEGRAL_SHARE * np.asarray(arm.robot.hard_torque_limit, dtype=float)
                            if self.integral_limit is None else self.integral_limit))


class PositionAdmittance(CartesianBaseline):
    """The law of the module docstring (``ControlLaw``).

    Args:
        arm, gains, admittance, task, dt: as ``CartesianBaseline`` (``task``'s
            posture settings shape the null-space term of stage 2).
        joint_loop: the joint loop's and the inverse kinematics' gains (those
            left None: the arm's, ``JointLoopSettings.for_arm``).
    """

    name = "position_admittance"
    limitations = POSITION_ADMITTANCE_LIMITATIONS

    def __init__(self, arm: ArmModel, gains: VdcGains, admittance: AdmittanceParameters,
                 task: TaskSettings | None = None, joint_loop: JointLoopSettings | None = None,
                 dt: float = 1e-3) -> None:
        super().__init__(arm, gains, admittance, task, dt)
        self.joint_loop = (JointLoopSettings() if joint_loop is None else joint_loop).for_arm(
            arm, gains)
        self._ref_data = arm.model.createData()
        self.x_a = np.zeros(3)
        self.v_a = np.zeros(3)
        self.rot_a = np.zeros(3)  # rotation vector of R_a R_d^T, world axes [rad]
        self.w_a = np.zeros(3)
        self.q_r = np.zeros(self.n)
        self.dq_r = np.zeros(self.n)
        self._integral = np.zeros(self.n)

    def _reset_state(self, q, dq, phi, dphi) -> None:
        self.x_a[:] = self.x
        self.v_a[:] = self._twist[:3]
        self.rot_a[:] = 0.0
        self.w_a[:] = 0.0
        self.q_r[:] = q
        self.dq_r[:] = 0.0
        self._integral[:] = 0.0

    def virtual_model_step(self, force: np.ndarray, x_d: np.ndarray, xd_dot: np.ndarray,
                           xd_ddot: np.ndarray) -> None:
        """Stage 1 for one tick: ``force`` = ``f_e - f_d`` (6,) [N, N m]."""
        for i in range(3):
            self._axis_step(i, self.x_a, self.v_a, force[i], x_d[i], xd_dot[i], xd_ddot[i])
        compliant = np.array(self.admittance.compliant_axes) & (
            self.admittance.orientation == "compliant")
        for i in range(3):
            if compliant[i]:
                self._axis_step(3 + i, self.rot_a, self.w_a, force[3 + i], 0.0, 0.0, 0.0)
            else:
                self.rot_a[i] = self.w_a[i] = 0.0

    def _axis_step(self, j: int, pos: np.ndarray, vel: np.ndarray, f: float, p_d: float,
                   v_d: float, a_d: float) -> None:
        i = j % 3
        m, d, k = self._M[j], self._D[j], self._K[j]
        if m > 0.0:
            a = a_d + (f - d * (vel[i] - v_d) - k * (pos[i] - p_d)) / m
            vel[i] += self.dt * a
        else:
            vel[i] = v_d + (f - k * (pos[i] - p_d)) / d
        pos[i] += self.dt * vel[i]

    def _inverse_kinematics(self) -> None:
        """Stage 2: advance ``q_r`` one tick toward the reference pose."""
        model, data, fid = self.model, self._ref_data, self._fid
        pin.computeJointJacobians(model, data, self.q_r)
        pin.updateFramePlacement(model, data, fid)
        pose = data.oMf[fid]
        jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        r_a = pin.exp3(self.rot_a) @ self.R_d
        k_ik = self.joint_loop.ik_gain
        twist = np.concatenate([self.v_a + k_ik * (self.x_a - pose.translation),
                                self.w_a + k_ik * pin.log3(r_a @ pose.rotation.T)])
        pinv = damped_pinv(jac, self.task.pinv_damping)
        posture = self.task.posture_stiffness / max(self.task.posture_damping, 1e-9) * (
            self._q_ref - self.q_r)
        self.dq_r[:] = pinv @ twist + posture - pinv @ (jac @ posture)
        self.q_r += self.dt * self.dq_r

    def _torques(self, q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d, tau_t) -> np.ndarray:
        self.kinematics(q)
        self._measure_twist(dq)
        self.virtual_model_step(f_e - f_d, x_d, xd_dot, xd_ddot)
        self._twist_r[:3] = self.v_a
        self._twist_r[3:] = self.w_a
        self._inverse_kinematics()
        loop = self.joint_loop
        g = pin.computeGeneralizedGravity(self.model, self._ref_data, self.q_r)
        error = self.q_r + g / self._kf - phi
        self._integral += self.dt * loop.k_i * error
        np.clip(self._integral, -loop.integral_limit, loop.integral_limit, out=self._integral)
        return loop.k_p * error + self._integral + loop.k_d * (self.dq_r - dphi) + g


__all__ = ["INTEGRAL_RATE", "INTEGRAL_SHARE", "JointLoopSettings",
           "POSITION_ADMITTANCE_LIMITATIONS", "PositionAdmittance"]
