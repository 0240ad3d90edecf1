"""The VDC recursions of the virtually decomposed arm (eqs. 2, 3, 5, 34-37, 42).

Frames (see ``controller.model``): the base is {B_0} (= world), link ``i``
carries {B_i} at joint ``i``, {T_i} sits on link ``i-1`` and coincides with
{B_i} at ``q_i = 0``, {T_O} = {O} is the flange (the object is the gripper)
and {E} the tool point.  With ``A_U_B`` the force transform of eq. (1),

* ``B_{i-1}_U_B_i = B_{i-1}_U_T_i  T_i_U_B_i``, ``T_i_U_B_i =
  force_transform(rot_z(q_i), 0)`` is the only joint-dependent factor;
* velocities run base -> tool (eqs. 2, 36)::

      B_i V = B_{i-1}_U_B_i^T B_{i-1} V + z dq_i ,   z = [0 0 0 0 0 1]

  and their time derivatives (needed by the regressor, eq. 29)::

      d/dt B_i V = B_{i-1}_U_B_i^T d/dt B_{i-1} V + z ddq_i
                   + dq_i [X v_y, -X v_x, 0, X w_y, -X w_x, 0]

  where ``X = B_{i-1}_U_B_i^T B_{i-1} V`` (the derivative of the joint
  rotation, ``(X) x_m (z dq_i)``); the *required* derivative uses the same
  formula with ``V_r``, ``ddq_r`` and the *measured* ``dq_i``, which is the
  exact time derivative of the recursion (36);
* gravity is carried as a base acceleration ``[g_up; 0]`` through the same
  transforms, which yields ``g_up`` in every link frame for ``G_A``;
* wrenches run tool -> base (eqs. 5, 34, 37)::

      T_O F = O F* + O_U_E E F ,   B_n F = B_n F* + B_n_U_T_O T_O F ,
      B_i F = B_i F* + B_i_U_B_{i+1} B_{i+1} F

  and the joint torque is ``z^T B_i F`` (eq. 7).

Each tick evaluates the recursions twice side by side, for the *required*
quantities (``V_r``, ``F_r``: the control, eqs. 29, 34, 37 with
``F_r* = Y theta_hat + K (V_r - V)``) and for the *actual* ones (``V``, ``F``),
so that the virtual power flow ``p_A = (A V_r - A V)^T (A F_r - A F)`` of eq.
(42) is available at every cutting point.

What "actual" F means here
--------------------------
The true driving wrenches of the links are not measured.  They are taken as
the force recursion (5) evaluated with the model: the net wrench of each body
is ``Y(dV, V, w, g) theta_hat`` with the *measured* velocities and the
measured (filtered, differentiated) joint accelerations, and the external
wrench at {E} is the measured/estimated one the caller passes.  With exact
parameters this is the true wrench; with adapted ones it is the controller's
best estimate.  The power flows are diagnostics (the dashboard plots them);
nothing is fed back from them.

Wrench signs follow the paper: ``E F`` is the wrench the object exerts *on
the environment* (Definition 1), i.e. minus the external wrench acting on the
robot.

Inverse dynamics
----------------
``vdc_inverse_dynamics`` runs the same recursions with ``V_r = V``, ``dV_r``
from the given ``ddq``, the exact nominal theta of every body and no external
wrench, so that ``z^T B_i F`` is the rigid-body inverse dynamics; it equals
``pinocchio.rnea`` on the nominal model (tests/test_vdc.py).

The per-tick path works on plain preallocated numpy arrays (no pinocchio
objects) through the compiled kernels of :mod:`controller.vdc_kernels`, one
per concept; each visits every body once, so the cost is linear in the
number of links (:mod:`controller.synthetic_chain`).
"""

from __future__ import annotations

import numpy as np

from .bound_arrays import ArrayTable
from .errors import InvalidParameter, RefusedCommand
from .model import GRAVITY_UP, ArmModel
from .rigid_body import N_THETA
from .spatial import force_transform, skew
from .state_filter import _f64
from .vdc_bound import chain_step_bound, joint_kinematics_bound
from .vdc_kernels import (_G, _chain_step, _power_flows, _velocity_recursion,
                          _wrench_recursion)


def _shape_error(what: str, arrays, shapes) -> InvalidParameter:
    got = [np.shape(a) for a in arrays]
    return InvalidParameter(f"{what}: expected shapes {list(shapes)}, got {got}")


class VdcChain:
    """The recursions of an ``n``-link serial arm plus one object, preallocated.

    Args:
        joint_rotations: ``B_{i-1}_R_T_i`` (n, 3, 3).
        joint_translations: ``B_{i-1}_r_T_i`` (n, 3) [m].
        flange: ``(B_n_R_T_O, B_n_r_T_O)`` [-, m].
        tool: ``(O_R_E, O_r_E)`` [-, m].
        gravity: upward gravity in the base (= world) frame [m/s^2].

    After :meth:`kinematics`, :meth:`forward` and :meth:`backward` the
    attributes below hold the current tick (all in the body's own frame):

    Attributes:
        U: ``B_{i-1}_U_B_i`` (n, 6, 6).
        cols: (n, 6, 5) per link ``[V, V_r, dV, dV_r, g_acc]``.
        obj_cols: (6, 5) the same for the object at {O} = {T_O}.
        E_V: measured velocity of {E} (6,).
        J: Jacobian of eq. (3) in {E} (6, n).
        R_world: world rotations of {B_i} (n, 3, 3); ``p_world`` (n, 3) [m].
        tool_rotation, tool_position: world pose of {E} [-, m].
        F: (n, 6, 2) driving wrenches at {B_i}: ``[F_r, F]`` [N, N m].
        obj_F: (6, 2) the same at {T_O}.
        tau_required: ``z^T B_i F_r`` (n,) [N m]; ``tau_actual`` ``z^T B_i F``.
        s: (n+1, 13) adaptation signals ``Y^T (V_r - V)`` (eq. 32), object last.
    """

    def __init__(self, joint_rotations: np.ndarray, joint_translations: np.ndarray,
                 flange: tuple[np.ndarray, np.ndarray], tool: tuple[np.ndarray, np.ndarray],
                 gravity: np.ndarray = GRAVITY_UP) -> None:
        rp = np.array(joint_rotations, dtype=float)
        pp = np.array(joint_translations, dtype=float)
        if rp.ndim != 3 or rp.shape[1:] != (3, 3) or pp.shape != (rp.shape[0], 3):
            raise InvalidParameter(f"joint placements must be (n,3,3) and (n,3), got {rp.shape}, {pp.shape}")
        g = np.asarray(gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise InvalidParameter(f"gravity must be a finite 3-vector, got {gravity}")
        n = self.n = rp.shape[0]
        self._rp = np.ascontiguousarray(rp)  # contiguous: bound to the kinematics kernel
        self._pp = pp
        self._sp_rp = np.stack([skew(p) @ r for r, p in zip(rp, pp)])  # skew(p) R, constant part
        rf, pf = (np.asarray(a, dtype=float) for a in flange)
        rt, pt = (np.asarray(a, dtype=float) for a in tool)
        self.flange_U = force_transform(rf, pf)
        self.tool_U = force_transform(rt, pt)
        self._flange_tool_Ut = np.ascontiguousarray((self.flange_U @ self.tool_U).T)  # motion B_n -> E
        self._r_flange_tool = rf @ rt
        self._p_flange_tool = pf + rf @ pt
        self.gravity = g.copy()
        # Buffers, written in place by the kernels.
        self.U = np.zeros((n, 6, 6))
        self._rloc = np.zeros((n, 3, 3))
        self.cols = np.zeros((n, 6, 5))
        self.obj_cols = np.zeros((6, 5))
        self.E_V = np.zeros(6)
        self.J = np.zeros((6, n))
        self.R_world = np.zeros((n, 3, 3))
        self.p_world = np.zeros((n, 3))
        self.tool_rotation = np.eye(3)
        self.tool_position = np.zeros(3)
        self.F = np.zeros((n, 6, 2))
        self.obj_F = np.zeros((6, 2))
        self.tau_required = np.zeros(n)
        self.tau_actual = np.zeros(n)
        self.s = np.zeros((n + 1, N_THETA))
        self.net_required = np.zeros((n + 1, 6))
        self.net_actual = np.zeros((n + 1, 6))
        self._dq = np.zeros(n)
        self._dq_r = np.zeros(n)
        self._base_cols = np.zeros((6, 5))
        self._base_cols[:3, _G] = g
        self._ef = np.zeros((6, 2))
        self._work = np.zeros((2, 6, 6))
        self._y = np.zeros((6, N_THETA))
        self._kinematics_arrays = ArrayTable(
            self._rp, self._sp_rp, self._pp, self._flange_tool_Ut, self._r_flange_tool,
            self._p_flange_tool, self._rloc, self.U, self.R_world, self.p_world,
            self.tool_rotation, self.tool_position, self.J, self._work)
        self._step_arrays: ArrayTable | None = None

    @classmethod
    def from_arm(cls, arm: ArmModel, gravity: np.ndarray = GRAVITY_UP) -> "VdcChain":
        """The chain of the Gen3 model (links 1..7, the gripper as the object)."""
        rp, pp, flange, tool = _arm_placements(arm)
        return cls(rp, pp, flange, tool, gravity)

    # ------------------------------------------------------------ kinematics
    def kinematics(self, q: np.ndarray) -> None:
        """Joint-dependent transforms, world poses and the Jacobian (3) at ``q`` [rad].

        Updates ``U``, ``R_world``, ``p_world``, ``tool_rotation``,
        ``tool_position`` and ``J`` in place.
        """
        q = _f64(q)
        if not joint_kinematics_bound(self._kinematics_arrays.table, q):
            raise _shape_error("kinematics(q)", [q], [(self.n,)])

    # ------------------------------------------------------------ velocities
    def forward(self, dq: np.ndarray, ddq: np.ndarray, dq_r: np.ndarray, ddq_r: np.ndarray) -> None:
        """Velocity recursions (2), (36) and their derivatives, base to object.

        Args:
            dq, ddq: measured joint velocity [rad/s] and acceleration [rad/s^2].
            dq_r, ddq_r: required joint velocity (35) and its derivative.
        """
        dq, ddq, dq_r, ddq_r = _f64(dq), _f64(ddq), _f64(dq_r), _f64(ddq_r)
        if not _velocity_recursion(self.U, self._base_cols, self.flange_U, self.tool_U, dq, ddq,
                                   dq_r, ddq_r, self.cols, self.obj_cols, self.E_V, self._dq,
                                   self._dq_r):
            raise _shape_error("forward(dq, ddq, dq_r, ddq_r)", [dq, ddq, dq_r, ddq_r],
                               [(self.n,)] * 4)

    # ------------------------------------------------------------ wrenches
    def backward(self, theta_links: np.ndarray, theta_obj: np.ndarray, k_links: np.ndarray,
                 k_obj: np.ndarray, E_F_required: np.ndarray, E_F_actual: np.ndarray) -> None:
        """Regressors, required/actual net wrenches and the force recursions.

        Args:
            theta_links: (n, 13) parameter estimates of the links.
            theta_obj: (13,) parameter estimate of the object.
            k_links: (n, 6) diagonal velocity-feedback gains ``K_Bi``
                [N s/m x3, N m s/rad x3].
            k_obj: (6,) diagonal ``K_O``.
            E_F_required: required wrench the object exerts on the environment
                at {E}, {E} axes (6,) [N, N m] (``T f_d`` of eq. 28).
            E_F_actual: actual wrench the object exerts on the environment at
                {E}, {E} axes (6,) (``E F_e`` of eq. 5).
        """
        args = (_f64(theta_links), _f64(theta_obj), _f64(k_links), _f64(k_obj),
                _f64(E_F_required), _f64(E_F_actual))
        if not _wrench_recursion(
            self.cols, self.obj_cols, *args, self.U, self.flange_U, self.tool_U, self._y,
            self._ef, self.net_required, self.net_actual, self.s, self.obj_F, self.F,
            self.tau_required, self.tau_actual,
        ):
            raise _shape_error("backward(...)", args,
                               ((self.n, N_THETA), (N_THETA,), (self.n, 6), (6,), (6,), (6,)))

    # ------------------------------------------------------------ power flows
    def power_flows(self, E_V_required: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Virtual power flows (42) at B_1..B_n, T_2..T_n, T_O and E [W].

        Args:
            E_V_required: required velocity of {E} from the admittance law
                (eq. 26), {E} axes (6,), used for ``p_E`` as in eq. (48).
            out: optional (2n + 1,) buffer, ordered as :func:`power_flow_names`.

        ``p_T_i`` follows from ``p_B_i`` without another transform: power is
        frame-invariant and ``B_i dV = T_i_U_B_i^T T_i dV + z d(dq_i)``, so
        ``p_T_i = p_B_i - (dq_ir - dq_i)(tau_ir - tau_i)``.
        """
        if out is None:
            out = np.empty(2 * self.n + 1)
        ev_r = _f64(E_V_required)
        if not _power_flows(self.cols, self.F, self.obj_cols, self.obj_F, self._dq, self._dq_r,
                            ev_r, self.E_V, self._ef, out):
            raise _shape_error("power_flows(E_V_required, out)", [ev_r, out],
                               [(6,), (2 * self.n + 1,)])
        return out

    # ------------------------------------------------------------ one tick
    def step(self, dq: np.ndarray, ddq: np.ndarray, dq_r: np.ndarray, ddq_r: np.ndarray,
             theta_links: np.ndarray, theta_obj: np.ndarray, k_links: np.ndarray,
             k_obj: np.ndarray, E_F_required: np.ndarray, E_F_actual: np.ndarray,
             E_V_required: np.ndarray, power_out: np.ndarray) -> None:
        """``forward``, ``backward`` and ``power_flows(E_V_required, power_out)`` in
        one compiled call, with the same results: the controller's tick.

        All arguments are float arrays (as for those three methods); a wrong
        shape raises the error of the method that finds it.
        """
        if not _chain_step(
            self.U, self._base_cols, self.flange_U, self.tool_U, dq, ddq, dq_r, ddq_r,
            self.cols, self.obj_cols, self.E_V, self._dq, self._dq_r, theta_links, theta_obj,
            k_links, k_obj, E_F_required, E_F_actual, self._y, self._ef, self.net_required,
            self.net_actual, self.s, self.obj_F, self.F, self.tau_required, self.tau_actual,
            E_V_required, power_out,
        ):
            self.forward(dq, ddq, dq_r, ddq_r)
            self.backward(theta_links, theta_obj, k_links, k_obj, E_F_required, E_F_actual)
            self.power_flows(E_V_required, power_out)

    def bind_step(self, ddq: np.ndarray, dq_r: np.ndarray, ddq_r: np.ndarray,
                  theta_links: np.ndarray, theta_obj: np.ndarray, k_links: np.ndarray,
                  k_obj: np.ndarray, E_F_required: np.ndarray, E_F_actual: np.ndarray,
                  E_V_required: np.ndarray, power_out: np.ndarray) -> None:
        """Bind the arguments of ``step`` but ``dq`` once, for ``step_bound``:
        the caller keeps these arrays (C-contiguous float64 of ``step``'s
        shapes) and updates them in place."""
        self._step_arrays = ArrayTable(
            self.U, self._base_cols, self.flange_U, self.tool_U, ddq, dq_r, ddq_r, self.cols,
            self.obj_cols, self.E_V, self._dq, self._dq_r, theta_links, theta_obj, k_links,
            k_obj, E_F_required, E_F_actual, self._y, self._ef, self.net_required,
            self.net_actual, self.s, self.obj_F, self.F, self.tau_required, self.tau_actual,
            E_V_required, power_out)

    def step_bound(self, dq: np.ndarray) -> None:
        """``step(dq, *bound)`` on the arrays of the last ``bind_step``."""
        if self._step_arrays is None:
            raise RefusedCommand("VdcChain.step_bound called before bind_step")
        if not chain_step_bound(self._step_arrays.table, dq):
            self.step(dq, *[self._step_arrays[i] for i in (4, 5, 6, 12, 13, 14, 15, 16, 17, 27, 28)])

    # ------------------------------------------------------------ inverse dynamics
    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                         theta_links: np.ndarray, theta_obj: np.ndarray) -> np.ndarray:
        """Joint torques [N m] of the rigid chain by the VDC recursion (V_r = V)."""
        self.kinematics(q)
        self.forward(dq, ddq, dq, ddq)
        zero = np.zeros(6)
        self.backward(theta_links, theta_obj, np.zeros((self.n, 6)), zero, zero, zero)
        return self.tau_required.copy()


def _arm_placements(arm: ArmModel):
    """Copies of the constant placements of the VDC frames of ``arm``.

    Read from ``arm.model`` and copied at once: pinocchio's SE3 properties are
    views into C++ memory (``arm.frames.flange`` can dangle after the model's
    frame vector grows), so nothing here keeps a view.
    """
    model = arm.model
    n = len(arm.links)
    rp = np.stack([np.array(model.jointPlacements[i].rotation) for i in range(1, n + 1)])
    pp = np.stack([np.array(model.jointPlacements[i].translation) for i in range(1, n + 1)])
    fl = model.frames[arm.flange_frame_id].placement
    flange = (np.array(fl.rotation), np.array(fl.translation))
    tool_full = model.frames[arm.tool_frame_id].placement  # B_n_X_E = flange * tool
    r_t = flange[0].T @ np.array(tool_full.rotation)
    p_t = flange[0].T @ (np.array(tool_full.translation) - flange[1])
    return rp, pp, flange, (r_t, p_t)


def power_flow_names(n: int = 7) -> tuple[str, ...]:
    """Names of the cutting points of :meth:`VdcChain.power_flows`."""
    return (
        tuple(f"B{i}" for i in range(1, n + 1))
        + tuple(f"T{i}" for i in range(2, n + 1))
        + ("T_O", "E")
    )


def _check_state(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be {n} finite values, got shape {arr.shape}")
    return arr


def vdc_inverse_dynamics(arm: ArmModel, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                         gravity: np.ndarray = GRAVITY_UP) -> np.ndarray:
    """Inverse dynamics by the VDC rigid-body recursion (eqs. 2, 4, 5, 7).

    Links 1..7 and the object (gripper) each in the form (4) with their exact
    nominal parameters (``arm.links[i].theta()``, ``arm.obj.theta()``),
    ``V_r = V`` and ``dV_r`` the acceleration implied by ``ddq``; the force
    recursion (5) from the object (no external wrench) back to the base gives
    ``tau_i = z^T B_i F``.  Friction and the joint springs are not included:
    the result is comparable with ``pinocchio.rnea`` on ``arm.model``.

    Args:
        arm: the arm model.
        q, dq, ddq: joint positions [rad], velocities [rad/s], accelerations [rad/s^2] (7,).
        gravity: *upward* gravity in world axes [m/s^2] (``[0, 0, 9.81]`` for z up).

    Returns:
        Joint torques (7,) [N m].
    """
    n = len(arm.links)
    q, dq, ddq = (_check_state(k, v, n) for k, v in (("q", q), ("dq", dq), ("ddq", ddq)))
    chain = VdcChain.from_arm(arm, gravity)
    theta_links = np.stack([link.theta() for link in arm.links])
    return chain.inverse_dynamics(q, dq, ddq, theta_links, arm.obj.theta())
