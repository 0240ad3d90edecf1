"""What the three baseline laws share: kinematics, the Cartesian spring-damper, the posture.

Each baseline (``controller.torque_feedback_impedance``,
``controller.position_admittance``, ``controller.operational_space_impedance``)
is a :class:`CartesianBaseline`: pinocchio kinematics of the controller's
nominal model at the tool point {E} (world-aligned Jacobian), the admittance
read as one stiffness and damping per task axis (``task_gains``), the
null-space posture torque of a redundant arm, and the read-outs of
``controller.control_law.ControlLaw``.

Orientation: an axis held (``orientation = "hold"``, or not in
``compliant_axes``) gets the law's own ``orientation_stiffness`` and
``orientation_damping``; a compliant axis gets ``K_rot`` and ``D_rot``.
The orientation error is the rotation vector from the actual to the desired
orientation, world axes, ``log(R_d R^T)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin

from .admittance import AdmittanceParameters
from .control_law import Limitation
from .errors import InvalidParameter, RefusedCommand
from .filters import ButterworthLowPass, LowPassParameters
from .gains import SettingsGroup, VdcGains
from .inputs import checked_inputs, checked_state, readonly
from .model import ArmModel

#: Cut-off of the filtered tool acceleration read-out [Hz] (the VDC's, section 5.1).
ACCELERATION_CUTOFF_HZ = 5.0


def _inputs(n: int) -> tuple[tuple[str, int], ...]:
    """``update``'s arguments and their lengths on an arm of ``n`` joints."""
    return (("q", n), ("dq", n), ("phi", n), ("dphi", n), ("f_e", 6), ("x_d", 3),
            ("xd_dot", 3), ("xd_ddot", 3), ("f_d", 6))


@dataclass(frozen=True, eq=False)
class TaskSettings(SettingsGroup):
    """What a Cartesian baseline needs beyond the admittance.

    Attributes:
        orientation_stiffness: rotational stiffness of a held axis (3,) [N m/rad].
        orientation_damping: rotational damping of a held axis (3,) [N m s/rad].
        posture_stiffness: null-space pull toward the posture reference [N m/rad].
        posture_damping: null-space joint damping [N m s/rad].
        pinv_damping: damping ``lambda`` of the pseudo-inverse ``J^T (J J^T + lambda^2 I)^-1`` [-].
    """

    _NAMESPACE = "task"
    _ARRAYS = {"orientation_stiffness": ((3,), 0.0, False), "orientation_damping": ((3,), 0.0, False)}
    _NUMBERS = {"posture_stiffness": (0.0, False), "posture_damping": (0.0, False),
                "pinv_damping": (0.0, False)}
    orientation_stiffness: np.ndarray = (100.0, 100.0, 100.0)
    orientation_damping: np.ndarray = (8.0, 8.0, 8.0)
    posture_stiffness: float = 20.0
    posture_damping: float = 9.0
    pinv_damping: float = 0.005


def task_gains(params: AdmittanceParameters, task: TaskSettings) -> tuple[np.ndarray, ...]:
    """``(M, D, K)`` per task axis (6,) [kg | kg m^2, N s/m | N m s/rad, N/m | N m/rad]
    from ``params``: translation from M_d, D_d, K_d, rotation as the module docstring says
    (a held axis has no inertia to render: M = 0)."""
    compliant = np.array(params.compliant_axes) & (params.orientation == "compliant")
    m_rot = np.where(compliant, params.M_rot, 0.0)
    d_rot = np.where(compliant, params.D_rot, task.orientation_damping)
    k_rot = np.where(compliant, params.K_rot, task.orientation_stiffness)
    return (np.concatenate([params.M_d, m_rot]), np.concatenate([params.D_d, d_rot]),
            np.concatenate([params.K_d, k_rot]))


def damped_pinv(jac: np.ndarray, damping: float) -> np.ndarray:
    """``J^T (J J^T + damping^2 I)^-1`` (n, 6) of a (6, n) Jacobian."""
    return jac.T @ np.linalg.inv(jac @ jac.T + damping * damping * np.eye(6))


class CartesianBaseline:
    """Base of the baselines (module docstring). Subclasses set ``name``,
    ``limitations`` and implement ``_torques``.

    Args:
        arm: the controller's nominal model (any number of joints ``n``).
        gains: the shared limits (``ControlLaw.gains``): torque limit,
            nominal stiffness, envelope.
        admittance: initial admittance parameters.
        task: orientation hold and posture settings.
        dt: control period [s].
    """

    name: ClassVar[str] = ""
    limitations: ClassVar[tuple[Limitation, ...]] = ()

    def __init__(self, arm: ArmModel, gains: VdcGains, admittance: AdmittanceParameters,
                 task: TaskSettings | None = None, dt: float = 1e-3) -> None:
        if not isinstance(gains, VdcGains):
            raise InvalidParameter(f"gains must be VdcGains, got {type(gains).__name__}")
        task = TaskSettings() if task is None else task
        if not isinstance(task, TaskSettings):
            raise InvalidParameter(f"task must be TaskSettings, got {type(task).__name__}")
        if not (np.isfinite(dt) and 0 < dt <= 0.01):
            raise InvalidParameter(f"dt must be in (0, 0.01] s, got {dt}")
        self.arm, self.gains, self.task, self.dt = arm, gains, task, float(dt)
        #: Number of joints [-].
        self.n = n = arm.nv
        if gains.n_joints != n:
            raise InvalidParameter(f"gains are for {gains.n_joints} joints, the arm has {n}: "
                                   "use VdcGains.for_robot(NAME)")
        self._inputs = _inputs(n)
        self.model = arm.model
        self.data = arm.model.createData()
        self._fid = arm.tool_frame_id
        self._limit = np.array(gains.torque_limit, dtype=float)
        self.check_admittance(admittance)
        self.admittance = admittance
        self._M, self._D, self._K = task_gains(admittance, task)
        self.x = np.zeros(3)
        self.R = np.eye(3)
        self.J = np.zeros((6, n))
        self.x_d = np.zeros(3)
        self.R_d = np.eye(3)
        self._q_ref = np.zeros(n)
        self._twist = np.zeros(6)
        self._twist_prev = np.zeros(6)
        self._twist_r = np.zeros(6)
        self._acc_filter = ButterworthLowPass(LowPassParameters(ACCELERATION_CUTOFF_HZ, 1.0 / dt,
                                                                order=3), 6)
        self._acc = np.zeros(6)
        self._kf = np.array(gains.priors.kf_nominal, dtype=float)
        self._zero6 = np.zeros(6)
        self._reset_done = False

    # ------------------------------------------------------------ kinematics
    def kinematics(self, q: np.ndarray) -> None:
        """Tool position ``x``, rotation ``R`` and world-aligned Jacobian ``J`` at ``q``."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, self._fid)
        pose = data.oMf[self._fid]
        self.x[:] = pose.translation
        self.R[:] = pose.rotation
        self.J[:] = pin.getFrameJacobian(model, data, self._fid, pin.LOCAL_WORLD_ALIGNED)

    def pose_error(self, x_d: np.ndarray) -> np.ndarray:
        """``[x_d - x; log(R_d R^T)]`` (6,) [m, rad], world axes."""
        return np.concatenate([x_d - self.x, pin.log3(self.R_d @ self.R.T)])

    def posture_torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``(I - J^T J#^T)(k_n (q_ref - q) - d_n dq)`` [N m] (n,): the posture
        term, projected so that it exerts no wrench at the tool."""
        jac = self.J
        pinv = damped_pinv(jac, self.task.pinv_damping)
        tau0 = self.task.posture_stiffness * (self._q_ref - q) - self.task.posture_damping * dq
        return tau0 - jac.T @ (pinv.T @ tau0)

    def _measure_twist(self, dq: np.ndarray) -> None:
        np.dot(self.J, dq, out=self._twist)
        raw = (self._twist - self._twist_prev) / self.dt
        self._acc[:] = self._acc_filter.update(raw)
        self._twist_prev[:] = self._twist

    # ------------------------------------------------------------ interface
    def reset(self, q, dq, phi, dphi, x_d=None, keep_estimates: bool = False) -> None:
        """Start at the measured state (``ControlLaw.reset``)."""
        n = self.n
        q = checked_state("q", q, n)
        dq = checked_state("dq", dq, n)
        phi = checked_state("phi", phi, n)
        dphi = checked_state("dphi", dphi, n)
        self.kinematics(q)
        self.R_d = self.R.copy()
        self.x_d = self.x.copy() if x_d is None else checked_state("x_d", x_d, 3).copy()
        self._q_ref[:] = q
        np.dot(self.J, dq, out=self._twist)
        self._twist_prev[:] = self._twist
        self._twist_r[:] = 0.0
        self._acc_filter.reset(0.0)
        self._acc[:] = 0.0
        self._reset_state(q, dq, phi, dphi)
        self._reset_done = True

    def _reset_state(self, q, dq, phi, dphi) -> None:
        """A subclass's own state at reset (integrators, filters)."""

    def check_admittance(self, params: AdmittanceParameters) -> None:
        """Refuse what is not ``AdmittanceParameters``; the baselines run any valid set."""
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")

    def set_admittance(self, params: AdmittanceParameters) -> None:
        """New admittance parameters, from the next tick on."""
        self.check_admittance(params)
        self.admittance = params
        self._M, self._D, self._K = task_gains(params, self.task)

    def set_posture_reference(self, q_ref: np.ndarray) -> None:
        """Reference posture of the null-space term [rad] (n,)."""
        self._q_ref[:] = checked_state("q_ref", q_ref, self.n)

    def update(self, q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d=None,
               tau_t=None) -> np.ndarray:
        """One tick (``ControlLaw.update``); returns saturated motor torques [N m] (n,)."""
        if not self._reset_done:
            raise RefusedCommand("call reset() before update()")
        q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d = checked_inputs(
            [(name, a, n) for (name, n), a in zip(
                self._inputs, (q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot,
                          self._zero6 if f_d is None else f_d))])
        if tau_t is not None:
            tau_t = checked_state("tau_t", tau_t, self.n)
        self.x_d = x_d
        tau = self._torques(q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d, tau_t)
        return np.clip(tau, -self._limit, self._limit)

    def _torques(self, q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d, tau_t) -> np.ndarray:
        raise NotImplementedError

    # ------------------------------------------------------------ read-outs
    @property
    def kf_hat(self) -> np.ndarray:
        """The nominal joint stiffness (n,) [N m/rad]: a baseline adapts none."""
        return readonly(self._kf)

    @property
    def power_flows(self) -> dict[str, float]:
        """Empty: the virtual power flows (42) belong to the VDC."""
        return {}

    @property
    def tool_position(self) -> np.ndarray:
        return readonly(self.x)

    @property
    def tool_rotation(self) -> np.ndarray:
        return readonly(self.R)

    @property
    def tool_acceleration(self) -> np.ndarray:
        return readonly(self._acc)

    @property
    def required_tool_velocity(self) -> np.ndarray:
        return readonly(self._twist_r)

    def parameters_within_bounds(self) -> bool:
        """True: a baseline adapts nothing."""
        return True


__all__ = ["ACCELERATION_CUTOFF_HZ", "CartesianBaseline", "TaskSettings", "damped_pinv", "task_gains"]
