"""Plant parameters: the physical and sensor settings of the simulated Gen3.

``PlantParameters`` is a frozen dataclass validated on construction with
``controller.validation`` (bad values raise ``InvalidParameter`` naming the
field); ``from_dict`` / ``from_file`` read the JSON of ``assets/plant.json``
and ``to_dict`` writes it back. Nothing here touches MuJoCo.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from app.paths import asset_path
from controller.errors import InvalidParameter
from controller.model import GEN3_JOINT_STIFFNESS, GEN3_TORQUE_LIMIT, JOINT_NAMES, N_JOINTS
from controller.validation import finite_number, finite_vector, whole_number

#: Control period [s]: one ``Gen3Plant.step`` is one tick of the 1 kHz loop.
CONTROL_PERIOD = 1e-3
#: Model error sizes: relative mass/inertia change [-] and COM shift [m].
MODEL_ERROR_MASS = 0.05
MODEL_ERROR_COM = 0.003
#: Largest obstacle stiffness [N/m] and damping [N s/m] accepted: the penalty
#: force is explicit and held for a 1 ms tick (README, "The simulated robot").
MAX_OBSTACLE_STIFFNESS = 2e5
MAX_OBSTACLE_DAMPING = 300.0

DEFAULT_PARAMETERS_PATH = asset_path("plant.json")


def _default(values) -> Any:
    return field(default_factory=lambda: np.array(values, dtype=float))


def _large_small(large: float, small: float) -> list[float]:
    """Per-joint values: large actuators (joints 1-4), small ones (5-7)."""
    return [large] * 4 + [small] * 3


@dataclass(frozen=True, eq=False)
class PlantParameters:
    """Physical and sensor parameters of the simulated Gen3 (data, not code).

    Per-joint arrays have shape (7,) for joints 1..7; in ``from_dict`` /
    ``from_file`` (and here) an array may also be given as a mapping
    ``{"joint_7": value}`` that overrides single joints of the default.
    Defaults are the values in ``assets/plant.json``.

    Attributes:
        joint_stiffness: ``k_f`` [N m/rad] (eq. 6, section 5.1), > 0.
        rotor_inertia: reflected rotor inertia ``I_m`` [kg m^2] (eq. 6), > 0.
            Not published by Kinova. Assumed ~100:1 strain-wave gearing and
            frameless motors with rotor+wave-generator inertia of ~3e-5 kg m^2
            (large actuators, joints 1-4) and ~2e-5 kg m^2 (small, 5-7):
            0.30 and 0.20 kg m^2 at the output. Motor-side modes are then
            ``sqrt(k_f / I_m)`` = 231 and 188 rad/s (37 and 30 Hz).
        link_viscous: link-side ``f_vq`` [N m s/rad] (eq. 8), >= 0. Drake's
            Gen3 URDF uses 2-3; small actuators get less.
        link_coulomb: link-side ``f_cq`` [N m] (eq. 8), >= 0 (~1 N m reported).
        motor_viscous: motor-side ``f_vphi`` [N m s/rad] (eq. 8), reflected to
            the output, >= 0; link + motor ~ 7.5 N m s/rad for the large
            joints, in line with published identifications (7-10).
        motor_coulomb: motor-side ``f_cphi`` [N m] (eq. 8), >= 0.
        torque_limit: motor torque saturation [N m] (Gen3 hard limits), > 0.
        torque_sensor_noise: std of the joint torque sensors [N m], >= 0.
        ft_force_noise: std of each F/T force axis [N], >= 0 (Axia80:
            resolution ~0.1 N).
        ft_torque_noise: std of each F/T moment axis [N m], >= 0 (Axia80:
            ~0.005 N m).
        noise_seed: seed of ``np.random.default_rng`` for all sensor noise.
        obstacle_enabled: whether the horizontal surface exists.
        obstacle_height: world z of the surface [m].
        obstacle_stiffness: penalty stiffness [N/m], in (0, 2e5] (explicit,
            held per tick). 2e4 N/m puts 1.5 mm of penetration under the
            paper's ~30 N contact (section 5.3), a surface 17x stiffer than
            its K_d = 1200 N/m.
        obstacle_damping: penalty damping [N s/m], in [0, 300].
        obstacle_friction: Coulomb coefficient of the surface [-], in [0, 2].
        model_error: perturb the plant's true inertial parameters
            (``app.plant.build.sample_model_error``); False gives the nominal
            URDF exactly.
        model_error_seed: seed of that perturbation.
        physics_substeps: MuJoCo steps per 1 ms tick (h = 1 ms / substeps).
    """

    joint_stiffness: np.ndarray = _default(GEN3_JOINT_STIFFNESS)
    rotor_inertia: np.ndarray = _default(_large_small(0.30, 0.20))
    link_viscous: np.ndarray = _default(_large_small(2.5, 1.5))
    link_coulomb: np.ndarray = _default(_large_small(1.0, 0.6))
    motor_viscous: np.ndarray = _default(_large_small(5.0, 3.0))
    motor_coulomb: np.ndarray = _default(_large_small(1.5, 0.8))
    torque_limit: np.ndarray = _default(GEN3_TORQUE_LIMIT)
    torque_sensor_noise: float = 0.05
    ft_force_noise: float = 0.1
    ft_torque_noise: float = 0.005
    noise_seed: int = 0
    obstacle_enabled: bool = False
    obstacle_height: float = 0.22
    obstacle_stiffness: float = 5.0e3
    obstacle_damping: float = 100.0
    obstacle_friction: float = 0.1
    model_error: bool = True
    model_error_seed: int = 0
    physics_substeps: int = 10

    def __post_init__(self) -> None:
        defaults = {f.name: f for f in fields(self)}
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        for name, positive in _ARRAY_FIELDS.items():
            default = defaults[name].default_factory()
            put(name, _joint_vector(name, getattr(self, name), default, positive))
        for name in ("torque_sensor_noise", "ft_force_noise", "ft_torque_noise"):
            put(name, finite_number(getattr(self, name), name, 0.0))
        put("obstacle_height", finite_number(self.obstacle_height, "obstacle_height"))
        put("obstacle_stiffness", finite_number(
            self.obstacle_stiffness, "obstacle_stiffness", 0.0, MAX_OBSTACLE_STIFFNESS,
            low_open=True))
        put("obstacle_damping", finite_number(
            self.obstacle_damping, "obstacle_damping", 0.0, MAX_OBSTACLE_DAMPING))
        put("obstacle_friction", finite_number(
            self.obstacle_friction, "obstacle_friction", 0.0, 2.0))
        for name in ("obstacle_enabled", "model_error"):
            put(name, _flag(name, getattr(self, name)))
        for name in ("noise_seed", "model_error_seed"):
            put(name, _seed(name, getattr(self, name)))
        put("physics_substeps", _integer("physics_substeps", self.physics_substeps, 1, 1000))

    @property
    def physics_timestep(self) -> float:
        """MuJoCo step ``h`` [s]."""
        return CONTROL_PERIOD / self.physics_substeps

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "PlantParameters":
        """Parameters from a mapping; missing keys keep their defaults.

        Raises:
            InvalidParameter: on an unknown key or any invalid value.
        """
        if not isinstance(data, Mapping):
            raise InvalidParameter(f"plant parameters must be a mapping, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InvalidParameter(
                f"unknown plant parameter(s) {unknown}; known: {sorted(known)}"
            )
        return cls(**dict(data))

    @classmethod
    def from_file(cls, path: str | Path) -> "PlantParameters":
        """Parameters from a JSON file such as ``assets/plant.json``."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except OSError as exc:
            raise InvalidParameter(f"cannot read plant parameters {path}: {exc}") from exc
        except json.JSONDecodeError as exc:
            raise InvalidParameter(f"{path} is not valid JSON: {exc}") from exc
        return cls.from_dict(data)

    def with_seed(self, seed: int) -> "PlantParameters":
        """The same robot with another sensor-noise seed.

        The model error (``model_error_seed``) is the robot itself and stays:
        the observer's identified model belongs to that robot.
        """
        return dataclasses.replace(self, noise_seed=int(seed))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (arrays as lists); ``from_dict`` inverts it."""
        out = asdict(self)
        for name in _ARRAY_FIELDS:
            out[name] = [float(v) for v in out[name]]
        return out


#: Per-joint array fields -> whether they must be > 0 (else >= 0).
_ARRAY_FIELDS = {
    "joint_stiffness": True,
    "rotor_inertia": True,
    "link_viscous": False,
    "link_coulomb": False,
    "motor_viscous": False,
    "motor_coulomb": False,
    "torque_limit": True,
}

#: Units of the fields, for ``describe_plant``.
UNITS = {
    "joint_stiffness": "N m/rad", "rotor_inertia": "kg m^2",
    "link_viscous": "N m s/rad", "link_coulomb": "N m",
    "motor_viscous": "N m s/rad", "motor_coulomb": "N m", "torque_limit": "N m",
    "torque_sensor_noise": "N m", "ft_force_noise": "N", "ft_torque_noise": "N m",
    "obstacle_height": "m", "obstacle_stiffness": "N/m",
    "obstacle_damping": "N s/m", "obstacle_friction": "-",
}


def _joint_vector(name: str, value: Any, default: np.ndarray, positive: bool) -> np.ndarray:
    """A read-only (7,) array; a mapping ``{joint_name: value}`` overrides ``default``."""
    if isinstance(value, Mapping):
        arr = default.copy()
        for joint, v in value.items():
            if joint not in JOINT_NAMES:
                raise InvalidParameter(
                    f"{name}: unknown joint {joint!r}; joints are {', '.join(JOINT_NAMES)}"
                )
            arr[JOINT_NAMES.index(joint)] = finite_number(v, f"{name}[{joint}]")
        value = arr
    arr = finite_vector(value, f"{name} (one value per joint)", N_JOINTS, low=0.0,
                        low_open=positive)
    arr.flags.writeable = False
    return arr


def _integer(name: str, value: Any, low: int, high: int) -> int:
    """An integer in [low, high]; floats are refused (JSON ``1.0`` is not a count)."""
    if isinstance(value, (float, np.floating)):
        raise InvalidParameter(f"{name} must be an integer, got {value!r}")
    return whole_number(value, name, low, high)


def _seed(name: str, value: Any) -> int:
    return _integer(name, value, 0, 2**63 - 1)


def _flag(name: str, value: Any) -> bool:
    # controller.validation has no boolean check; JSON true/false only.
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameter(f"{name} must be true or false, got {value!r}")
    return bool(value)


def load_default_plant_parameters() -> PlantParameters:
    """The default plant, read from ``assets/plant.json``."""
    return PlantParameters.from_file(DEFAULT_PARAMETERS_PATH)
