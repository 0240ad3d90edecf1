"""Anti-windup of the virtual-model admittance at a soft joint limit.

The velocity damper (``controller.joint_limits.clamp_to_limits``) caps a joint's
required velocity at its bound near its stop, and the redundancy resolution (35)
is solved again for the other joints (``resolve_held``). What the other joints
cannot give is a tool motion the arm will not make. The virtual-model form of
the admittance (``controller.admittance``, "Forms") integrates its own position
``x_c`` and velocity ``v_c``: under a force along that direction (a push, or at
rest a small bias of the force estimate with ``K_d = 0``) it moves on without
end, the tracking term ``k_t (x_c - x)`` grows, the required velocity keeps
pushing the held joint into its stop, and a push away must first unwind the
model's lead before the arm moves.

Contract
    :func:`blocked_motion` (compiled, called by ``_required_motion`` only when the
    damper held a joint): ``blocked`` (3,) becomes the linear part, in world axes
    [m/s], of what the final required joint velocity leaves of the required twist,
    ``R (E V_r - J dq_r)``; zero while no joint is held.

    :func:`hold_virtual_model` (after the tick's kernel, virtual-model form only):
    when ``|blocked|`` exceeds ``BLOCKED_SPEED`` (below it the other joints gave
    the twist up to rounding), with ``u`` its unit direction, the model's velocity
    loses its component along ``u`` when positive, and its position its lead
    ``(x_c - x) . u`` over the tool when positive. The model then stops where the
    arm stops along what the stop blocks and follows the arm back from there, so
    a force away from the stop moves the arm at once. Nothing changes in any
    other direction, nor while no joint is held.

    The required-velocity form (eq. 19) has no state of its own along the
    blocked direction: its required velocity is the present force and error,
    held by the damper as they are.
"""

from __future__ import annotations

import math

from numba import njit

#: The least blocked tool speed that holds the virtual model [m/s].
BLOCKED_SPEED = 1e-4


@njit(cache=True)
def any_held(unclamped, dq_r) -> bool:
    """Whether the damper changed some component of ``dq_r`` (n,) from ``unclamped``."""
    for c in range(dq_r.shape[0]):
        if dq_r[c] != unclamped[c]:
            return True
    return False


@njit(cache=True)
def blocked_motion(jac, rot, ev_r, dq_r, blocked) -> None:
    """``blocked = R (ev_r - J dq_r)[:3]`` [m/s]: the linear tool velocity the final
    ``dq_r`` (n,) [rad/s] leaves of the required twist ``ev_r`` (6,) in {E}
    (``jac`` (6, n) in {E}, ``rot`` the tool rotation)."""
    for j in range(3):
        blocked[j] = 0.0
    for r in range(3):
        e = ev_r[r]
        for c in range(dq_r.shape[0]):
            e -= jac[r, c] * dq_r[c]
        for j in range(3):
            blocked[j] += rot[j, r] * e


@njit(cache=True)
def hold_virtual_model(state, x, blocked) -> None:
    """Keep the virtual model's ``x_c`` [m], ``v_c`` [m/s] (rows 0, 1 of ``state``)
    from moving along ``blocked`` (3,) [m/s] ahead of the tool at ``x`` [m]
    (module docstring)."""
    norm = math.sqrt(blocked[0] ** 2 + blocked[1] ** 2 + blocked[2] ** 2)
    if norm <= BLOCKED_SPEED:
        return
    lead = 0.0
    speed = 0.0
    for i in range(3):
        lead += (state[0, i] - x[i]) * blocked[i] / norm
        speed += state[1, i] * blocked[i] / norm
    for i in range(3):
        if lead > 0.0:
            state[0, i] -= lead * blocked[i] / norm
        if speed > 0.0:
            state[1, i] -= speed * blocked[i] / norm


__all__ = ["BLOCKED_SPEED", "any_held", "blocked_motion", "hold_virtual_model"]
