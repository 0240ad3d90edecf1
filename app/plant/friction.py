"""Friction richer than eq. 8: Stribeck and load-dependent Coulomb friction.

MuJoCo has no Stribeck friction. ``StribeckLoadFriction`` sets, once per tick
and from the state at the start of the tick, each joint's ``frictionloss``
(MuJoCo's constraint-based Coulomb friction, which the model compiles with
``solreffriction = 2h``) to

    f_c + f_st exp(-(dq / v_st)^2) + mu |tau_t| ,

on the link and on the motor side. A frictionloss constraint only resists
motion, never drives it, so the richer friction stays as stable as the plain
one; the viscous part stays MuJoCo's joint damping. The observer's model (eq.
8, constant ``f_c``) then faces a real mismatch.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

from .parameters import PlantParameters
from .sensors import SLICES

_TAU_TRUE = SLICES["tau_t_true"].start


@njit(cache=True)
def update_friction(qvel, adr, buf, coulomb, stribeck, load, inv_stribeck_velocity,
                    frictionloss):
    """Per-joint Coulomb level of this tick into ``frictionloss`` (MuJoCo's dof array).

    ``coulomb``, ``stribeck``: (2, n) link and motor ``f_c``, ``f_st`` [N m];
    ``load``: (2,) ``mu`` [-]; rows of ``adr`` 2 and 3 are the link and motor
    dof addresses. Level ``f_c + f_st exp(-(v / v_st)^2) + mu |tau_t|`` with
    the true velocity and spring torque at the start of the tick.
    """
    for side in range(2):
        for i in range(adr.shape[1]):
            dof = adr[2 + side, i]
            x = qvel[dof] * inv_stribeck_velocity
            frictionloss[dof] = (coulomb[side, i] + stribeck[side, i] * math.exp(-x * x)
                                 + load[side] * abs(buf[_TAU_TRUE + i]))


def dof_friction_torque(model: mujoco.MjModel, data: mujoco.MjData, dofs: np.ndarray) -> np.ndarray:
    """The friction torque resisting each of ``dofs`` in MuJoCo's last step [N m].

    Joint damping (``qfrc_damper``) plus the force of each dof's
    ``frictionloss`` constraint (``efc_force`` of the rows of type
    ``mjCNSTR_FRICTION_DOF``; their Jacobian is the unit vector of the dof),
    with the sign of eq. (8): positive against positive motion. At rest it is
    the static friction the constraint holds, which no model of the velocity
    gives.
    """
    force = data.qfrc_damper.copy()
    n = data.nefc
    rows = np.flatnonzero(data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
    np.add.at(force, data.efc_id[rows], data.efc_force[rows])
    return -force[dofs]


def dof_friction_sticking(data: mujoco.MjData, dofs: np.ndarray) -> np.ndarray:
    """Whether each of ``dofs`` was held by static friction in MuJoCo's last step (bool).

    A ``frictionloss`` constraint row is in its quadratic zone while it holds
    the dof (the force below the Coulomb level, what static friction does) and
    in a linear one while the dof slides (the force at the level);
    ``efc_state`` says which. A dof with no friction row is not held.
    """
    n = data.nefc
    rows = np.flatnonzero((data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
                          & (data.efc_state[:n] == mujoco.mjtConstraintState.mjCNSTRSTATE_QUADRATIC))
    held = np.zeros(data.qvel.shape[0], dtype=bool)
    held[data.efc_id[rows]] = True
    return held[dofs]


class StribeckLoadFriction:
    """The per-tick friction update of one plant (see the module docstring).

    Args:
        params: the plant's parameters (its ``friction`` group: ``*_coulomb``,
            ``*_stribeck``, ``stribeck_velocity``, ``*_load_friction``).
        model: the plant's MuJoCo model; its ``dof_frictionloss`` is written.
        adr: the plant's address rows (q, phi qpos; q, phi dof).
    """

    def __init__(self, params: PlantParameters, model: mujoco.MjModel, adr: np.ndarray) -> None:
        f = params.friction
        self._coulomb = np.array([f.link_coulomb, f.motor_coulomb])
        self._stribeck = np.array([f.link_stribeck, f.motor_stribeck])
        self._load = np.array([f.link_load_friction, f.motor_load_friction])
        self._inv_v = 1.0 / f.stribeck_velocity
        self._frictionloss = model.dof_frictionloss
        self._adr = adr

    @staticmethod
    def needed(params: PlantParameters) -> bool:
        """Whether ``params`` ask for more than eq. 8's constant Coulomb level."""
        f = params.friction
        return bool(np.any(f.link_stribeck > 0) or np.any(f.motor_stribeck > 0)
                    or f.link_load_friction > 0 or f.motor_load_friction > 0)

    def update(self, qvel: np.ndarray, buf: np.ndarray) -> None:
        """Set this tick's Coulomb levels from the velocities and spring torques now."""
        update_friction(qvel, self._adr, buf, self._coulomb, self._stribeck, self._load,
                        self._inv_v, self._frictionloss)

    def reset(self) -> None:
        """Back to the constant levels of eq. 8 (the state is at rest)."""
        for side in range(2):
            self._frictionloss[self._adr[2 + side]] = self._coulomb[side]
