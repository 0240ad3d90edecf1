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
objects) through compiled kernels (numba), one per concept:
``_joint_kinematics`` (eqs. 1, 3: transforms, world poses, Jacobian),
``_velocity_recursion`` (eqs. 2, 36), ``_wrench_recursion`` (eqs. 29, 34,
37, 5: regressors, control wrenches, adaptation signals and the force
recursion), ``_power_flows`` (eq. 42) and ``state_filter_step`` for
:class:`StateVariableFilter`.  Each visits every body once, so the cost is
linear in the number of links (``synthetic_chain_benchmark``).
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit
from scipy.linalg import expm

from .errors import InvalidParameter, VdcError
from .model import GRAVITY_UP, ArmModel
from .rigid_body import N_THETA, _net_wrench_into, _regressor_into
from .spatial import force_transform, skew

#: Column indices of the per-body stacked state: velocity, required velocity,
#: their time derivatives, and the gravity "acceleration".
_V, _VR, _DV, _DVR, _G = range(5)


def _f64(x) -> np.ndarray:
    """``x`` itself if it is an array (the kernels take any dtype), else as floats."""
    return x if type(x) is np.ndarray else np.asarray(x, dtype=float)


def _shape_error(what: str, arrays, shapes) -> VdcError:
    got = [np.shape(a) for a in arrays]
    return VdcError(f"{what}: expected shapes {list(shapes)}, got {got}")


# ---------------------------------------------------------------- kernels
@njit(cache=True)
def state_filter_channel(coef, c, inv_dt, y, dy, u):
    """One exact step of ``y'' = w^2 (u - y) - 2 zeta w y'`` on channel ``c``.

    ``coef`` rows ``a11, a12, a21, a22, b1, b2`` (the discrete state
    matrix and input vector); ``y[c]``, ``dy[c]`` advance in place with the
    input ``u`` held.  Returns the new ``y``, ``dy`` and the mean second
    derivative over the step ``(dy_{k+1} - dy_k) / dt``.
    """
    y0, dy0 = y[c], dy[c]
    y1 = coef[0, c] * y0 + coef[1, c] * dy0 + coef[4, c] * u
    dy1 = coef[3, c] * dy0 + coef[2, c] * y0 + coef[5, c] * u
    y[c], dy[c] = y1, dy1
    return y1, dy1, dy1 * inv_dt - dy0 * inv_dt


@njit(cache=True)
def state_filter_step(u, coef, inv_dt, y, dy, out_y, out_dy, out_ddy) -> None:
    """``state_filter_channel`` on every channel with input ``u``, outputs into ``out_*``."""
    for c in range(y.shape[0]):
        out_y[c], out_dy[c], out_ddy[c] = state_filter_channel(coef, c, inv_dt, y, dy, u[c])


@njit(cache=True)
def _matmul_into(a, b, out) -> None:
    """``out = a @ b`` for small matrices (no temporaries)."""
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            acc = 0.0
            for k in range(a.shape[1]):
                acc += a[i, k] * b[k, j]
            out[i, j] = acc


@njit(cache=True)
def _joint_kinematics(q, rp, srp, pp, flange_tool_ut, r_flange_tool, p_flange_tool,
                      rloc, u, r_world, p_world, tool_rotation, tool_position, jac, work) -> bool:
    """Eqs. (1), (3) at ``q``: ``B_{i-1}_U_B_i``, world poses of {B_i} and {E}, J in {E}.

    ``B_{i-1}_R_B_i = Rp rot_z(q_i)`` (only its first two columns mix) and
    ``B_{i-1}_U_B_i = [[R, 0], [skew(p) R, R]]`` with the constant
    ``skew(p) Rp`` (``srp``).  Column i of J is ``(B_i_U_E)^T z``,
    accumulated from the tool back (``work``: (2, 6, 6) scratch).  False
    (nothing written) if ``q`` has the wrong length.
    """
    n = rp.shape[0]
    if q.shape[0] != n:
        return False
    for i in range(n):
        c, s = math.cos(q[i]), math.sin(q[i])
        for r in range(3):
            r0 = c * rp[i, r, 0] + s * rp[i, r, 1]
            r1 = c * rp[i, r, 1] - s * rp[i, r, 0]
            r2 = rp[i, r, 2]
            rloc[i, r, 0], rloc[i, r, 1], rloc[i, r, 2] = r0, r1, r2
            u[i, r, 0], u[i, r, 1], u[i, r, 2] = r0, r1, r2
            u[i, 3 + r, 3], u[i, 3 + r, 4], u[i, 3 + r, 5] = r0, r1, r2
            u[i, 3 + r, 0] = c * srp[i, r, 0] + s * srp[i, r, 1]
            u[i, 3 + r, 1] = c * srp[i, r, 1] - s * srp[i, r, 0]
            u[i, 3 + r, 2] = srp[i, r, 2]
    # World poses (the base frame is the world frame).
    for i in range(n):
        for r in range(3):
            if i == 0:
                p_world[i, r] = pp[i, r]
                for k in range(3):
                    r_world[i, r, k] = rloc[i, r, k]
            else:
                acc = p_world[i - 1, r]
                for k in range(3):
                    acc += r_world[i - 1, r, k] * pp[i, k]
                p_world[i, r] = acc
                for k in range(3):
                    acc = 0.0
                    for m in range(3):
                        acc += r_world[i - 1, r, m] * rloc[i, m, k]
                    r_world[i, r, k] = acc
    last = r_world[n - 1]
    _matmul_into(last, r_flange_tool, tool_rotation)
    for r in range(3):
        acc = p_world[n - 1, r]
        for k in range(3):
            acc += last[r, k] * p_flange_tool[k]
        tool_position[r] = acc
    # Jacobian (3): P = (B_n U_E)^T, then P <- P U_i^T going back.
    p, tmp = work[0], work[1]
    p[:, :] = flange_tool_ut
    for i in range(n - 1, -1, -1):
        for r in range(6):
            jac[r, i] = p[r, 5]
        if i > 0:
            for r in range(6):
                for k in range(6):
                    acc = 0.0
                    for m in range(6):
                        acc += p[r, m] * u[i, k, m]
                    tmp[r, k] = acc
            p[:, :] = tmp
    return True


@njit(cache=True)
def _velocity_recursion(u, base_cols, flange_u, tool_u, dq, ddq, dq_r, ddq_r, cols, obj_cols,
                        e_v, dq_copy, dq_r_copy) -> bool:
    """Eqs. (2), (36) and their time derivatives, base to object (module docstring).

    Per link ``X = B_{i-1}_U_B_i^T X_{i-1}`` on all five columns, then the
    joint-rotation term ``dq_i [X v_y, -X v_x, 0, X w_y, -X w_x, 0]`` on the
    derivative columns and ``z dq_i`` (``z dq_ir``, ``z ddq_i``, ``z ddq_ir``).
    ``dq``, ``dq_r`` are kept in ``dq_copy``, ``dq_r_copy`` for the power flows.
    False (nothing written) if an input has the wrong length.
    """
    n = cols.shape[0]
    if not dq.shape[0] == ddq.shape[0] == dq_r.shape[0] == ddq_r.shape[0] == n:
        return False
    for i in range(n):
        dq_copy[i] = dq[i]
        dq_r_copy[i] = dq_r[i]
    for i in range(n):
        x = cols[i]
        prev = base_cols if i == 0 else cols[i - 1]
        for r in range(6):
            for c in range(5):
                acc = 0.0
                for k in range(6):
                    acc += u[i, k, r] * prev[k, c]
                x[r, c] = acc
        w = dq[i]
        for c in (_V, _VR):
            x[0, c + 2] += w * x[1, c]
            x[1, c + 2] -= w * x[0, c]
            x[3, c + 2] += w * x[4, c]
            x[4, c + 2] -= w * x[3, c]
        x[5, _V] += dq[i]
        x[5, _VR] += dq_r[i]
        x[5, _DV] += ddq[i]
        x[5, _DVR] += ddq_r[i]
    last = cols[n - 1]
    for r in range(6):
        for c in range(5):
            acc = 0.0
            for k in range(6):
                acc += flange_u[k, r] * last[k, c]
            obj_cols[r, c] = acc
    for r in range(6):
        acc = 0.0
        for k in range(6):
            acc += tool_u[k, r] * obj_cols[k, _V]
        e_v[r] = acc
    return True


@njit(cache=True)
def _body_wrenches(x, theta, k, y, b, net_r, net_a, s) -> None:
    """Required and actual net wrench of one body and its adaptation signal.

    ``F_r* = Y(dV_r, V_r, w, g) theta + K (V_r - V)`` (eqs. 29, 34, 37),
    ``F* = Y(dV, V, w, g) theta`` and ``s = Y_r^T (V_r - V)`` (eq. 32), from
    the body's columns ``x`` (6, 5); ``y`` is (6, 13) scratch.
    """
    w = x[3:, _V]
    g = x[:3, _G]
    _regressor_into(x[:, _DVR], x[:, _VR], w, g, y)
    _net_wrench_into(theta, x[:, _DV], x[:, _V], w, g, net_a[b])
    for r in range(6):
        acc_r = 0.0
        for j in range(N_THETA):
            acc_r += y[r, j] * theta[j]
        net_r[b, r] = acc_r + k[r] * (x[r, _VR] - x[r, _V])
    for j in range(N_THETA):
        acc = 0.0
        for r in range(6):
            acc += y[r, j] * (x[r, _VR] - x[r, _V])
        s[b, j] = acc


@njit(cache=True)
def _wrench_recursion(cols, obj_cols, theta_links, theta_obj, k_links, k_obj, ef_required,
                      ef_actual, u, flange_u, tool_u, y, ef, net_r, net_a, s, obj_f, f, tau_r,
                      tau_a) -> bool:
    """Net wrenches of every body, then eqs. (34), (37), (5) from the tool back.

    ``T_O F = O F* + O_U_E E F``, ``B_n F = B_n F* + B_n_U_T_O T_O F``,
    ``B_i F = B_i F* + B_i_U_B_{i+1} B_{i+1} F`` on the columns
    ``[required, actual]`` (``ef`` (6, 2) gets ``[E F_r, E F]``);
    ``tau = z^T B_i F`` (eq. 7).  False (nothing written) on a wrong shape.
    """
    n = cols.shape[0]
    if (theta_links.shape != (n, N_THETA) or theta_obj.shape[0] != N_THETA
            or k_links.shape != (n, 6) or k_obj.shape[0] != 6 or ef_required.shape[0] != 6
            or ef_actual.shape[0] != 6):
        return False
    for r in range(6):
        ef[r, 0] = ef_required[r]
        ef[r, 1] = ef_actual[r]
    for b in range(n):
        _body_wrenches(cols[b], theta_links[b], k_links[b], y, b, net_r, net_a, s)
    _body_wrenches(obj_cols, theta_obj, k_obj, y, n, net_r, net_a, s)
    _matmul_into(tool_u, ef, obj_f)
    for r in range(6):
        obj_f[r, 0] += net_r[n, r]
        obj_f[r, 1] += net_a[n, r]
    _matmul_into(flange_u, obj_f, f[n - 1])
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            _matmul_into(u[i + 1], f[i + 1], f[i])
        for r in range(6):
            f[i, r, 0] += net_r[i, r]
            f[i, r, 1] += net_a[i, r]
        tau_r[i] = f[i, 5, 0]
        tau_a[i] = f[i, 5, 1]
    return True


@njit(cache=True)
def _power_flows(cols, f, obj_cols, obj_f, dq, dq_r, e_v_required, e_v, ef, out) -> bool:
    """Eq. (42) at B_1..B_n, T_2..T_n, T_O and E (see ``VdcChain.power_flows``);
    False (nothing written) on a wrong shape."""
    n = cols.shape[0]
    if e_v_required.shape[0] != 6 or out.shape[0] != 2 * n + 1:
        return False
    for i in range(n):
        acc = 0.0
        for r in range(6):
            acc += (cols[i, r, _VR] - cols[i, r, _V]) * (f[i, r, 0] - f[i, r, 1])
        out[i] = acc
    for i in range(1, n):
        out[n + i - 1] = out[i] - (dq_r[i] - dq[i]) * (f[i, 5, 0] - f[i, 5, 1])
    acc_o = 0.0
    acc_e = 0.0
    for r in range(6):
        acc_o += (obj_cols[r, _VR] - obj_cols[r, _V]) * (obj_f[r, 0] - obj_f[r, 1])
        acc_e += (e_v_required[r] - e_v[r]) * (ef[r, 0] - ef[r, 1])
    out[2 * n - 1] = acc_o
    out[2 * n] = acc_e
    return True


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
            raise InvalidParameter(f"cutoff_hz must be in (0, {0.5 / dt}) Hz, got {cutoff_hz}")
        coef = np.zeros((6, n_channels))  # rows a11, a12, a21, a22, b1, b2
        for k, fc in enumerate(cutoffs):
            w = 2.0 * np.pi * fc
            a = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
            b = np.array([0.0, w * w])
            ad = expm(a * dt)
            bd = np.linalg.solve(a, (ad - np.eye(2)) @ b)
            coef[:4, k] = ad.ravel()
            coef[4:, k] = bd
        self._coef = coef
        self._dt = float(dt)
        self._n = int(n_channels)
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

    def compiled_state(self) -> tuple:
        """``(coef, 1 / dt, y, dy, out_y, out_dy, out_ddy)``: the arguments of
        ``state_filter_step`` after the input, so that a compiled caller can
        run this filter inside its own kernel (the outputs are ``update``'s views)."""
        return (self._coef, 1.0 / self._dt, self.y, self.dy, *self._out)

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
        u = _f64(u)
        if u.shape != (self._n,):
            u = np.broadcast_to(u, (self._n,))
        out_y, out_dy, out_ddy = self._out
        state_filter_step(u, self._coef, 1.0 / self._dt, self.y, self.dy, out_y, out_dy, out_ddy)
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
            raise InvalidParameter(f"joint placements must be (n,3,3) and (n,3), got {rp.shape}, {pp.shape}")
        g = np.asarray(gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise InvalidParameter(f"gravity must be a finite 3-vector, got {gravity}")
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
        if not _joint_kinematics(
            q, self._rp, self._sp_rp, self._pp, self._flange_tool_Ut,
            self._r_flange_tool, self._p_flange_tool, self._rloc, self.U, self.R_world,
            self.p_world, self.tool_rotation, self.tool_position, self.J, self._work,
        ):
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


def synthetic_chain(n: int, arm: ArmModel) -> tuple[VdcChain, np.ndarray, np.ndarray]:
    """A chain of ``n`` Gen3-like links (the 7 Gen3 links repeated) and its parameters."""
    if n < 1:
        raise InvalidParameter(f"n must be >= 1, got {n}")
    rp, pp, flange, tool = _arm_placements(arm)
    idx = [i % rp.shape[0] for i in range(n)]
    chain = VdcChain(rp[idx], pp[idx], flange, tool)
    theta = np.stack([arm.links[i].theta() for i in idx])
    return chain, theta, arm.obj.theta()


def synthetic_chain_benchmark(n: int, ticks: int = 1000, seed: int = 0) -> float:
    """Median wall time [s] of one VDC tick (kinematics with the Jacobian of
    eq. 3, both recursions, regressors and the projection update) on a
    synthetic ``n``-link chain; the median keeps other processes' load out."""
    from .adaptation import project_step
    from .model import nominal_arm_model

    if ticks < 1:
        raise InvalidParameter(f"ticks must be >= 1, got {ticks}")
    chain, theta, theta_obj = synthetic_chain(n, nominal_arm_model())
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1.0, 1.0, (16, 4, n))
    k_links = np.full((n, 6), 10.0)
    k_obj = np.full(6, 10.0)
    zero6 = np.zeros(6)
    th = np.vstack([theta, theta_obj])
    th_links, th_obj = th[:n], th[n]
    lower, upper = th - 0.5 * np.abs(th) - 1e-3, th + 0.5 * np.abs(th) + 1e-3
    rho = np.full_like(th, 1e-3)
    times = np.empty(ticks)
    clock = time.perf_counter
    for k in range(ticks):
        q, dq, dq_r, ddq_r = states[k % 16]
        t0 = clock()
        chain.kinematics(q)
        chain.forward(dq, ddq_r, dq_r, ddq_r)
        chain.backward(th_links, th_obj, k_links, k_obj, zero6, zero6)
        project_step(th, chain.s, rho, lower, upper, 1e-3, th)
        times[k] = clock() - t0
    return float(np.median(times))
