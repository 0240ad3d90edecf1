"""Compiled (numba) kernels of the VDC recursions, one per concept.

``_joint_kinematics`` (eqs. 1, 3: transforms, world poses, Jacobian),
``_velocity_recursion`` (eqs. 2, 36), ``_wrench_recursion`` (eqs. 29, 34,
37, 5: regressors, control wrenches, adaptation signals and the force
recursion) and ``_power_flows`` (eq. 42). They work on plain preallocated
arrays laid out by :class:`controller.vdc.VdcChain`; each visits every body
once, so the cost is linear in the number of links.
"""

from __future__ import annotations

import math

from numba import njit

from .rigid_body import N_THETA, _net_wrench_into, _regressor_into

#: Column indices of the per-body stacked state: velocity, required velocity,
#: their time derivatives, and the gravity "acceleration".
_V, _VR, _DV, _DVR, _G = range(5)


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


@njit(cache=True)
def _chain_step(u, base_cols, flange_u, tool_u, dq, ddq, dq_r, ddq_r, cols, obj_cols, e_v,
                dq_copy, dq_r_copy, theta_links, theta_obj, k_links, k_obj, ef_required,
                ef_actual, y, ef, net_r, net_a, s, obj_f, f, tau_r, tau_a, e_v_required,
                power) -> bool:
    """``_velocity_recursion``, ``_wrench_recursion`` and ``_power_flows`` in one
    call: one tick of the chain for the price of one dispatch. False as soon as
    one of them finds a wrong shape (the later ones then write nothing)."""
    return (_velocity_recursion(u, base_cols, flange_u, tool_u, dq, ddq, dq_r, ddq_r, cols,
                                obj_cols, e_v, dq_copy, dq_r_copy)
            and _wrench_recursion(cols, obj_cols, theta_links, theta_obj, k_links, k_obj,
                                  ef_required, ef_actual, u, flange_u, tool_u, y, ef, net_r,
                                  net_a, s, obj_f, f, tau_r, tau_a)
            and _power_flows(cols, f, obj_cols, obj_f, dq_copy, dq_r_copy, e_v_required, e_v,
                             ef, power))
