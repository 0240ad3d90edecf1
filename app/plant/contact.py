"""The obstacle: a horizontal surface touched by the tool point {E} only.

A penalty contact, normal force ``k pen + d dpen/dt`` (clamped >= 0, only
while ``pen > 0``) and a smoothed Coulomb tangential force. The plant
evaluates it once per tick from the state at the start of the tick and holds
it for that tick's physics sub-steps (applied at {E} with ``mj_applyFT``).
The force is explicit and held for 1 ms, which bounds the slopes accepted
(see ``CONTACT_MAX_FRICTION_SLOPE`` and ``PlantParameters``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

#: Tangential speed [m/s] below which the obstacle's Coulomb friction is
#: linear in the speed (smoothing of sign(v)).
CONTACT_SMOOTHING_SPEED = 0.005
#: Largest tangential damping slope [N s/m] of the smoothed friction: a
#: viscous slope above ``~2 m_eff / T`` chatters when held for a tick T
#: (README, "The simulated robot"). ``v_s`` grows with ``mu f_n`` to keep the
#: slope at most this value.
CONTACT_MAX_FRICTION_SLOPE = 300.0


@dataclass(frozen=True)
class ObstacleSettings:
    """Current obstacle: see the ``obstacle_*`` fields of ``PlantParameters``."""

    enabled: bool
    height: float
    stiffness: float
    damping: float
    friction: float

    @classmethod
    def of(cls, params) -> "ObstacleSettings":
        """The obstacle described by a (validated) ``PlantParameters``."""
        return cls(enabled=params.obstacle_enabled, height=params.obstacle_height,
                   stiffness=params.obstacle_stiffness, damping=params.obstacle_damping,
                   friction=params.obstacle_friction)


@njit(cache=True)
def penalty_contact(pos: np.ndarray, vel: np.ndarray, enabled: bool, height: float,
                    stiffness: float, damping: float, friction: float,
                    out: np.ndarray) -> bool:
    """Penalty contact of {E} with the surface ``z = height`` (world).

    ``f_n = max(0, k pen + d dpen/dt)`` while ``pen = height - z > 0``;
    tangential ``f_t = -mu f_n v_t / max(|v_t|, v_s)`` with
    ``v_s = max(CONTACT_SMOOTHING_SPEED, mu f_n / CONTACT_MAX_FRICTION_SLOPE)``
    (Coulomb friction, linear below ``v_s``); no moment (point contact).
    Writes the wrench at {E} (world axes) into ``out`` (6,) and returns
    whether {E} penetrates the enabled surface.
    """
    out[:] = 0.0
    pen = height - pos[2]
    if not enabled or pen <= 0.0:
        return False
    normal = stiffness * pen - damping * vel[2]
    if normal <= 0.0:
        return True
    vx, vy = vel[0], vel[1]
    limit = friction * normal
    smoothing = max(CONTACT_SMOOTHING_SPEED, limit / CONTACT_MAX_FRICTION_SLOPE)
    scale = -limit / max(math.hypot(vx, vy), smoothing)
    out[0] = scale * vx
    out[1] = scale * vy
    out[2] = normal
    return True
