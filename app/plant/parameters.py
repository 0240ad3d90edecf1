"""Plant parameters: the physical and sensor settings of the simulated Gen3, by concern.

:class:`PlantParameters` composes eight frozen groups (``app.plant.settings``
and ``app.plant.contact.ObstacleSettings``), each validated on construction
(bad values raise ``InvalidParameter`` naming ``group.field``).
``from_dict`` / ``from_file`` read the nested JSON of ``assets/plant.json``
(``{"joints": {...}, "friction": {...}, ...}``) and ``to_dict`` writes it
back. Nothing here touches MuJoCo.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

from app.paths import asset_path
from controller.errors import InvalidParameter
from controller.validation import read_json_file

from .contact import ObstacleSettings
from .settings import (
    CONTROL_PERIOD,
    EncoderSettings,
    FrictionParameters,
    FtSensorSettings,
    JointParameters,
    ModelErrorSettings,
    SimulationSettings,
    TorqueSensorSettings,
)

#: Model error sizes: relative mass/inertia change [-] and COM shift [m].
MODEL_ERROR_MASS = 0.05
MODEL_ERROR_COM = 0.003

DEFAULT_PARAMETERS_PATH = asset_path("plant.json")
IDEAL_PARAMETERS_PATH = asset_path("plant_ideal.json")

#: Group field of ``PlantParameters`` -> its class (and the JSON's top-level keys).
GROUPS = MappingProxyType({
    "joints": JointParameters, "friction": FrictionParameters, "encoders": EncoderSettings,
    "torque_sensors": TorqueSensorSettings, "ft_sensor": FtSensorSettings,
    "obstacle": ObstacleSettings, "model_error": ModelErrorSettings,
    "simulation": SimulationSettings,
})


@dataclass(frozen=True, eq=False)
class PlantParameters:
    """Physical and sensor parameters of the simulated Gen3 (data, not code), grouped by concern.

    ``PlantParameters()`` is the default plant (the values in
    ``assets/plant.json``). A setting is named ``group.field``, as in error
    messages and the JSON, for example ``model_error.seed``. To change one
    setting, replace it in its group and the group in the parameters::

        params = params.replace(model_error=params.model_error.replace(seed=3))

    Attributes:
        joints: springs, rotors and torque limits (``JointParameters``).
        friction: link- and motor-side friction (``FrictionParameters``).
        encoders: position encoders and the drive's velocity filter (``EncoderSettings``).
        torque_sensors: the joint torque sensors (``TorqueSensorSettings``).
        ft_sensor: the wrist force/torque sensor (``FtSensorSettings``).
        obstacle: the horizontal surface (``ObstacleSettings``).
        model_error: the true robot's departure from the URDF (``ModelErrorSettings``).
        simulation: physics sub-steps, noise seed, ideal sensors (``SimulationSettings``).
    """

    joints: JointParameters = field(default_factory=JointParameters)
    friction: FrictionParameters = field(default_factory=FrictionParameters)
    encoders: EncoderSettings = field(default_factory=EncoderSettings)
    torque_sensors: TorqueSensorSettings = field(default_factory=TorqueSensorSettings)
    ft_sensor: FtSensorSettings = field(default_factory=FtSensorSettings)
    obstacle: ObstacleSettings = field(default_factory=ObstacleSettings)
    model_error: ModelErrorSettings = field(default_factory=ModelErrorSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)

    def __post_init__(self) -> None:
        for name, cls in GROUPS.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise InvalidParameter(f"PlantParameters.{name} must be a {cls.__name__}, "
                                       f"got {type(value).__name__}")
        counts = {name: getattr(self, name).n_joints for name in GROUPS}
        counts = {k: v for k, v in counts.items() if v is not None}
        if len(set(counts.values())) > 1:
            raise InvalidParameter("PlantParameters: the groups disagree on the number of joints: "
                                   + ", ".join(f"{k} has {v}" for k, v in counts.items()))

    def replace(self, **changes) -> "PlantParameters":
        """A copy with whole groups replaced, validated again.

        Raises:
            InvalidParameter: a name that is not a group (the message lists them).
        """
        unknown = sorted(set(changes) - set(GROUPS))
        if unknown:
            raise InvalidParameter(
                f"PlantParameters has no group {', '.join(map(repr, unknown))}; its groups are "
                f"{', '.join(GROUPS)} (a single setting is changed in its group: params.replace("
                "model_error=params.model_error.replace(seed=3)))")
        return dataclasses.replace(self, **changes)

    @property
    def n_joints(self) -> int:
        """Number of joints of the per-joint settings (every group agrees)."""
        return self.joints.n_joints

    @classmethod
    def for_robot(cls, robot, base: "PlantParameters | None" = None) -> "PlantParameters":
        """``base`` (default: ``load_default_plant_parameters()``) with the
        per-joint settings of ``robot``'s description: ``joints`` (``k_f``,
        rotor inertia, peak and continuous torque), ``friction`` (the six
        per-joint arrays) and ``torque_sensors.resolution``; every scalar
        setting (sensor noise, obstacle, model error, physics) stays.

        Raises:
            InvalidParameter: an unknown robot (the message lists the robots).
        """
        from controller.robot import load_robot

        r = load_robot(robot)
        base = load_default_plant_parameters() if base is None else base
        f = base.friction
        return base.replace(
            joints=JointParameters(joint_stiffness=r.joint_stiffness, rotor_inertia=r.rotor_inertia,
                                   torque_limit=r.peak_torque,
                                   continuous_torque=r.continuous_torque),
            friction=FrictionParameters(
                link_viscous=r.link_viscous, link_coulomb=r.link_coulomb,
                motor_viscous=r.motor_viscous, motor_coulomb=r.motor_coulomb,
                link_stribeck=r.link_stribeck, motor_stribeck=r.motor_stribeck,
                stribeck_velocity=f.stribeck_velocity, link_load_friction=f.link_load_friction,
                motor_load_friction=f.motor_load_friction, link_ripple=f.link_ripple,
                motor_ripple=f.motor_ripple, link_ripple_cycles=f.link_ripple_cycles,
                motor_ripple_cycles=f.motor_ripple_cycles),
            torque_sensors=base.torque_sensors.replace(resolution=r.torque_sensor_resolution),
        )

    def with_seed(self, seed: int) -> "PlantParameters":
        """The same robot with another sensor-noise seed (``simulation.noise_seed``).

        The model error (``model_error.seed``) is the robot itself and stays:
        the observer's identified model belongs to that robot.
        """
        return self.replace(simulation=self.simulation.replace(noise_seed=int(seed)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any],
                  base: "PlantParameters | None" = None) -> "PlantParameters":
        """Parameters from a nested mapping ``{group: {field: value}}``.

        Missing groups and fields keep those of ``base`` (default: the class
        defaults, which are ``assets/plant.json``).

        Raises:
            InvalidParameter: an unknown group or field (the message lists the
                valid ones), a group that is not a mapping, or an invalid value
                (named ``group.field``).
        """
        base = cls() if base is None else base
        if not isinstance(data, Mapping):
            raise InvalidParameter(f"plant parameters must be a mapping of groups, "
                                   f"got {type(data).__name__}")
        unknown = sorted(set(data) - set(GROUPS))
        if unknown:
            raise InvalidParameter(f"unknown plant parameter group(s) {unknown}; the groups are "
                                   f"{', '.join(GROUPS)}")
        groups = {}
        for name, values in data.items():
            if not isinstance(values, Mapping):
                raise InvalidParameter(f"plant parameters: {name} must be a mapping of its "
                                       f"settings, got {type(values).__name__}")
            known = [f.name for f in fields(GROUPS[name])]
            bad = sorted(set(values) - set(known))
            if bad:
                raise InvalidParameter(
                    f"unknown plant parameter(s) {', '.join(f'{name}.{k}' for k in bad)}; "
                    f"the settings of {name} are {', '.join(known)}")
            groups[name] = getattr(base, name).replace(**values)
        return base.replace(**groups)

    @classmethod
    def from_file(cls, path: str | Path) -> "PlantParameters":
        """Parameters from a JSON file such as ``assets/plant.json``."""
        return cls.from_dict(read_json_file(path, "plant parameters"))

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """JSON-ready nested dict (arrays as lists); ``from_dict`` inverts it."""
        return {name: getattr(self, name).to_dict() for name in GROUPS}


#: Settings that give the plant as it was before realistic sensing: ideal
#: sensors, eq. 8 friction, the nominal k_f, the user guide's 105 / 52 N m
#: limits and the 5 kN/m obstacle. ``PlantParameters.from_dict(LEGACY_PLANT)``
#: reads what the old plant read.
LEGACY_PLANT = MappingProxyType({
    "simulation": {"ideal_sensors": True},
    "joints": {"torque_limit": (105.0,) * 4 + (52.0,) * 3},
    "friction": {"link_stribeck": (0.0,) * 7, "motor_stribeck": (0.0,) * 7,
                 "link_load_friction": 0.0, "motor_load_friction": 0.0, "link_ripple": 0.0,
                 "motor_ripple": 0.0},
    "model_error": {"stiffness_error": 0.0, "friction_spread": 0.0},
    "obstacle": {"stiffness": 5.0e3},
})


def load_default_plant_parameters() -> PlantParameters:
    """The default plant, read from ``assets/plant.json``: the class defaults of
    :class:`PlantParameters` (realistic sensors, Stribeck and load-dependent
    friction, a k_f error, the peak torque limits; docs, "The plant")."""
    return PlantParameters.from_file(DEFAULT_PARAMETERS_PATH)


def load_ideal_plant_parameters() -> PlantParameters:
    """The plant as it was before realistic sensing, read from
    ``assets/plant_ideal.json`` (``PlantParameters.from_dict(LEGACY_PLANT)``):
    ideal sensors, eq. 8 friction, nominal k_f, the 105 / 52 N m limits. For
    tests and comparisons that need exact readings."""
    return PlantParameters.from_file(IDEAL_PARAMETERS_PATH)


__all__ = ["DEFAULT_PARAMETERS_PATH", "GROUPS", "IDEAL_PARAMETERS_PATH", "LEGACY_PLANT",
           "MODEL_ERROR_COM", "MODEL_ERROR_MASS", "PlantParameters", "load_default_plant_parameters",
           "load_ideal_plant_parameters"]
