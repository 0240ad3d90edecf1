"""Thresholds of the fault monitor (:class:`FaultLimits`), validated on construction.

The defaults are the Gen3's (its description, ``controller.robot``);
``fault_limits_for`` takes any arm's from its simulation. The joint count is
that of ``kf_nominal``; the position limits come from the URDF through the
controller's pinocchio model (``controller.joint_limits``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from controller.errors import InvalidParameter
from controller.joint_limits import limited_joints, position_limits
from controller.model import nominal_arm_model
from controller.robot import load_robot
from controller.validation import finite_number, finite_vector, positive_number, whole_number

from app.plant import CONTROL_PERIOD

FAULT_KINDS = ("divergence", "torque_sensor", "ft_sensor", "joint_limit", "saturation")


@lru_cache(maxsize=1)
def urdf_joint_limits() -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """(lower, upper, limited joints) of the Gen3 URDF [rad]; +-inf for continuous joints."""
    model = nominal_arm_model().model
    lower, upper = position_limits(model)
    lower.setflags(write=False)
    upper.setflags(write=False)
    return lower, upper, limited_joints(model)


def _limit_vector(value, what: str, n_joints: int) -> np.ndarray:
    """Position limits (n,) [rad]: numbers, +-inf allowed (continuous joints), no NaN."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{what} must be {n_joints} numbers, got {value!r}") from None
    if arr.shape != (n_joints,) or np.isnan(arr).any():
        raise InvalidParameter(f"{what} must be {n_joints} numbers (+-inf allowed, no NaN), "
                               f"got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class FaultLimits:
    """Thresholds of the fault monitor (see ``app.runtime.faults.monitor``).

    Attributes:
        kf_nominal: nominal joint stiffness ``k_f`` (n,) [N m/rad], > 0, for
            the encoder cross-check of the torque sensors (n: the arm's joints).
        torque_limit: motor torque limit (n,) [N m], > 0.
        joint_lower, joint_upper: position limits (n,) [rad]; +-inf for the
            continuous joints. Default: the URDF's (``urdf_joint_limits``).
        limited_joints: joints (1-based) whose limits are watched. Default:
            those with finite URDF limits (2, 4, 6 on the Gen3).
        joint_limit_margin: distance to a limit that counts as a hit [rad], >= 0.
        joint_limit_hysteresis: how much deeper than at ``rearm`` a joint
            inside the margin may go [rad], >= 0.
        torque_sensor_tolerance: absolute part of the cross-check tolerance
            [N m], > 0 (60 noise standard deviations by default).
        torque_sensor_relative_tolerance: part proportional to
            ``|k_f (phi - q)|`` [-], >= 0 (stiffness uncertainty).
        torque_frozen_ticks: identical torque readings that count as a frozen
            sensor [ticks]; 0 disables (for noiseless simulated sensors).
        ft_frozen_ticks: the same for the F/T sensor [ticks]; 0 disables.
        max_joint_speed: link and motor speed above which the simulation is
            taken as diverged [rad/s], > 0.
        saturation_fraction: ``|tau| >= fraction * limit`` is saturated [-],
            in (0, 1].
        saturation_time: longest tolerated saturation of one joint [s], >= 0.
        saturation_speed: a saturated joint counts toward ``saturation_time``
            only while its link speed exceeds this [rad/s], >= 0 (0: always).
            A runaway motor throws its link (the injected runaway passes
            0.3 m/s at the tool within 50 ms); a human pushing harder than
            the actuators can hold saturates them at walking pace. With 0,
            a 60 min soak on the realistic plant had held 44 times on hard
            drags (joints 2, 4, 6 at their peak torque) when it was stopped
            partway (one-off run).
        dt: control period [s], in (0, 1].
    """

    kf_nominal: np.ndarray = field(default_factory=lambda: load_robot("gen3").joint_stiffness.copy())
    torque_limit: np.ndarray = field(
        default_factory=lambda: load_robot("gen3").hard_torque_limit.copy())
    joint_lower: np.ndarray = field(default_factory=lambda: urdf_joint_limits()[0])
    joint_upper: np.ndarray = field(default_factory=lambda: urdf_joint_limits()[1])
    limited_joints: tuple[int, ...] = field(default_factory=lambda: urdf_joint_limits()[2])
    joint_limit_margin: float = 0.05
    joint_limit_hysteresis: float = 0.005
    torque_sensor_tolerance: float = 3.0
    torque_sensor_relative_tolerance: float = 0.25
    torque_frozen_ticks: int = 20
    ft_frozen_ticks: int = 20
    max_joint_speed: float = 8.0
    saturation_fraction: float = 0.99
    saturation_time: float = 0.05
    saturation_speed: float = 0.5
    dt: float = CONTROL_PERIOD

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        n = int(np.size(self.kf_nominal))
        put("kf_nominal", _frozen(finite_vector(self.kf_nominal, "kf_nominal", n,
                                                low=0.0, low_open=True)))
        put("torque_limit", _frozen(finite_vector(self.torque_limit, "torque_limit", n,
                                                  low=0.0, low_open=True)))
        put("joint_lower", _limit_vector(self.joint_lower, "joint_lower", n))
        put("joint_upper", _limit_vector(self.joint_upper, "joint_upper", n))
        try:
            joints = tuple(whole_number(j, "limited joint", 1, n) for j in self.limited_joints)
        except TypeError:
            raise InvalidParameter(f"limited_joints must be joint numbers 1..{n}, "
                                   f"got {self.limited_joints!r}") from None
        if not joints or len(set(joints)) != len(joints):
            raise InvalidParameter(f"limited_joints must be distinct joint numbers 1..{n}, "
                                   f"got {self.limited_joints!r}")
        put("limited_joints", joints)
        idx = [j - 1 for j in joints]
        lo, hi = self.joint_lower[idx], self.joint_upper[idx]
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            raise InvalidParameter(f"limited joints {joints} need finite limits, "
                                   f"got {lo.tolist()}, {hi.tolist()}")
        put("joint_limit_margin", finite_number(self.joint_limit_margin, "joint_limit_margin", 0.0))
        if np.any(hi - lo <= 2.0 * self.joint_limit_margin):
            raise InvalidParameter("joint_upper - joint_lower must exceed twice joint_limit_margin "
                                   f"on the limited joints, got ranges {(hi - lo).tolist()}")
        put("joint_limit_hysteresis",
            finite_number(self.joint_limit_hysteresis, "joint_limit_hysteresis", 0.0))
        put("torque_sensor_tolerance",
            positive_number(self.torque_sensor_tolerance, "torque_sensor_tolerance"))
        put("torque_sensor_relative_tolerance",
            finite_number(self.torque_sensor_relative_tolerance,
                          "torque_sensor_relative_tolerance", 0.0))
        put("torque_frozen_ticks", whole_number(self.torque_frozen_ticks, "torque_frozen_ticks", 0))
        put("ft_frozen_ticks", whole_number(self.ft_frozen_ticks, "ft_frozen_ticks", 0))
        put("max_joint_speed", positive_number(self.max_joint_speed, "max_joint_speed"))
        put("saturation_fraction", finite_number(self.saturation_fraction, "saturation_fraction",
                                                 0.0, 1.0, low_open=True))
        put("saturation_time", finite_number(self.saturation_time, "saturation_time", 0.0))
        put("saturation_speed", finite_number(self.saturation_speed, "saturation_speed [rad/s]", 0.0))
        put("dt", finite_number(self.dt, "dt", 0.0, 1.0, low_open=True))

    @property
    def saturation_ticks(self) -> int:
        """Saturated ticks in a row that are still tolerated [ticks]."""
        return int(round(self.saturation_time / self.dt))

    def replace(self, **changes) -> "FaultLimits":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def fault_limits_for(sim) -> FaultLimits:
    """Monitor thresholds for a :class:`~app.simulation.Simulation`: the
    controller's nominal stiffness and torque limits, the arm's joint limits;
    frozen-reading checks only for sensors that have noise (a noiseless
    simulated sensor may repeat)."""
    gains = sim.controller.gains
    lower, upper = position_limits(sim.arm.model)
    plant = sim.config.plant
    return FaultLimits(
        kf_nominal=gains.priors.kf_nominal,
        torque_limit=gains.torque_limit,
        joint_lower=lower,
        joint_upper=upper,
        limited_joints=limited_joints(sim.arm.model),
        torque_frozen_ticks=20 if plant.torque_sensors.noise > 0 else 0,
        ft_frozen_ticks=20 if plant.ft_sensor.force_noise > 0 or plant.ft_sensor.torque_noise > 0 else 0,
        dt=sim.plant.dt,
    )


__all__ = ["FAULT_KINDS", "FaultLimits", "fault_limits_for", "urdf_joint_limits"]
