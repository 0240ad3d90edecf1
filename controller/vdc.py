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
objects), vectorised across bodies where the recursion allows it (the
regressors of all bodies are one matrix product), so that it can later be
compiled as is.  Its cost is linear in the number of links
(``synthetic_chain_benchmark``).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.linalg import expm

from .errors import VdcError
from .model import GRAVITY_UP, ArmModel
from .rigid_body import N_THETA, regressor_batch
from .spatial import force_transform, skew

#: Column indices of the per-body stacked state: velocity, required velocity,
#: their time derivatives, and the gravity "acceleration".
_V, _VR, _DV, _DVR, _G = range(5)


class StateVariableFilter:
    """Critically damped 2nd-order filter that also returns derivatives.

    ``y'' = w^2 (u - y) - 2 zeta w y'`` per channel, discretised exactly for a
    sample-and-hold input.  ``update(u)`` returns the filtered value, its
    first and second time derivative.  Used to differentiate required
    velocities and torques (``ddq_r``, ``dtau_tid``, ``ddtau_tid``) without
    amplifying the 1 kHz sample noise: a finite difference of a 1 ms signal
    multiplies noise by 1000 per derivative, this filter rolls it off above
    ``cutoff_hz`` at the price of a lag of about ``2 / (2 pi cutoff_hz)``.

    Args:
        n_channels: number of independent channels.
        cutoff_hz: natural frequency ``w / (2 pi)`` [Hz], one for all
            channels or one per channel.
        dt: sample period [s].
        zeta: damping ratio [-] (1 = critically damped, no overshoot).
    """

    def __init__(self, n_channels: int, cutoff_hz, dt: float, zeta: float = 1.0) -> None:
        cutoffs = np.broadcast_to(np.asarray(cutoff_hz, dtype=float), (n_channels,))
        if not (np.all(np.isfinite(cutoffs)) and np.all(cutoffs > 0) and np.all(cutoffs < 0.5 / dt)):
            raise VdcError(f"cutoff_hz must be in (0, {0.5 / dt}) Hz, got {cutoff_hz}")
        coef = np.zeros((6, n_channels))
        for k, fc in enumerate(cutoffs):
            w = 2.0 * np.pi * fc
            a = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
            b = np.array([0.0, w * w])
            ad = expm(a * dt)
            bd = np.linalg.solve(a, (ad - np.eye(2)) @ b)
            coef[:4, k] = ad.ravel()
            coef[4:, k] = bd
        self._a11, self._a12, self._a21, self._a22, self._b1, self._b2 = coef
        self._dt = float(dt)
        self.y = np.zeros(n_channels)
        self.dy = np.zeros(n_channels)
        self._out = (np.zeros(n_channels), np.zeros(n_channels), np.zeros(n_channels))

    def reset(self, value: np.ndarray | float = 0.0) -> None:
        """At rest at ``value`` (zero derivatives)."""
        self.y[:] = value
        self.dy[:] = 0.0
        for a in self._out:
            a[:] = 0.0
        self._out[0][:] = value

    def update(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One sample ``u_k``; returns views ``(y, dy/dt, d2y/dt2)``.

        The state advances with ``u_k`` held for one step; ``y`` and ``dy/dt``
        are the state after the step and ``d2y/dt2`` is the mean second
        derivative over the step, ``(dy_{k+1} - dy_k) / dt`` (exact for the
        sampled filter).  Evaluating ``w^2 (u - y) - 2 zeta w dy`` instead
        would mix ``u_k`` with a state half a sample away, an error of order
        ``w^2 dt du/dt`` that dominates at these cut-offs.  The views stay
        valid until the next call.
        """
        out_y, out_dy, out_ddy = self._out
        np.multiply(self.dy, -1.0 / self._dt, out=out_ddy)
        out_y[:] = self.y  # y_k, needed for dy_{k+1}
        self.y *= self._a11
        self.y += self._a12 * self.dy
        self.y += self._b1 * u
        self.dy *= self._a22
        self.dy += self._a21 * out_y
        self.dy += self._b2 * u
        out_y[:] = self.y
        out_dy[:] = self.dy
        out_ddy += self.dy * (1.0 / self._dt)
        return self._out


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
            raise VdcError(f"joint placements must be (n,3,3) and (n,3), got {rp.shape}, {pp.shape}")
        g = np.asarray(gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise VdcError(f"gravity must be a finite 3-vector, got {gravity}")
        n = self.n = rp.shape[0]
        self._rp = rp
        self._pp = pp
        self._sp_rp = np.stack([skew(p) @ r for r, p in zip(rp, pp)])  # skew(p) R, constant part
        rf, pf = (np.asarray(a, dtype=float) for a in flange)
        rt, pt = (np.asarray(a, dtype=float) for a in tool)
        self.flange_U = force_transform(rf, pf)
        self.tool_U = force_transform(rt, pt)
        self._flange_tool_Ut = (self.flange_U @ self.tool_U).T  # motion B_n -> E
        self._r_flange_tool = rf @ rt
        self._p_flange_tool = pf + rf @ pt
        self.gravity = g.copy()
        # Buffers.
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
        self._dv = np.zeros((2 * (n + 1), 6))
        self._vv = np.zeros((2 * (n + 1), 6))
        self._ww = np.zeros((2 * (n + 1), 3))
        self._gg = np.zeros((2 * (n + 1), 3))
        self._dq = np.zeros(n)
        self._dq_r = np.zeros(n)
        self._base_cols = np.zeros((6, 5))
        self._base_cols[:3, _G] = g
        self._cross_matrix = np.zeros((6, 6))
        self._cross_matrix[0, 1] = self._cross_matrix[3, 4] = 1.0
        self._cross_matrix[1, 0] = self._cross_matrix[4, 3] = -1.0
        self._zrows = np.zeros((n, 4))
        self._net = np.zeros((n + 1, 6, 2))
        self._ef = np.zeros((6, 2))

    @classmethod
    def from_arm(cls, arm: ArmModel, gravity: np.ndarray = GRAVITY_UP) -> "VdcChain":
        """The chain of the Gen3 model (links 1..7, the gripper as the object)."""
        rp, pp, flange, tool = _arm_placements(arm)
        return cls(rp, pp, flange, tool, gravity)

    # ------------------------------------------------------------ kinematics
    def kinematics(self, q: np.ndarray) -> None:
        """Joint-dependent transforms, world poses and the Jacobian (3) at ``q`` [rad]."""
        c = np.cos(q)[:, None]
        s = np.sin(q)[:, None]
        rp, srp, rloc, u = self._rp, self._sp_rp, self._rloc, self.U
        # R = Rp rot_z(q): only the first two columns mix.
        rloc[:, :, 0] = c * rp[:, :, 0] + s * rp[:, :, 1]
        rloc[:, :, 1] = c * rp[:, :, 1] - s * rp[:, :, 0]
        rloc[:, :, 2] = rp[:, :, 2]
        u[:, :3, :3] = rloc
        u[:, 3:, 3:] = rloc
        u[:, 3:, 0] = c * srp[:, :, 0] + s * srp[:, :, 1]
        u[:, 3:, 1] = c * srp[:, :, 1] - s * srp[:, :, 0]
        u[:, 3:, 2] = srp[:, :, 2]
        # World poses (the base frame is the world frame).
        r_prev = np.eye(3)
        p_prev = np.zeros(3)
        rw, pw = self.R_world, self.p_world
        for i in range(self.n):
            pw[i] = p_prev + r_prev @ self._pp[i]
            np.matmul(r_prev, rloc[i], out=rw[i])
            r_prev, p_prev = rw[i], pw[i]
        self.tool_rotation = r_prev @ self._r_flange_tool
        self.tool_position = p_prev + r_prev @ self._p_flange_tool
        # Jacobian (3): column i = (B_i_U_E)^T z, accumulated from the tool back.
        p = self._flange_tool_Ut
        jac = self.J
        for i in range(self.n - 1, -1, -1):
            jac[:, i] = p[:, 5]
            if i > 0:
                p = p @ u[i].T

    # ------------------------------------------------------------ velocities
    def forward(self, dq: np.ndarray, ddq: np.ndarray, dq_r: np.ndarray, ddq_r: np.ndarray) -> None:
        """Velocity recursions (2), (36) and their derivatives, base to object.

        Args:
            dq, ddq: measured joint velocity [rad/s] and acceleration [rad/s^2].
            dq_r, ddq_r: required joint velocity (35) and its derivative.
        """
        u, cols = self.U, self.cols
        prev = self._base_cols
        zr = self._zrows
        zr[:, _V] = dq
        zr[:, _VR] = dq_r
        zr[:, _DV] = ddq
        zr[:, _DVR] = ddq_r
        p = self._cross_matrix
        for i in range(self.n):
            x = cols[i]
            np.matmul(u[i].T, prev, out=x)
            # Derivative of the joint rotation acting on V and V_r:
            # dq_i [X v_y, -X v_x, 0, X w_y, -X w_x, 0] = dq_i P X.
            x[:, _DV:_DVR + 1] += dq[i] * (p @ x[:, _V:_VR + 1])
            x[5, :4] += zr[i]
            prev = x
        np.matmul(self.flange_U.T, prev, out=self.obj_cols)
        self.E_V[:] = self.tool_U.T @ self.obj_cols[:, _V]
        self._dq[:] = dq
        self._dq_r[:] = dq_r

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
        n = self.n
        cols, oc = self.cols, self.obj_cols
        dv, vv, ww, gg = self._dv, self._vv, self._ww, self._gg
        # Rows 0..n: required (links, object); rows n+1..2n+1: actual.
        dv[:n] = cols[:, :, _DVR]
        dv[n] = oc[:, _DVR]
        dv[n + 1:2 * n + 1] = cols[:, :, _DV]
        dv[2 * n + 1] = oc[:, _DV]
        vv[:n] = cols[:, :, _VR]
        vv[n] = oc[:, _VR]
        vv[n + 1:2 * n + 1] = cols[:, :, _V]
        vv[2 * n + 1] = oc[:, _V]
        ww[:n] = cols[:, 3:, _V]
        ww[n] = oc[3:, _V]
        ww[n + 1:] = ww[:n + 1]
        gg[:n] = cols[:, :3, _G]
        gg[n] = oc[:3, _G]
        gg[n + 1:] = gg[:n + 1]
        y = regressor_batch(dv, vv, ww, gg)
        theta = np.empty((n + 1, N_THETA))
        theta[:n] = theta_links
        theta[n] = theta_obj
        y_r = y[:n + 1]
        dvel = vv[:n + 1] - vv[n + 1:]  # V_r - V
        net_r, net_a = self.net_required, self.net_actual
        np.einsum("bij,bj->bi", y_r, theta, out=net_r)
        net_r[:n] += k_links * dvel[:n]
        net_r[n] += k_obj * dvel[n]
        np.einsum("bij,bj->bi", y[n + 1:], theta, out=net_a)
        np.einsum("bij,bi->bj", y_r, dvel, out=self.s)
        net = self._net
        net[:, :, 0] = net_r
        net[:, :, 1] = net_a
        # Object (34) and eq. (5): T_O F = O F* + O_U_E E F (O = T_O).
        ef = self._ef
        ef[:, 0] = E_F_required
        ef[:, 1] = E_F_actual
        of = self.obj_F
        np.matmul(self.tool_U, ef, out=of)
        of += net[n]
        # Links (37), (5), from the tool back to the base.
        fw = self.F
        np.matmul(self.flange_U, of, out=fw[n - 1])
        fw[n - 1] += net[n - 1]
        for i in range(n - 2, -1, -1):
            np.matmul(self.U[i + 1], fw[i + 1], out=fw[i])
            fw[i] += net[i]
        self.tau_required[:] = fw[:, 5, 0]
        self.tau_actual[:] = fw[:, 5, 1]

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
        n = self.n
        if out is None:
            out = np.empty(2 * n + 1)
        cols, fw = self.cols, self.F
        dvel = cols[:, :, _VR] - cols[:, :, _V]
        dforce = fw[:, :, 0] - fw[:, :, 1]
        p_b = np.einsum("bi,bi->b", dvel, dforce)
        out[:n] = p_b
        out[n:2 * n - 1] = p_b[1:] - (self._dq_r[1:] - self._dq[1:]) * (dforce[1:, 5])
        oc, of = self.obj_cols, self.obj_F
        out[2 * n - 1] = (oc[:, _VR] - oc[:, _V]) @ (of[:, 0] - of[:, 1])
        out[2 * n] = (np.asarray(E_V_required) - self.E_V) @ (self._ef[:, 0] - self._ef[:, 1])
        return out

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
        raise VdcError(f"{name} must be {n} finite values, got shape {arr.shape}")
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


def synthetic_chain(n: int, arm: ArmModel) -> tuple[VdcChain, np.ndarray, np.ndarray]:
    """A chain of ``n`` Gen3-like links (the 7 Gen3 links repeated) and its parameters."""
    if n < 1:
        raise VdcError(f"n must be >= 1, got {n}")
    rp, pp, flange, tool = _arm_placements(arm)
    idx = [i % rp.shape[0] for i in range(n)]
    chain = VdcChain(rp[idx], pp[idx], flange, tool)
    theta = np.stack([arm.links[i].theta() for i in idx])
    return chain, theta, arm.obj.theta()


def synthetic_chain_benchmark(n: int, ticks: int = 1000, seed: int = 0) -> float:
    """Mean wall time [s] of one VDC tick (kinematics, both recursions,
    regressors and the projection update) on a synthetic ``n``-link chain."""
    from .adaptation import project_update
    from .model import nominal_arm_model

    chain, theta, theta_obj = synthetic_chain(n, nominal_arm_model())
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1.0, 1.0, (16, 4, n))
    k_links = np.full((n, 6), 10.0)
    k_obj = np.full(6, 10.0)
    zero6 = np.zeros(6)
    th = np.vstack([theta, theta_obj])
    lower, upper = th - 0.5 * np.abs(th) - 1e-3, th + 0.5 * np.abs(th) + 1e-3
    rho = np.full_like(th, 1e-3)
    t0 = time.perf_counter()
    for k in range(ticks):
        q, dq, dq_r, ddq_r = states[k % 16]
        chain.kinematics(q)
        chain.forward(dq, ddq_r, dq_r, ddq_r)
        chain.backward(th[:n], th[n], k_links, k_obj, zero6, zero6)
        project_update(th, chain.s, rho, lower, upper, 1e-3, out=th)
    return (time.perf_counter() - t0) / ticks
