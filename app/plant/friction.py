"""Friction richer than the observer's: Stribeck, load-dependent, rippled, per robot.

MuJoCo has no Stribeck friction. ``StribeckLoadFriction`` sets, once per tick
and from the state at the start of the tick, each joint's ``frictionloss``
(MuJoCo's constraint-based Coulomb friction, which the model compiles with
``solreffriction = 2h``) to

    f_c (1 + r sin(n q + p)) + f_st exp(-(dq / v_st)^2) + mu_i |tau_t| ,

on the link and on the motor side (``x`` is ``q`` or ``phi``).
A frictionloss constraint only resists motion, never drives it, so the richer
friction stays as stable as the plain one; the viscous part stays MuJoCo's
joint damping. ``sample_friction`` draws one robot's coefficients: every one
of them, per joint and side, is its nominal value times ``1 + U(-s, s)``
(``model_error.friction_spread``), and the ripple phases are uniform. The
observer's model (eq. 8, or its load-dependent class with one ``mu`` per
joint, no position dependence, no Stribeck) then faces a real mismatch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from controller.bound_arrays import ArrayTable, f8_1d, f8_2d, i8_2d

from .parameters import PlantParameters
from .sensors import SLICES

_TAU_TRUE = SLICES["tau_t_true"].start


@dataclass(frozen=True, eq=False)
class RobotFriction:
    """One robot's true friction coefficients (``sample_friction``); rows: link, motor side.

    Attributes:
        viscous, coulomb, stribeck, load: (2, n) ``f_v`` [N m s/rad], ``f_c``,
            ``f_st`` [N m], ``mu`` [-].
        ripple: (2, n) relative ripple amplitude ``r`` [-].
        ripple_phase: (2, n) ``p`` [rad].
        ripple_cycles: (2,) ``n`` per side [-].
        stribeck_velocity: ``v_st`` [rad/s].
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    stribeck: np.ndarray
    load: np.ndarray
    ripple: np.ndarray
    ripple_phase: np.ndarray
    ripple_cycles: np.ndarray
    stribeck_velocity: float

    def parameters(self, params: PlantParameters) -> PlantParameters:
        """``params`` with this robot's viscous and constant Coulomb friction
        (what ``build_plant_model`` compiles)."""
        return params.replace(friction=params.friction.replace(
            link_viscous=self.viscous[0], motor_viscous=self.viscous[1],
            link_coulomb=self.coulomb[0], motor_coulomb=self.coulomb[1]))


def sample_friction(params: PlantParameters) -> RobotFriction:
    """The friction of the robot ``params.model_error`` names (module docstring).

    The factors ``1 + U(-s, s)`` come from ``np.random.default_rng([seed, 2])``,
    a stream of its own (the inertial and k_f errors of the same seed are
    unchanged); with the model error disabled or ``s = 0`` the nominal values.
    """
    f, error = params.friction, params.model_error
    spread = error.friction_spread if error.enabled else 0.0
    rng = np.random.default_rng([error.seed, 2])
    n = len(f.link_viscous)
    nominal = {
        "viscous": np.array([f.link_viscous, f.motor_viscous]),
        "coulomb": np.array([f.link_coulomb, f.motor_coulomb]),
        "stribeck": np.array([f.link_stribeck, f.motor_stribeck]),
        "load": np.array([np.full(n, f.link_load_friction), np.full(n, f.motor_load_friction)]),
        "ripple": np.array([np.full(n, f.link_ripple), np.full(n, f.motor_ripple)]),
    }
    drawn = {k: v * (1.0 + rng.uniform(-spread, spread, v.shape)) for k, v in nominal.items()}
    phase = rng.uniform(0.0, 2.0 * np.pi, (2, n))
    cycles = np.array([f.link_ripple_cycles, f.motor_ripple_cycles], dtype=float)
    return RobotFriction(ripple_phase=phase, ripple_cycles=cycles,
                         stribeck_velocity=float(f.stribeck_velocity), **drawn)


@njit(cache=True)
def update_friction(qpos, qvel, adr, buf, coulomb, stribeck, load, ripple, ripple_phase,
                    ripple_cycles, inv_stribeck_velocity, frictionloss):
    """Per-joint Coulomb level of this tick into ``frictionloss`` (MuJoCo's dof array).

    ``coulomb``, ``stribeck``: (2, n) link and motor ``f_c``, ``f_st`` [N m];
    ``load``: (2, n) ``mu`` [-]; ``ripple``, ``ripple_phase``: (2, n) ``r``
    [-], ``p`` [rad]; ``ripple_cycles`` (2,) ``n``; rows of ``adr`` are the
    link and motor qpos, then dof addresses. Level ``f_c (1 + r sin(n x +
    p)) + f_st exp(-(v / v_st)^2) + mu |tau_t|`` with the true position
    ``x``, velocity ``v`` and spring torque at the start of the tick.
    """
    for side in range(2):
        for i in range(adr.shape[1]):
            dof = adr[2 + side, i]
            x = qvel[dof] * inv_stribeck_velocity
            level = coulomb[side, i]
            if ripple[side, i] != 0.0:
                level *= 1.0 + ripple[side, i] * math.sin(
                    ripple_cycles[side] * qpos[adr[side, i]] + ripple_phase[side, i])
            frictionloss[dof] = (level + stribeck[side, i] * math.exp(-x * x)
                                 + load[side, i] * abs(buf[_TAU_TRUE + i]))


@njit(cache=True)
def update_friction_bound(t, inv_stribeck_velocity):
    """``update_friction`` on the arrays bound in ``t`` (``controller.bound_arrays``;
    rows: qpos, qvel, adr, buf, coulomb, stribeck, load, ripple, ripple_phase,
    ripple_cycles, frictionloss)."""
    update_friction(f8_1d(t, 0), f8_1d(t, 1), i8_2d(t, 2), f8_1d(t, 3), f8_2d(t, 4),
                    f8_2d(t, 5), f8_2d(t, 6), f8_2d(t, 7), f8_2d(t, 8), f8_1d(t, 9),
                    inv_stribeck_velocity, f8_1d(t, 10))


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
        friction: the robot's coefficients (``sample_friction``).
        model: the plant's MuJoCo model; its ``dof_frictionloss`` is written.
        adr: the plant's address rows (q, phi qpos; q, phi dof).
    """

    def __init__(self, friction: RobotFriction, model: mujoco.MjModel, adr: np.ndarray) -> None:
        self._coulomb = np.array(friction.coulomb)
        self._stribeck = np.array(friction.stribeck)
        self._load = np.array(friction.load)
        self._ripple = np.array(friction.ripple)
        self._phase = np.array(friction.ripple_phase)
        self._cycles = np.array(friction.ripple_cycles, dtype=float)
        self._inv_v = 1.0 / friction.stribeck_velocity
        self._frictionloss = model.dof_frictionloss
        self._adr = adr
        self._arrays: ArrayTable | None = None

    def bind(self, qpos: np.ndarray, qvel: np.ndarray, buf: np.ndarray) -> None:
        """Bind the plant's state and buffer once, for ``update_bound``."""
        self._arrays = ArrayTable(qpos, qvel, self._adr, buf, self._coulomb, self._stribeck,
                                  self._load, self._ripple, self._phase, self._cycles,
                                  self._frictionloss)

    @staticmethod
    def needed(friction: RobotFriction) -> bool:
        """Whether ``friction`` asks for more than eq. 8's constant Coulomb level."""
        return bool(np.any(friction.stribeck > 0) or np.any(friction.load > 0)
                    or np.any(friction.ripple > 0))

    def update(self, qpos: np.ndarray, qvel: np.ndarray, buf: np.ndarray) -> None:
        """Set this tick's Coulomb levels from the positions, velocities and spring torques now."""
        update_friction(qpos, qvel, self._adr, buf, self._coulomb, self._stribeck, self._load,
                        self._ripple, self._phase, self._cycles, self._inv_v,
                        self._frictionloss)

    def update_bound(self) -> None:
        """``update`` on the arrays of the last ``bind`` (the plant's tick)."""
        update_friction_bound(self._arrays.table, self._inv_v)

    def reset(self) -> None:
        """Back to the constant levels of eq. 8 (the state is at rest)."""
        for side in range(2):
            self._frictionloss[self._adr[2 + side]] = self._coulomb[side]
