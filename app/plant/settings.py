"""The groups of :class:`~app.plant.PlantParameters`, one frozen dataclass per concern.

Each group is a :class:`~controller.gains.SettingsGroup`: validated on
construction, errors name ``group.field`` (``friction.link_viscous``), and
``replace`` changes one setting. A per-joint array (n,) may be given as a
scalar (broadcast), as n values (n: the arm's joints), or as a mapping
``{"joint_7": value}`` that overrides single joints of the default. The
defaults are the Gen3's (``assets/robots/gen3.json``);
``PlantParameters.for_robot`` gives another arm's. The obstacle's group,
:class:`~app.plant.contact.ObstacleSettings`, lives beside the contact force.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from controller.errors import InvalidParameter
from controller.gains import JOINTS, SettingsGroup, default_array
from controller.robot import load_robot
from controller.validation import finite_number, whole_number

#: Control period [s]: one ``Gen3Plant.step`` is one tick of the 1 kHz loop.
CONTROL_PERIOD = 1e-3
#: Resolutions of the encoders [rad] at the joint output (stated assumptions;
#: Kinova publishes none): a 20-bit absolute encoder on the link side, and on
#: the motor side a 14-bit encoder behind the ~100:1 gearing of
#: ``joints.rotor_inertia``.
LINK_ENCODER_RESOLUTION = 2.0 * math.pi / 2**20
MOTOR_ENCODER_RESOLUTION = 2.0 * math.pi / (2**14 * 100)
#: The default arm's description: the per-joint defaults below are its values.
_GEN3 = load_robot("gen3")
#: The Nyquist frequency of the 1 kHz tick [Hz]: first-order filter cut-offs stay below it.
NYQUIST_HZ = 0.5 / CONTROL_PERIOD


class PlantGroup(SettingsGroup):
    """A :class:`SettingsGroup` that also knows joint mappings, upper bounds, flags and seeds.

    Subclasses may set, besides ``_ARRAYS`` (per-joint arrays here) and ``_NUMBERS``

    * ``_UPPER``: field -> inclusive upper bound of a scalar field;
    * ``_NYQUIST``: cut-off fields [Hz] that must stay below ``NYQUIST_HZ``;
    * ``_FLAGS``: boolean fields (true or false only);
    * ``_INTEGERS``: field -> (low, high) of whole-number fields (floats refused);
    * ``_UNITS``: field -> unit, as ``vdc-lab info`` prints it.
    """

    _UPPER: ClassVar[dict] = {}
    _NYQUIST: ClassVar[tuple] = ()
    _FLAGS: ClassVar[tuple] = ()
    _INTEGERS: ClassVar[dict] = {}
    _UNITS: ClassVar[dict] = {}

    def __post_init__(self) -> None:
        defaults = {f.name: f for f in fields(self)}
        for name in self._ARRAYS:
            value = getattr(self, name)
            if isinstance(value, Mapping):
                object.__setattr__(self, name, self._joint_override(
                    name, value, defaults[name].default_factory()))
        super().__post_init__()
        for name, high in self._UPPER.items():
            finite_number(getattr(self, name), self.qualified(name), high=high)
        for name in self._NYQUIST:
            finite_number(getattr(self, name), self.qualified(name), high=NYQUIST_HZ,
                          high_open=True)
        for name in self._FLAGS:
            value = getattr(self, name)
            # controller.validation has no boolean check; JSON true/false only.
            if not isinstance(value, (bool, np.bool_)):
                raise InvalidParameter(f"{self.qualified(name)} must be true or false, "
                                       f"got {value!r}")
            object.__setattr__(self, name, bool(value))
        for name, (low, high) in self._INTEGERS.items():
            value = getattr(self, name)
            if isinstance(value, (float, np.floating)):
                raise InvalidParameter(f"{self.qualified(name)} must be an integer, got {value!r}")
            object.__setattr__(self, name, whole_number(value, self.qualified(name), low, high))

    def _joint_override(self, name: str, value: Mapping, default: np.ndarray) -> np.ndarray:
        arr = default.copy()
        names = [f"joint_{i}" for i in range(1, len(arr) + 1)]
        for joint, v in value.items():
            if joint not in names:
                raise InvalidParameter(f"{self.qualified(name)}: unknown joint {joint!r}; "
                                       f"joints are {', '.join(names)}")
            arr[names.index(joint)] = finite_number(v, f"{self.qualified(name)}[{joint}]")
        return arr

    def replace(self, **changes):
        """A copy with the named fields changed (a joint mapping overrides this
        group's current values), validated again."""
        for name, value in list(changes.items()):
            if name in self._ARRAYS and isinstance(value, Mapping):
                changes[name] = self._joint_override(name, value, np.array(getattr(self, name)))
        return super().replace(**changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the group (arrays as lists of floats)."""
        return {f.name: ([float(v) for v in getattr(self, f.name)] if f.name in self._ARRAYS
                         else getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def unit(cls, name: str) -> str | None:
        """The unit of field ``name`` [as printed], or None for flags, seeds and counts."""
        return cls._UNITS.get(name)


_SEED = (0, 2**63 - 1)
_JOINT = ((JOINTS,), 0.0, False)
_JOINT_POSITIVE = ((JOINTS,), 0.0, True)


@dataclass(frozen=True, eq=False)
class JointParameters(PlantGroup):
    """``PlantParameters.joints``: the springs, rotors and actuators of the n joints.

    Defaults: the robot description's entries of the same names (their sources
    and assumptions are in ``assets/robots/<name>.json``; the Gen3's here).

    Attributes:
        joint_stiffness: ``k_f`` [N m/rad] (n,) (eq. 6, section 5.1), > 0.
        rotor_inertia: reflected rotor inertia ``I_m`` [kg m^2] (n,) (eq. 6), > 0.
        torque_limit: motor torque saturation [N m] (n,), > 0: the
            description's ``peak_torque``.
        continuous_torque: continuous (thermal) rating [N m] (n,), > 0; not
            enforced, the experiments report the time spent above it.
    """

    _NAMESPACE = "joints"
    _ARRAYS = {"joint_stiffness": _JOINT_POSITIVE, "rotor_inertia": _JOINT_POSITIVE,
               "torque_limit": _JOINT_POSITIVE, "continuous_torque": _JOINT_POSITIVE}
    _UNITS = {"joint_stiffness": "N m/rad", "rotor_inertia": "kg m^2", "torque_limit": "N m",
              "continuous_torque": "N m"}

    joint_stiffness: np.ndarray = default_array(_GEN3.joint_stiffness)
    rotor_inertia: np.ndarray = default_array(_GEN3.rotor_inertia)
    torque_limit: np.ndarray = default_array(_GEN3.peak_torque)
    continuous_torque: np.ndarray = default_array(_GEN3.continuous_torque)


@dataclass(frozen=True, eq=False)
class FrictionParameters(PlantGroup):
    """``PlantParameters.friction``: the link- and motor-side friction of every joint.

    Together the friction of each side is ``f_v dx + (f_c (1 + r sin(n x + p))
    + f_st exp(-(dx/v_st)^2) + mu |tau_t|) sign(dx)`` (``x`` = q or phi), richer than eq. 8 and than
    the observer's load-dependent model (``app.plant.friction``). These are
    the nominal values; each robot's own differ by ``model_error.friction_spread``.

    Attributes:
        link_viscous: link-side ``f_vq`` [N m s/rad] (n,) (eq. 8), >= 0. Drake's
            Gen3 URDF uses 2-3; small actuators get less.
        link_coulomb: link-side ``f_cq`` [N m] (n,) (eq. 8), >= 0 (~1 N m reported).
        motor_viscous: motor-side ``f_vphi`` [N m s/rad] (n,) (eq. 8), reflected
            to the output, >= 0; link + motor ~ 7.5 N m s/rad for the large
            joints, in line with published identifications (7-10).
        motor_coulomb: motor-side ``f_cphi`` [N m] (n,) (eq. 8), >= 0.
        link_stribeck, motor_stribeck: Stribeck excess ``f_s - f_c`` [N m]
            (n,), >= 0: the Coulomb level rises to ``f_c + f_st`` near rest.
            On the motor side by default (the strain-wave gear's sliding
            contacts sit before the torque sensor); the link side (the output
            bearing after it) has none by default: 0.5 / 0.3 N m there made
            the link stick and slip behind its spring (docs, "The plant").
        stribeck_velocity: Stribeck speed ``v_st`` [rad/s], > 0: the excess
            decays as ``exp(-(dq / v_st)^2)``.
        link_load_friction, motor_load_friction: load-dependent Coulomb
            ``mu`` [-], >= 0: the Coulomb level grows by ``mu |tau_t|``.
        link_ripple, motor_ripple: relative amplitude ``r`` [-] in [0, 0.9]
            of a position-dependent ripple of the link- and motor-side Coulomb
            level, with a phase ``p`` per joint, side and robot.
        link_ripple_cycles, motor_ripple_cycles: ``n``, ripple periods per
            revolution of ``q`` and of ``phi`` [-], in [1, 400]. The link side
            (the output bearing, past the torque sensor) varies slowly over a
            turn (its preload); the motor side holds the strain-wave gear, which
            ripples twice per turn of its wave generator: 2 x 100 per output
            turn at the ~100:1 reduction the rotor inertia assumes.
    """

    _NAMESPACE = "friction"
    _ARRAYS = {"link_viscous": _JOINT, "link_coulomb": _JOINT, "motor_viscous": _JOINT,
               "motor_coulomb": _JOINT, "link_stribeck": _JOINT, "motor_stribeck": _JOINT}
    _NUMBERS = {"stribeck_velocity": (0.0, True), "link_load_friction": (0.0, False),
                "motor_load_friction": (0.0, False), "link_ripple": (0.0, False),
                "motor_ripple": (0.0, False)}
    _UPPER = {"link_ripple": 0.9, "motor_ripple": 0.9}
    _INTEGERS = {"link_ripple_cycles": (1, 400), "motor_ripple_cycles": (1, 400)}
    _UNITS = {"link_viscous": "N m s/rad", "link_coulomb": "N m", "motor_viscous": "N m s/rad",
              "motor_coulomb": "N m", "link_stribeck": "N m", "motor_stribeck": "N m",
              "stribeck_velocity": "rad/s", "link_load_friction": "-", "motor_load_friction": "-",
              "link_ripple": "-", "motor_ripple": "-", "link_ripple_cycles": "-",
              "motor_ripple_cycles": "-"}

    link_viscous: np.ndarray = default_array(_GEN3.link_viscous)
    link_coulomb: np.ndarray = default_array(_GEN3.link_coulomb)
    motor_viscous: np.ndarray = default_array(_GEN3.motor_viscous)
    motor_coulomb: np.ndarray = default_array(_GEN3.motor_coulomb)
    link_stribeck: np.ndarray = default_array(_GEN3.link_stribeck)
    motor_stribeck: np.ndarray = default_array(_GEN3.motor_stribeck)
    stribeck_velocity: float = 0.05
    link_load_friction: float = 0.01
    motor_load_friction: float = 0.03
    link_ripple: float = 0.1
    motor_ripple: float = 0.2
    link_ripple_cycles: int = 2
    motor_ripple_cycles: int = 200


@dataclass(frozen=True, eq=False)
class EncoderSettings(PlantGroup):
    """``PlantParameters.encoders``: the link- and motor-side position encoders and the
    drive's velocity estimate (``app.plant.sensor_models``; unused with ``simulation.ideal_sensors``).

    Attributes:
        link_resolution, motor_resolution: quantisation step of ``q`` and
            ``phi`` [rad], >= 0 (0: none).
        velocity_cutoff_hz: first-order low-pass of the differenced encoder
            positions that gives ``dq`` and ``dphi`` [Hz], in (0, 500).
    """

    _NAMESPACE = "encoders"
    _NUMBERS = {"link_resolution": (0.0, False), "motor_resolution": (0.0, False),
                "velocity_cutoff_hz": (0.0, True)}
    _NYQUIST = ("velocity_cutoff_hz",)
    _UNITS = {"link_resolution": "rad", "motor_resolution": "rad", "velocity_cutoff_hz": "Hz"}

    link_resolution: float = LINK_ENCODER_RESOLUTION
    motor_resolution: float = MOTOR_ENCODER_RESOLUTION
    velocity_cutoff_hz: float = 200.0


@dataclass(frozen=True, eq=False)
class TorqueSensorSettings(PlantGroup):
    """``PlantParameters.torque_sensors``: the joint torque sensors reading ``tau_t``.

    Attributes:
        noise: std of the white noise of each sensor [N m], >= 0 (also with
            ``simulation.ideal_sensors``).
        resolution: quantisation step per joint [N m] (n,), >= 0.
        bias: half-width of the seeded uniform bias per joint [N m], >= 0
            (the offset left after the factory zeroing).
        drift, drift_time: stationary std [N m] and time constant [s] (> 0) of
            a slow first-order Gauss-Markov drift.
    """

    _NAMESPACE = "torque_sensors"
    _ARRAYS = {"resolution": _JOINT}
    _NUMBERS = {"noise": (0.0, False), "bias": (0.0, False), "drift": (0.0, False),
                "drift_time": (0.0, True)}
    _UNITS = {"noise": "N m", "resolution": "N m", "bias": "N m", "drift": "N m",
              "drift_time": "s"}

    noise: float = 0.05
    resolution: np.ndarray = default_array(_GEN3.torque_sensor_resolution)
    bias: float = 0.2
    drift: float = 0.02
    drift_time: float = 100.0


@dataclass(frozen=True, eq=False)
class FtSensorSettings(PlantGroup):
    """``PlantParameters.ft_sensor``: the wrist force/torque sensor (ATI Axia80-M20).

    Attributes:
        force_noise: std of each force axis [N], >= 0 (Axia80: resolution ~0.1 N).
        torque_noise: std of each moment axis [N m], >= 0 (Axia80: ~0.005 N m).
        force_resolution, torque_resolution: quantisation [N], [N m], >= 0:
            16 bits over the Axia80-M20 ranges (+-500 N, +-20 N m).
        force_bias, torque_bias: half-width of the seeded uniform bias per
            axis [N], [N m], >= 0.
        cutoff_hz: first-order low-pass of the reading [Hz], in (0, 500).
    """

    _NAMESPACE = "ft_sensor"
    _NUMBERS = {"force_noise": (0.0, False), "torque_noise": (0.0, False),
                "force_resolution": (0.0, False), "torque_resolution": (0.0, False),
                "force_bias": (0.0, False), "torque_bias": (0.0, False),
                "cutoff_hz": (0.0, True)}
    _NYQUIST = ("cutoff_hz",)
    _UNITS = {"force_noise": "N", "torque_noise": "N m", "force_resolution": "N",
              "torque_resolution": "N m", "force_bias": "N", "torque_bias": "N m",
              "cutoff_hz": "Hz"}

    force_noise: float = 0.1
    torque_noise: float = 0.005
    force_resolution: float = 1000.0 / 2**16
    torque_resolution: float = 40.0 / 2**16
    force_bias: float = 0.2
    torque_bias: float = 0.01
    cutoff_hz: float = 200.0


@dataclass(frozen=True, eq=False)
class ModelErrorSettings(PlantGroup):
    """``PlantParameters.model_error``: how the true robot differs from the nominal URDF.

    Attributes:
        enabled: perturb the plant's true inertial parameters
            (``app.plant.build.sample_model_error``); False gives the nominal
            URDF and ``joints.joint_stiffness`` exactly.
        seed: seed of that perturbation (another seed is another robot).
        stiffness_error: when enabled, the true ``k_f`` of each joint is
            ``joint_stiffness (1 + U(-e, e))`` (seeded by ``seed``) [-], in [0, 0.5].
        friction_spread: when enabled, every friction coefficient of every
            joint and side (``f_v``, ``f_c``, ``f_st``, ``mu``, the ripple
            amplitude) is its ``friction`` value times ``1 + U(-s, s)``,
            drawn per robot (``app.plant.friction.sample_friction``) [-], in [0, 0.5].
    """

    _NAMESPACE = "model_error"
    _NUMBERS = {"stiffness_error": (0.0, False), "friction_spread": (0.0, False)}
    _UPPER = {"stiffness_error": 0.5, "friction_spread": 0.5}
    _FLAGS = ("enabled",)
    _INTEGERS = {"seed": _SEED}
    _UNITS = {"stiffness_error": "-", "friction_spread": "-"}

    enabled: bool = True
    seed: int = 0
    stiffness_error: float = 0.1
    friction_spread: float = 0.3


@dataclass(frozen=True, eq=False)
class SimulationSettings(PlantGroup):
    """``PlantParameters.simulation``: the physics step and the sensors' mode and noise seed.

    Attributes:
        physics_substeps: MuJoCo steps per 1 ms tick [-], in [1, 1000]
            (``physics_timestep = 1 ms / physics_substeps``).
        noise_seed: seed of ``np.random.default_rng`` for all sensor noise.
        ideal_sensors: True restores the ideal readings (exact encoders and
            velocities, torque sensors with white noise only, F/T sensor
            with the gripper's load fully compensated); False applies the
            sensor models (``encoders``, ``torque_sensors``, ``ft_sensor``;
            ``app.plant.sensor_models``).
    """

    _NAMESPACE = "simulation"
    _FLAGS = ("ideal_sensors",)
    _INTEGERS = {"physics_substeps": (1, 1000), "noise_seed": _SEED}

    physics_substeps: int = 10
    noise_seed: int = 0
    ideal_sensors: bool = False

    @property
    def physics_timestep(self) -> float:
        """MuJoCo step ``h`` [s]."""
        return CONTROL_PERIOD / self.physics_substeps


__all__ = ["CONTROL_PERIOD", "LINK_ENCODER_RESOLUTION", "MOTOR_ENCODER_RESOLUTION", "NYQUIST_HZ",
           "EncoderSettings", "FrictionParameters", "FtSensorSettings", "JointParameters",
           "ModelErrorSettings", "PlantGroup", "SimulationSettings", "TorqueSensorSettings"]
