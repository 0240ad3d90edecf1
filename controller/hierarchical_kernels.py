"""Compiled (numba) kernels of the controller's tick: input checks, the task-space
motion of eqs. 19 and 35 (measured twist, orientation error, damped pseudo-inverse,
required joint motion) and the motor torque saturation."""

from __future__ import annotations

import math

import numpy as np
from numba import literal_unroll, njit

from .admittance import required_twist
from .filters import sos_step
from .joint_limits import clamp_to_limits, limit_barrier, limit_speed
from .limit_anti_windup import any_held, blocked_motion
from .small_linalg import cholesky_factor, cholesky_solve, gram
from .bound_arrays import f8_1d, f8_2d, f8_3d
from .state_filter import state_filter_step




@njit(cache=True)
def _vectors_ok(arrays, sizes) -> bool:
    """Every array is a vector of its size with finite entries."""
    k = 0
    for a in literal_unroll(arrays):
        if a.ndim != 1 or a.shape[0] != sizes[k]:
            return False
        for v in a:
            if not math.isfinite(v):
                return False
        k += 1
    return True


@njit(cache=True)
def _saturate(tau, limit, out) -> None:
    """``out = clip(tau, -limit, limit)`` (motor torque saturation)."""
    for i in range(tau.shape[0]):
        out[i] = min(max(tau[i], -limit[i]), limit[i])


# ---------------------------------------------------------------- kernels
@njit(cache=True)
def _measured_twist(jac, dq, rot, twist, twist_prev, inv_dt, acc_raw, sos_b, sos_a, sos_z,
                    acc) -> None:
    """World twist of {E}, ``[R v; R w]`` with ``[v; w] = J dq`` (eq. 3), its
    finite difference ``(twist - twist_prev) / dt`` and that low-passed into
    ``acc`` by the Butterworth filter ``(sos_b, sos_a, sos_z)`` (section 5.1)."""
    for h in range(2):  # linear, angular
        e0 = e1 = e2 = 0.0  # {E} axes
        for c in range(dq.shape[0]):
            e0 += jac[3 * h, c] * dq[c]
            e1 += jac[3 * h + 1, c] * dq[c]
            e2 += jac[3 * h + 2, c] * dq[c]
        for j in range(3):
            twist[3 * h + j] = rot[j, 0] * e0 + rot[j, 1] * e1 + rot[j, 2] * e2
    for i in range(6):
        acc_raw[i] = (twist[i] - twist_prev[i]) * inv_dt
        twist_prev[i] = twist[i]
    sos_step(sos_b, sos_a, sos_z, acc_raw, acc)


@njit(cache=True)
def _orientation_error(r_desired, r_actual, out) -> None:
    """Rotation vector [rad] (world axes) taking ``r_actual`` to ``r_desired``
    (``spatial.orientation_error``, compiled)."""
    e = np.empty((3, 3))  # r_desired r_actual^T
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += r_desired[i, k] * r_actual[j, k]
            e[i, j] = acc
    ax, ay, az = e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]
    cos_angle = min(max((e[0, 0] + e[1, 1] + e[2, 2] - 1.0) * 0.5, -1.0), 1.0)
    angle = math.acos(cos_angle)
    sin_angle = math.sin(angle)
    # Near identity the vee of the skew part is already the rotation vector.
    scale = 0.5 if sin_angle < 1e-9 else angle / (2.0 * sin_angle)
    out[0], out[1], out[2] = ax * scale, ay * scale, az * scale


@njit(cache=True)
def _damped_pseudo_inverse(jac, rhs, thr2, max_damping2, a, low, sol) -> float:
    """``sol = (J J^T + lambda^2 I)^-1 rhs`` with the damping of eq. (35)
    (module docstring); returns ``lambda^2``.

    ``lambda^2 = max_damping^2 (1 - s_min^2 / threshold^2)`` below the
    threshold, else 0.  ``s_min^2 >= threshold^2`` exactly when
    ``J J^T - threshold^2 I`` is positive semi-definite, so one Cholesky
    decides the normal case; the eigenvalue is computed only near a
    singularity.  ``a``, ``low`` (6, 6) scratch, ``rhs``, ``sol`` (6, k).
    """
    rows = jac.shape[0]
    gram(jac, a)
    damping2 = 0.0
    for i in range(rows):  # low = J J^T - threshold^2 I, factored in place
        for j in range(i + 1):
            low[i, j] = a[i, j] - (thr2 if i == j else 0.0)
    if not cholesky_factor(low, low):
        s_min2 = np.linalg.eigvalsh(a)[0]
        if s_min2 < thr2:
            damping2 = max_damping2 * (1.0 - max(s_min2, 0.0) / thr2)
            for i in range(rows):
                a[i, i] += damping2
    if cholesky_factor(a, low):
        for c in range(rhs.shape[1]):
            cholesky_solve(low, rhs[:, c], sol[:, c])
    else:  # singular and undamped (pinv_damping = 0): whatever LU makes of it
        sol[:, :] = np.linalg.solve(a, rhs)
    return damping2


@njit(cache=True)
def _excess(q, lim_stops, lim_params, dq, c) -> float:
    """How far joint ``c``'s ``dq`` [rad/s] passes the velocity damper's bound
    (``clamp_to_limits``), < 0 short of it (-inf for a continuous joint)."""
    high = max(lim_params[0] * (lim_stops[1, c] - q[c]), -lim_params[3])
    low = min(-lim_params[0] * (q[c] - lim_stops[0, c]), lim_params[3])
    return max(dq[c] - high, low - dq[c])


@njit(cache=True)
def _kept(q, lim_stops, lim_params, unclamped, dq_r, c) -> bool:
    """Whether the re-solution keeps joint ``c`` at its value: the damper changed it,
    or its unclamped velocity is within ``resolve_margin`` of the bound."""
    return dq_r[c] != unclamped[c] or (
        lim_params[7] > 0.0 and _excess(q, lim_stops, lim_params, unclamped, c) > -lim_params[7])


@njit(cache=True)
def _resolve_with_held_joints(jac, ev_r, post, unclamped, dq_r, jac_held, thr2, max_damping2, work,
                              q, lim_stops, lim_params) -> None:
    """(35) again with the joints at the velocity damper's bound kept at their value.

    A joint whose ``dq_r`` the damper changed (``unclamped`` before it), or whose
    unclamped velocity is within ``resolve_margin`` (``lim_params[7]`` [rad/s]) of
    its damper bound, keeps its (clamped) value; the required twist less those
    joints' share is resolved over the other joints alone (their columns of
    ``jac``, the kept ones zeroed in ``jac_held``), with their part of ``post`` in
    the null space, and the damper is applied once more. Without it the other
    joints keep the share the first solution gave them assuming the held joint
    moved, so the tool moves off the required twist along the held direction.
    Nothing changes while no joint is held (nor, with a margin, near its bound).

    Continuity: with the same damping both solutions agree at a zero cut, but
    the held Jacobian's smallest singular value is smaller, so its damping can be
    larger and the re-solution would jump as the damper engages. The other
    joints therefore get ``unclamped + w (resolved - unclamped)``, with
    ``w = min(1, level / resolve_blend)`` (``lim_params[6]`` [rad/s]) and ``level``
    the larger of the largest change the damper made and the largest amount by
    which an unclamped velocity passes its bound plus ``resolve_margin``:
    continuous in the state, the full re-solution once the damper cuts more than
    ``resolve_blend`` (less the margin). Its pseudo-inverse is damped as the first
    solution's (``thr2``, ``max_damping2``), or from ``resolve_damping``
    (``lim_params[9]``) where that is larger.
    """
    n = dq_r.shape[0]
    margin = lim_params[7]
    level = 0.0
    for c in range(n):
        level = max(level, abs(dq_r[c] - unclamped[c]))
        if margin > 0.0:
            level = max(level, _excess(q, lim_stops, lim_params, unclamped, c) + margin)
    if level == 0.0:
        return
    weight = min(1.0, level / lim_params[6])
    held2 = lim_params[9] * lim_params[9]  # resolve_damping (0: the first solution's damping)
    thr2, max_damping2 = max(thr2, held2), max(max_damping2, held2)
    rhs, sol = work[1, :, :2], work[2, :, :2]
    for r in range(6):
        v = ev_r[r]
        acc_jp = 0.0
        for c in range(n):
            if _kept(q, lim_stops, lim_params, unclamped, dq_r, c):
                v -= jac[r, c] * dq_r[c]
                jac_held[r, c] = 0.0
            else:
                jac_held[r, c] = jac[r, c]
                acc_jp += jac[r, c] * post[c]
        rhs[r, 0] = v
        rhs[r, 1] = acc_jp
    _damped_pseudo_inverse(jac_held, rhs, thr2, max_damping2, work[3], work[4], sol)
    for c in range(n):
        if not _kept(q, lim_stops, lim_params, unclamped, dq_r, c):
            acc_q = 0.0
            for r in range(6):
                acc_q += jac_held[r, c] * (sol[r, 0] - sol[r, 1])
            dq_r[c] = unclamped[c] + weight * (acc_q + post[c] - unclamped[c])
    clamp_to_limits(q, lim_stops, lim_params, dq_r)


@njit(cache=True)
def _required_motion(jac, rot, x, x_d, r_desired, xd_dot, xd_ddot, acc, f_e, f_d, q, q_ref,
                     dq, lam, posture_gain, posture_damping, thr2, max_damping2, work, post, twist_r, ev_r, dq_r,
                     ef_r, ef, pair, svf_coef, svf_inv_dt, svf_y, svf_dy, svf_out_y, svf_out_dy,
                     svf_out_ddy, lim_stops, lim_params, jac_held, blocked) -> None:
    """From the measured state to the required joint velocity, in place.

    The admittance (19) in world axes (``admittance.required_twist``, with
    ``w_d = 0``, ``al_d = 0``), the required twist in {E}
    ``E V_r = [R^T xr_dot; R^T w_r]`` (26), the redundancy resolution (35)
    ``dq_r = J# E V_r + (I - J# J) post`` with ``post = k_p (q_ref - q) - k_v dq``,
    the wrenches the object exerts on the environment in {E} axes
    ``E F = -[R^T f; R^T n]`` (28, 5), and ``pair = [dq_r, dq]`` through the
    differentiator ``svf_*`` (a ``StateVariableFilter``: ``svf_out_dy`` holds
    ``[ddq_r, ddq]``).  ``work`` (5, 6, 6) scratch, ``post`` (n,).  Joint
    limits (``controller.joint_limits``, ``lim_*``): a barrier in ``post``, the
    speed limit on the whole solution (``limit_speed``, ``ev_r`` and ``post`` scaled
    with it) and the velocity damper on ``dq_r``, before the differentiator; with
    ``lim_params[4]`` set, the joints the damper held are then kept at their
    bound and (35) is solved again for the others (``_resolve_with_held_joints``),
    ``jac_held`` (6, n) scratch; with ``lim_params[5]`` set, ``blocked`` (3,) is
    then the world linear velocity the held joints leave undone [m/s]
    (``controller.limit_anti_windup.blocked_motion``), else, and while no joint
    is held, zero.
    """
    n = q.shape[0]
    blocked[0] = blocked[1] = blocked[2] = 0.0
    pos_err, ori_err, w_d = work[0, 0, :3], work[0, 1, :3], work[0, 2, :3]
    acc_d, werr = work[0, 3], work[0, 4]
    for i in range(3):
        pos_err[i] = x_d[i] - x[i]
        w_d[i] = 0.0
        acc_d[i] = xd_ddot[i]
        acc_d[3 + i] = 0.0
    for i in range(6):
        werr[i] = f_e[i] - f_d[i]
    _orientation_error(r_desired, rot, ori_err)
    required_twist(lam, pos_err, ori_err, xd_dot, w_d, acc_d, acc, werr, twist_r)
    for h in range(2):  # R^T on both halves
        for j in range(3):
            v = 0.0
            fr = 0.0
            fa = 0.0
            for k in range(3):
                v += twist_r[3 * h + k] * rot[k, j]
                fr += f_d[3 * h + k] * rot[k, j]
                fa += f_e[3 * h + k] * rot[k, j]
            ev_r[3 * h + j] = v
            ef_r[3 * h + j] = -fr
            ef[3 * h + j] = -fa
    # (35): solve for both right-hand sides [E V_r, J post] at once.
    rhs, sol = work[1, :, :2], work[2, :, :2]
    for c in range(n):
        post[c] = posture_gain * (q_ref[c] - q[c]) - posture_damping * dq[c]
    limit_barrier(q, lim_stops, lim_params, post)
    for r in range(6):
        acc_jp = 0.0
        for c in range(n):
            acc_jp += jac[r, c] * post[c]
        rhs[r, 0] = ev_r[r]
        rhs[r, 1] = acc_jp
    _damped_pseudo_inverse(jac, rhs, thr2, max_damping2, work[3], work[4], sol)
    for c in range(n):
        acc_q = 0.0
        for r in range(6):
            acc_q += jac[r, c] * (sol[r, 0] - sol[r, 1])
        dq_r[c] = acc_q + post[c]
    limit_speed(lim_params, dq_r, ev_r, post)
    for c in range(n):
        pair[c] = dq_r[c]  # the unclamped dq_r, until the pair is filled below
    clamp_to_limits(q, lim_stops, lim_params, dq_r)
    held = any_held(pair, dq_r)
    if lim_params[4] > 0.0 and (held or lim_params[7] > 0.0):
        _resolve_with_held_joints(jac, ev_r, post, pair, dq_r, jac_held, thr2, max_damping2, work,
                                  q, lim_stops, lim_params)
    if held and lim_params[5] > 0.0:
        blocked_motion(jac, rot, ev_r, dq_r, blocked)
    for c in range(n):
        pair[c] = dq_r[c]
        pair[n + c] = dq[c]
    state_filter_step(pair, svf_coef, svf_inv_dt, svf_y, svf_dy, svf_out_y, svf_out_dy,
                      svf_out_ddy)


@njit(cache=True)
def _measured_twist_bound(t, dq, inv_dt) -> None:
    """``_measured_twist`` with its arrays but ``dq`` bound in ``t``
    (``controller.bound_arrays``; rows: jac, rot, twist, twist_prev, acc_raw,
    sos_b, sos_a, sos_z, acc)."""
    _measured_twist(f8_2d(t, 0), dq, f8_2d(t, 1), f8_1d(t, 2), f8_1d(t, 3), inv_dt, f8_1d(t, 4),
                    f8_2d(t, 5), f8_2d(t, 6), f8_3d(t, 7), f8_1d(t, 8))


@njit(cache=True)
def _required_motion_bound(t, x_d, r_desired, xd_dot, xd_ddot, f_e, f_d, q, dq, lam,
                           posture_gain, posture_damping, thr2, max_damping2, svf_inv_dt) -> None:
    """``_required_motion`` with the controller's own arrays bound in ``t``
    (rows: jac, rot, x, acc, q_ref, work, post, twist_r, ev_r, dq_r, ef_r, ef,
    pair, svf_coef, svf_y, svf_dy, svf_out_y, svf_out_dy, svf_out_ddy,
    lim_stops, lim_params, jac_held, blocked)."""
    _required_motion(f8_2d(t, 0), f8_2d(t, 1), f8_1d(t, 2), x_d, r_desired, xd_dot, xd_ddot,
                     f8_1d(t, 3), f_e, f_d, q, f8_1d(t, 4), dq, lam, posture_gain,
                     posture_damping, thr2, max_damping2, f8_3d(t, 5), f8_1d(t, 6),
                     f8_1d(t, 7), f8_1d(t, 8), f8_1d(t, 9), f8_1d(t, 10), f8_1d(t, 11),
                     f8_1d(t, 12), f8_2d(t, 13), svf_inv_dt, f8_1d(t, 14), f8_1d(t, 15),
                     f8_1d(t, 16), f8_1d(t, 17), f8_1d(t, 18), f8_2d(t, 19), f8_1d(t, 20),
                     f8_2d(t, 21), f8_1d(t, 22))
