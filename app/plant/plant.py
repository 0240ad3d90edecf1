"""The simulated Kinova Gen3 with flexible joints (MuJoCo), its sensors and contact.

The plant is what the controller is tested on. It is built in code with
``mujoco.MjSpec`` from the same URDF the controller's pinocchio model reads
(``controller.model.rigid_gen3_urdf``, no meshes: only the tool point touches
anything), then extended:

Flexible joints (eq. 6, reduced Spong model)
    Every link hinge ``q_i`` gets a sibling "rotor" body in the same parent
    body, at the same pose, with a hinge ``phi_i`` about the same axis. The
    rotor body has a negligible mass (1e-9 kg, 1e-12 kg m^2, so the link-side
    mass matrix matches pinocchio's to ~1e-9 relative); the reflected rotor
    inertia ``I_m`` is the joint's ``armature``. A fixed tendon
    ``L_i = q_i - phi_i`` with stiffness ``k_f``, spring length 0, puts
    ``tau_t = k_f (phi_i - q_i)`` on ``q_i`` and ``-tau_t`` on ``phi_i``. A
    ``motor`` actuator (gear 1) on ``phi_i`` saturates at the torque limit.

Friction (eq. 8), on both sides
    Viscous: joint ``damping`` (``f_v dq``). Coulomb: joint ``frictionloss``
    (``f_c sign(dq)``) with ``solreffriction = (2 h, 1)``, the smallest time
    constant MuJoCo accepts (``2e-4 s`` at the default 0.1 ms step). With
    MuJoCo's default (0.02 s) a frictionloss row is a saturating damper whose
    slope scales with the joint's inverse inertia: it reaches ``f_c`` only above
    ``v* = f_c (1-d)/d * invweight0 * dmax * timeconst / 2`` (0.4-1.1 rad/s on
    the light axial joints 1, 3, 5, 7; at 0.4 rad/s joints 3, 5, 7 then showed
    27-32 % too little friction). With ``2 h`` the saturation speed drops 100x
    (<= 11 mrad/s on every joint), so the friction is ``f_c sign(dq)`` at
    every speed that matters (``test_friction_follows_eq8...``: < 0.2 %).

Time stepping
    ``step`` advances one 1 ms control tick as ``physics_substeps`` (default
    10) MuJoCo steps of ``h = 0.1 ms`` in a single ``mj_step(m, d, nstep)``
    call. MuJoCo integrates stiffness explicitly (semi-implicit Euler), which
    is stable only while ``omega_max h < 2``. The stiffest mode of the 14-DOF
    model (generalized eigenvalues of the tendon stiffness against the full
    mass matrix, ``stiffest_mode``) is 2330 rad/s at ``GEN3_HOME`` (wrist,
    link side) and 2270-4380 rad/s over random configurations, so the limit
    is 0.86 ms at home and 0.46 ms in the stiffest poses. Measured without
    friction (nothing to hide the instability): 1 ms and 0.9 ms diverge at
    home within ~10 ticks, 0.8 ms does not; in the stiffest pose found
    (omega = 4376 rad/s) 0.5 ms diverges and 0.45 ms does not. With the
    default friction the implicitly integrated viscous terms keep even 1 ms
    bounded, but wrong: joint torques under 30 N pushes were off by up to
    1.5 N m against a 0.05 ms reference (0.08 N m at 0.1 ms). At 0.1 ms
    ``omega h <= 0.44`` everywhere. The plant refuses sub-steps with
    ``omega(q0) h > 1`` (a factor ~2 margin for the configuration
    dependence), i.e. fewer than 3 sub-steps at home.
    Integrator: ``implicitfast``. It integrates the joint damping implicitly
    (the link-side viscous term on the light wrist, ``f_v / I ~ 1e3 1/s``, is
    then unconditionally stable), skips the Coriolis derivatives that the
    full ``implicit`` integrator pays for, and costs the same as ``Euler`` on
    this model. The ``discrete`` integrator of MuJoCo 4 would also treat
    stiffness implicitly, but that damps the flexible modes numerically,
    i.e. hides the joint vibration the controller must handle; it is also
    ~15 % slower here. Island discovery is disabled (one arm, one island:
    ~9 us per tick saved).

External wrenches at {E}
    The "human" wrench and the obstacle's contact wrench are applied at the
    tool point {E} with ``mj_applyFT`` into ``qfrc_applied`` (cleared and
    rewritten once per tick), i.e. as ``J_E(q)^T F``, not at a centre of mass.
    The obstacle is a horizontal surface ``z = obstacle_height`` touched by
    {E} only: a penalty contact with normal force ``k pen + d dpen/dt``
    (clamped >= 0, only while ``pen > 0``) and a smoothed Coulomb tangential
    force ``-mu f_n v_t / max(|v_t|, v_s)`` (see ``Gen3Plant._contact``). It is
    computed once per tick from the state at the start of the tick and held
    (zero-order hold) for that tick's sub-steps. MuJoCo's native contacts are
    disabled (no geometry collides; the obstacle box is visual only).

Model error (``model_error=True``)
    The plant's true inertial parameters differ from the nominal URDF the
    controller uses: every arm link's mass and rotational inertia, and the
    gripper's (payload) as one rigid body, are scaled by ``1 + U(-0.05,
    0.05)``, and each centre of mass moves by a random vector of length up to
    3 mm (uniform in the ball), drawn from ``default_rng(model_error_seed)``.
    Friction and rotor inertia are unknown to the controller in any case (it
    never reads ``PlantParameters``). ``Gen3Plant.perturbation`` records what
    was applied (URDF link name -> ``InertialPerturbation``).

Sensors (``Measurement``), sampled at the end of each tick
    Encoders ``q, dq, phi, dphi``; joint torque sensors ``k_f (phi - q)`` plus
    gaussian noise; a wrist F/T sensor at the flange {T_O} (ATI Axia80-like);
    the ground-truth external wrench at {E}; the tool pose and velocity.

Cost of a tick
    ``mj_step`` (~60 us) dominates. Around it the plant does three MuJoCo
    kinematics calls and two compiled kernels (numba) on its preallocated
    buffer: ``_apply_inputs`` (check, saturate and hold the inputs) and
    ``_read_sensors`` (encoders, torque sensors, tool state, contact, F/T);
    then one copy of the buffer becomes the ``Measurement``.
"""

from __future__ import annotations

import dataclasses

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

import mujoco
import numpy as np
import scipy.linalg
from numba import njit

from app.paths import asset_path
from controller.errors import InvalidParameter, SimulationDiverged, VdcError
from controller.model import (
    GEN3_HOME,
    GEN3_JOINT_STIFFNESS,
    GEN3_TORQUE_LIMIT,
    GRAVITY_UP,
    FLANGE_LINK,
    JOINT_NAMES,
    LINK_NAMES,
    TOOL_POINT_OFFSET,
    InertialPerturbation,
    rigid_gen3_urdf,
)

N_JOINTS = 7
#: Control period [s]: one ``step`` is one tick of the 1 kHz loop.
CONTROL_PERIOD = 1e-3
#: Joints that are continuous on the real Gen3 (1, 3, 5, 7): unlimited here.
CONTINUOUS_JOINTS = ("joint_1", "joint_3", "joint_5", "joint_7")
#: Mass [kg] and principal inertia [kg m^2] of a rotor body: negligible on
#: purpose, the rotor inertia is the joint armature.
ROTOR_BODY_MASS = 1e-9
ROTOR_BODY_INERTIA = 1e-12
#: Limit on ``omega_max * h`` accepted at construction (explicit stiffness is
#: unstable above 2; the factor 2 covers the configuration dependence).
MAX_OMEGA_H = 1.0
#: Model error sizes: relative mass/inertia change [-] and COM shift [m].
MODEL_ERROR_MASS = 0.05
MODEL_ERROR_COM = 0.003
#: Tangential speed [m/s] below which the obstacle's Coulomb friction is
#: linear in the speed (smoothing of sign(v)).
CONTACT_SMOOTHING_SPEED = 0.005
#: Largest tangential damping slope [N s/m] of the smoothed friction. The
#: contact force is explicit and held for a whole 1 ms tick T, so a viscous
#: slope above ``~2 m_eff / T`` chatters; measured at home (sliding under a
#: 60 N press) the friction chattered from 1000 N s/m up and was smooth at
#: 700, i.e. ``m_eff ~ 0.4 kg``. ``v_s`` grows with ``mu f_n`` to keep the
#: slope at most this value (a factor ~3 margin).
CONTACT_MAX_FRICTION_SLOPE = 300.0
#: Largest obstacle stiffness [N/m] and damping [N s/m] accepted, for the
#: same reason: a static press chattered (bounced) at 3e6 N/m without
#: damping and was steady up to 1e6 N/m; the normal damping obeys the same
#: limit as the friction slope.
MAX_OBSTACLE_STIFFNESS = 2e5
MAX_OBSTACLE_DAMPING = 300.0
#: Visual obstacle: half extents [m] and centre (x, y) [m] of the box.
OBSTACLE_HALF_SIZE = (0.35, 0.35, 0.005)
OBSTACLE_CENTER_XY = (0.45, 0.0)

DEFAULT_PARAMETERS_PATH = asset_path("plant.json")



# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------

def _default(values) -> Any:
    return field(default_factory=lambda: np.array(values, dtype=float))


def _LARGE_SMALL(large: float, small: float) -> list[float]:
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
            held per tick: see ``MAX_OBSTACLE_STIFFNESS``). 2e4 N/m puts
            1.5 mm of penetration under the paper's ~30 N contact (section
            5.3), a surface 17x stiffer than its K_d = 1200 N/m.
        obstacle_damping: penalty damping [N s/m], in [0, 300].
        obstacle_friction: Coulomb coefficient of the surface [-], in [0, 2].
        model_error: perturb the plant's true inertial parameters (see the
            module docstring); False gives the nominal URDF exactly.
        model_error_seed: seed of that perturbation.
        physics_substeps: MuJoCo steps per 1 ms tick (h = 1 ms / substeps).
    """

    joint_stiffness: np.ndarray = _default(GEN3_JOINT_STIFFNESS)
    rotor_inertia: np.ndarray = _default(_LARGE_SMALL(0.30, 0.20))
    link_viscous: np.ndarray = _default(_LARGE_SMALL(2.5, 1.5))
    link_coulomb: np.ndarray = _default(_LARGE_SMALL(1.0, 0.6))
    motor_viscous: np.ndarray = _default(_LARGE_SMALL(5.0, 3.0))
    motor_coulomb: np.ndarray = _default(_LARGE_SMALL(1.5, 0.8))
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
        for name, positive in _ARRAY_FIELDS.items():
            default = defaults[name].default_factory()
            object.__setattr__(
                self, name, _joint_vector(name, getattr(self, name), default, positive)
            )
        for name in ("torque_sensor_noise", "ft_force_noise", "ft_torque_noise"):
            object.__setattr__(self, name, _real(name, getattr(self, name), low=0.0))
        object.__setattr__(
            self, "obstacle_height", _real("obstacle_height", self.obstacle_height)
        )
        object.__setattr__(
            self,
            "obstacle_stiffness",
            _real("obstacle_stiffness", self.obstacle_stiffness, low=0.0,
                  high=MAX_OBSTACLE_STIFFNESS, low_open=True),
        )
        object.__setattr__(
            self,
            "obstacle_damping",
            _real("obstacle_damping", self.obstacle_damping, low=0.0,
                  high=MAX_OBSTACLE_DAMPING),
        )
        object.__setattr__(
            self,
            "obstacle_friction",
            _real("obstacle_friction", self.obstacle_friction, low=0.0, high=2.0),
        )
        for name in ("obstacle_enabled", "model_error"):
            object.__setattr__(self, name, _flag(name, getattr(self, name)))
        for name in ("noise_seed", "model_error_seed"):
            object.__setattr__(self, name, _integer(name, getattr(self, name), 0, 2**63 - 1))
        object.__setattr__(
            self,
            "physics_substeps",
            _integer("physics_substeps", self.physics_substeps, 1, 1000),
        )

    @property
    def physics_timestep(self) -> float:
        """MuJoCo step ``h`` [s]."""
        return CONTROL_PERIOD / self.physics_substeps

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "PlantParameters":
        """Parameters from a mapping; missing keys keep their defaults.

        Raises:
            VdcError: on an unknown key or any invalid value.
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


_ARRAY_FIELDS = {
    "joint_stiffness": True,
    "rotor_inertia": True,
    "link_viscous": False,
    "link_coulomb": False,
    "motor_viscous": False,
    "motor_coulomb": False,
    "torque_limit": True,
}


def _joint_vector(name: str, value: Any, default: np.ndarray, positive: bool) -> np.ndarray:
    if isinstance(value, Mapping):
        arr = default.copy()
        for joint, v in value.items():
            if joint not in JOINT_NAMES:
                raise InvalidParameter(
                    f"{name}: unknown joint {joint!r}; joints are {', '.join(JOINT_NAMES)}"
                )
            arr[JOINT_NAMES.index(joint)] = _real(f"{name}[{joint}]", v)
    else:
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidParameter(f"{name} must be {N_JOINTS} numbers, got {value!r}") from exc
    if arr.shape != (N_JOINTS,):
        raise InvalidParameter(
            f"{name} must have one value per joint, shape ({N_JOINTS},), got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise InvalidParameter(f"{name} must be finite, got {arr.tolist()}")
    if positive and (arr <= 0.0).any():
        raise InvalidParameter(f"{name} must be > 0 on every joint, got {arr.tolist()}")
    if (arr < 0.0).any():
        raise InvalidParameter(f"{name} must be >= 0 on every joint, got {arr.tolist()}")
    arr.flags.writeable = False
    return arr


def _real(name, value, low=None, high=None, low_open=False) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidParameter(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise InvalidParameter(f"{name} must be finite, got {value}")
    if low is not None and (value < low or (low_open and value == low)):
        raise InvalidParameter(f"{name} must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and value > high:
        raise InvalidParameter(f"{name} must be <= {high}, got {value}")
    return value


def _integer(name, value, low, high) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidParameter(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if not low <= value <= high:
        raise InvalidParameter(f"{name} must be in [{low}, {high}], got {value}")
    return value


def _flag(name, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameter(f"{name} must be true or false, got {value!r}")
    return bool(value)


def load_default_plant_parameters() -> PlantParameters:
    """The default plant, read from ``assets/plant.json``."""
    return PlantParameters.from_file(DEFAULT_PARAMETERS_PATH)


# ---------------------------------------------------------------------------
# Model error and model construction
# ---------------------------------------------------------------------------

def gripper_link_names() -> tuple[str, ...]:
    """URDF links of the Robotiq gripper (the paper's object, the payload)."""
    root = ET.fromstring(rigid_gen3_urdf(keep_geometry=False))
    return tuple(
        link.get("name")
        for link in root.iter("link")
        if link.get("name").startswith("robotiq_85") and link.find("inertial") is not None
    )


def sample_model_error(seed: int) -> dict[str, InertialPerturbation]:
    """The seeded inertial perturbation of the true plant (URDF link -> change).

    Each of the 7 arm links, and the gripper as one rigid body (the same
    change on all its URDF links, so its total mass and inertia scale by the
    same factor and its centre of mass moves by the same vector), gets a
    mass/inertia factor ``1 + U(-0.05, 0.05)`` and a centre-of-mass shift
    uniform in a ball of radius 3 mm [m] (link axes).
    """
    rng = np.random.default_rng(seed)
    out: dict[str, InertialPerturbation] = {}
    gripper = gripper_link_names()
    for group in [(name,) for name in LINK_NAMES] + [gripper]:
        scale = 1.0 + rng.uniform(-MODEL_ERROR_MASS, MODEL_ERROR_MASS)
        direction = rng.standard_normal(3)
        direction /= np.linalg.norm(direction)
        shift = direction * MODEL_ERROR_COM * rng.uniform() ** (1.0 / 3.0)
        pert = InertialPerturbation(
            mass_scale=float(scale), com_shift=tuple(float(v) for v in shift)
        )
        for name in group:
            out[name] = pert
    return out


def build_plant_model(
    params: PlantParameters,
    perturbation: Mapping[str, InertialPerturbation] | None = None,
) -> mujoco.MjModel:
    """Compile the flexible-joint Gen3 (see the module docstring).

    Names: link hinges ``joint_i``, motor hinges ``motor_i``, rotor bodies
    ``rotor_i``, tendons ``spring_i``, actuators ``tau_i`` (i = 1..7), sites
    ``flange`` ({T_O}) and ``tool_point`` ({E}) on ``bracelet_link``, visual
    geom ``obstacle``.
    """
    urdf = rigid_gen3_urdf(dict(perturbation or {}), keep_geometry=False)
    spec = mujoco.MjSpec.from_string(urdf)
    # Keep the visual-only obstacle geom (the URDF importer discards
    # non-colliding geoms by default); the URDF itself has no geometry.
    spec.compiler.discardvisual = False
    h = params.physics_timestep
    friction_ref = [2.0 * h, 1.0]  # the stiffest MuJoCo accepts: Coulomb-like

    # {T_O} and {E} as sites on the flange body; the compiler fuses the
    # jointless gripper bodies into bracelet_link and keeps the sites.
    flange = spec.body(FLANGE_LINK)
    flange.add_site(name="flange", size=[0.005, 0, 0])
    flange.add_site(name="tool_point", pos=[0.0, 0.0, TOOL_POINT_OFFSET], size=[0.005, 0, 0])

    for i, name in enumerate(JOINT_NAMES):
        joint = spec.joint(name)
        link = joint.parent
        joint.damping = [params.link_viscous[i], 0.0, 0.0]
        joint.frictionloss = params.link_coulomb[i]
        joint.solref_friction = friction_ref
        joint.armature = 0.0
        joint.limited = (
            mujoco.mjtLimited.mjLIMITED_FALSE
            if name in CONTINUOUS_JOINTS
            else mujoco.mjtLimited.mjLIMITED_TRUE
        )
        rotor = link.parent.add_body(
            name=f"rotor_{i + 1}",
            pos=link.pos,
            quat=link.quat,
            mass=ROTOR_BODY_MASS,
            inertia=[ROTOR_BODY_INERTIA] * 3,
        )
        rotor.explicitinertial = True
        rotor.add_joint(
            name=f"motor_{i + 1}",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=joint.axis,
            pos=joint.pos,
            armature=params.rotor_inertia[i],
            damping=[params.motor_viscous[i], 0.0, 0.0],
            frictionloss=params.motor_coulomb[i],
            solref_friction=friction_ref,
            limited=mujoco.mjtLimited.mjLIMITED_FALSE,
        )
        # L = q - phi, force -k L: +k (phi - q) on q and -k (phi - q) on phi.
        spring = spec.add_tendon(
            name=f"spring_{i + 1}",
            stiffness=[params.joint_stiffness[i], 0.0, 0.0],
            springlength=[0.0, 0.0],
        )
        spring.wrap_joint(name, 1.0)
        spring.wrap_joint(f"motor_{i + 1}", -1.0)
        actuator = spec.add_actuator(
            name=f"tau_{i + 1}", target=f"motor_{i + 1}", trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        actuator.set_to_motor()
        actuator.gear = [1.0, 0, 0, 0, 0, 0]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.ctrlrange = [-params.torque_limit[i], params.torque_limit[i]]

    # Visual-only obstacle (contype = conaffinity = 0): the contact is the
    # penalty force of Gen3Plant, computed at {E}.
    spec.worldbody.add_geom(
        name="obstacle",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(OBSTACLE_HALF_SIZE),
        pos=[*OBSTACLE_CENTER_XY, params.obstacle_height - OBSTACLE_HALF_SIZE[2]],
        rgba=[0.55, 0.45, 0.35, 0.6 if params.obstacle_enabled else 0.0],
        contype=0,
        conaffinity=0,
        group=1,
    )

    opt = spec.option
    opt.timestep = h
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.gravity = -GRAVITY_UP
    opt.disableflags |= (
        mujoco.mjtDisableBit.mjDSBL_CONTACT  # nothing collides: no self-collision
        | mujoco.mjtDisableBit.mjDSBL_ISLAND  # one arm, one island
        | mujoco.mjtDisableBit.mjDSBL_AUTORESET  # never silently reset a diverged state
    )
    return spec.compile()


def stiffest_mode(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Highest natural frequency [rad/s] of the springs at ``data.qpos``.

    Generalized eigenvalues of the tendon stiffness ``sum_i k_i a_i a_i^T``
    against the full mass matrix (links and rotors). Updates ``data``.
    """
    mujoco.mj_fwdPosition(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    stiffness = np.zeros((model.nv, model.nv))
    for t in range(model.ntendon):
        # Fixed tendon: constant Jacobian, the joint coefficients.
        jac = np.zeros(model.nv)
        for w in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t]):
            if model.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT:
                raise InvalidParameter("stiffest_mode handles fixed (joint) tendons only")
            jac[model.jnt_dofadr[model.wrap_objid[w]]] += model.wrap_prm[w]
        stiffness += model.tendon_stiffness[t] * np.outer(jac, jac)
    return float(np.sqrt(scipy.linalg.eigh(stiffness, mass, eigvals_only=True).max()))


# ---------------------------------------------------------------------------
# Measurement
# ---------------------------------------------------------------------------

@dataclass(frozen=True, eq=False, slots=True)
class Measurement:
    """Everything the plant reports at time ``t`` (one tick's sample).

    All arrays are fresh and read-only (views of one buffer made for this
    sample; the plant never writes to it again). Wrenches ``[f; n]`` "at {E},
    world axes" have the moment about the tool point.

    Attributes:
        t: simulated time [s].
        q, dq: link encoders [rad], [rad/s] (7,).
        phi, dphi: motor encoders [rad], [rad/s] (7,).
        tau_t: joint torque sensors ``k_f (phi - q)`` + noise [N m] (eq. 6).
        tau_t_true: the same without noise [N m].
        tau_motor: motor torque applied over the last tick, after saturation
            [N m] (zero right after ``reset``).
        ft_wrench: wrist F/T sensor reading, re-expressed at {E} in world axes
            [N, N m]: the external wrench that reaches the flange plus noise.
            Like the Axia80 with tool-load compensation, the gripper's own
            weight and inertia are compensated, so the ideal reading is the
            external wrench on the gripper.
        ft_flange: the raw F/T reading, flange {T_O} axes, moment about the
            flange origin [N, N m]; the noise (std ``ft_force_noise``,
            ``ft_torque_noise`` per axis) is added here.
        f_ext_true: ground-truth external wrench at {E}, world axes [N, N m]
            (``human_wrench + contact_wrench``).
        human_wrench: the human wrench at {E}, world axes [N, N m] (the one
            passed to the last ``step``, held).
        contact_wrench: the obstacle's wrench at {E}, world axes [N, N m]
            (from the state at ``t``; it acts over the next tick).
        in_contact: whether {E} penetrates the enabled obstacle.
        tool_position: {E} in world [m] (3,).
        tool_rotation: world_R_E [-] (3, 3).
        tool_velocity: ``[v; w]`` of {E} in world axes [m/s, rad/s] (6,).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    tau_t: np.ndarray
    tau_t_true: np.ndarray
    tau_motor: np.ndarray
    ft_wrench: np.ndarray
    ft_flange: np.ndarray
    f_ext_true: np.ndarray
    human_wrench: np.ndarray
    contact_wrench: np.ndarray
    in_contact: bool
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    tool_velocity: np.ndarray


# Layout of the per-tick buffer: the plant writes into views of it, and each
# Measurement is one read-only copy of it (one allocation per tick).
_LAYOUT = (
    ("q", 7), ("phi", 7), ("dq", 7), ("dphi", 7), ("tau_t", 7), ("tau_t_true", 7),
    ("tau_motor", 7), ("ft_wrench", 6), ("ft_flange", 6), ("f_ext_true", 6),
    ("human_wrench", 6), ("contact_wrench", 6), ("tool_position", 3),
    ("tool_rotation", 9), ("tool_velocity", 6),
)
_SLICES: dict[str, slice] = {}
_offset = 0
for _name, _size in _LAYOUT:
    _SLICES[_name] = slice(_offset, _offset + _size)
    _offset += _size
_BUFFER_SIZE = _offset
del _offset, _name, _size
#: Slices of Measurement's vector fields from q to contact_wrench, in field order.
_VECTOR_FIELDS = tuple(
    _SLICES[name]
    for name in ("q", "dq", "phi", "dphi", "tau_t", "tau_t_true", "tau_motor", "ft_wrench",
                 "ft_flange", "f_ext_true", "human_wrench", "contact_wrench")
)

#: Noise rows drawn at once (one row = 7 torque + 6 F/T values per tick).
_NOISE_BLOCK = 1000


@dataclass(frozen=True)
class ObstacleSettings:
    """Current obstacle: see the ``obstacle_*`` fields of ``PlantParameters``."""

    enabled: bool
    height: float
    stiffness: float
    damping: float
    friction: float


# ---------------------------------------------------------------------------
# Per-tick kernels (compiled; they read and write the buffer at _LAYOUT's offsets)
# ---------------------------------------------------------------------------

_Q, _PHI = _SLICES["q"].start, _SLICES["phi"].start
_DQ, _DPHI = _SLICES["dq"].start, _SLICES["dphi"].start
_TAU_T, _TAU_TRUE = _SLICES["tau_t"].start, _SLICES["tau_t_true"].start
_TAU_MOTOR = _SLICES["tau_motor"].start
_FT_WRENCH, _FT_FLANGE = _SLICES["ft_wrench"].start, _SLICES["ft_flange"].start
_F_EXT, _HUMAN = _SLICES["f_ext_true"].start, _SLICES["human_wrench"].start
_CONTACT = _SLICES["contact_wrench"].start
_TOOL_POS, _TOOL_ROT = _SLICES["tool_position"].start, _SLICES["tool_rotation"].start
_TOOL_VEL = _SLICES["tool_velocity"].start


@njit(cache=True)
def _all_finite(x: np.ndarray) -> bool:
    for v in x:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def _apply_inputs(tau: np.ndarray, human: np.ndarray, limit: np.ndarray, ctrl: np.ndarray,
                  buf: np.ndarray) -> bool:
    """Saturate ``tau`` at ``+-limit`` into ``ctrl`` and the buffer's
    ``tau_motor``, hold ``human``, and set ``f_ext = human + contact``.

    Returns False, and writes nothing, if an input is not finite.
    """
    if not (_all_finite(tau) and _all_finite(human)):
        return False
    for i in range(tau.shape[0]):
        applied = max(min(tau[i], limit[i]), -limit[i])
        ctrl[i] = applied
        buf[_TAU_MOTOR + i] = applied
    for i in range(6):
        buf[_HUMAN + i] = human[i]
        buf[_F_EXT + i] = human[i] + buf[_CONTACT + i]
    return True


@njit(cache=True)
def _penalty_contact(pos: np.ndarray, vel: np.ndarray, enabled: bool, height: float,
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


@njit(cache=True)
def _read_sensors(qpos, qvel, adr, stiffness, site_xpos, site_xmat, site, jac, noise_tau,
                  noise_flange, noise_tool, row, enabled, height, k_contact, d_contact,
                  mu_contact, buf) -> bool:
    """All sensors of one sample into the buffer; returns ``in_contact``.

    Encoders (``adr`` rows: q qpos, phi qpos, q dof, phi dof addresses);
    torque sensors ``k_f (phi - q)`` plus noise row ``row``; tool pose from
    site ``site`` and twist ``J qvel`` (world axes); the contact wrench and
    ``f_ext = human + contact``; the F/T reading at the flange (flange axes)
    ``f_s = R^T f``, ``n_s = R^T (n_E + r x f)`` with ``r = R [0, 0, L]``
    ({E} is L along the flange z, same axes), i.e.
    ``n_s = R^T n_E + [-L f_sy, L f_sx, 0]``, plus noise; and the same
    reading at {E}, world axes: ``f_ext`` plus the noise carried back
    through the inverse transform (prepared per block in ``noise_tool``).
    """
    n = adr.shape[1]
    for i in range(n):
        q = qpos[adr[0, i]]
        phi = qpos[adr[1, i]]
        buf[_Q + i] = q
        buf[_PHI + i] = phi
        buf[_DQ + i] = qvel[adr[2, i]]
        buf[_DPHI + i] = qvel[adr[3, i]]
        tau = (phi - q) * stiffness[i]
        buf[_TAU_TRUE + i] = tau
        buf[_TAU_T + i] = tau + noise_tau[row, i]
    rot = site_xmat[site]  # world_R_E, row-major (3, 3) as 9 values
    for i in range(3):
        buf[_TOOL_POS + i] = site_xpos[site, i]
    for i in range(9):
        buf[_TOOL_ROT + i] = rot[i]
    for i in range(6):
        v = 0.0
        for j in range(qvel.shape[0]):
            v += jac[i, j] * qvel[j]
        buf[_TOOL_VEL + i] = v
    in_contact = _penalty_contact(
        buf[_TOOL_POS:_TOOL_POS + 3], buf[_TOOL_VEL:_TOOL_VEL + 6], enabled, height,
        k_contact, d_contact, mu_contact, buf[_CONTACT:_CONTACT + 6],
    )
    for i in range(6):
        buf[_F_EXT + i] = buf[_HUMAN + i] + buf[_CONTACT + i]
    for h in range(2):  # force, then moment
        for j in range(3):
            flange = 0.0  # (R^T x)_j
            world = 0.0  # (R e)_j, e the noise at {E} in flange axes
            for k in range(3):
                flange += buf[_F_EXT + 3 * h + k] * rot[3 * k + j]
                world += noise_tool[row, h, k] * rot[3 * j + k]
            buf[_FT_FLANGE + 3 * h + j] = flange
            buf[_FT_WRENCH + 3 * h + j] = world + buf[_F_EXT + 3 * h + j]
    buf[_FT_FLANGE + 3] -= TOOL_POINT_OFFSET * buf[_FT_FLANGE + 1]
    buf[_FT_FLANGE + 4] += TOOL_POINT_OFFSET * buf[_FT_FLANGE + 0]
    for i in range(6):
        buf[_FT_FLANGE + i] += noise_flange[row, i]
    return in_contact


def _is_vector(value, size: int) -> bool:
    """Already a float64 vector of ``size`` (the fast path of the tick)."""
    return type(value) is np.ndarray and value.shape == (size,) and value.dtype.char == "d"


# ---------------------------------------------------------------------------
# The plant
# ---------------------------------------------------------------------------

class Gen3Plant:
    """Flexible-joint Gen3 in MuJoCo, stepped one 1 ms control tick at a time.

    Args:
        params: plant parameters; ``load_default_plant_parameters()`` if None.
        q0: initial link configuration [rad] (7,), also the default of
            ``reset``.

    Attributes:
        dt: control period [s] (1e-3).
        params: the construction parameters (the obstacle may since have been
            changed with ``set_obstacle``; see ``obstacle``).
        perturbation: applied model error, URDF link name ->
            ``InertialPerturbation`` (empty when ``model_error`` is False).
        model, data: the MuJoCo model and data (treat as read-only).
        omega_max: stiffest mode at ``q0`` [rad/s] (see the module docstring).
        q_qposadr, phi_qposadr, q_dofadr, phi_dofadr: MuJoCo indices of the
            link and motor joints, ordered joint 1..7.
        tool_site_id, flange_site_id, tool_body_id: MuJoCo ids.
    """

    dt = CONTROL_PERIOD

    def __init__(self, params: PlantParameters | None = None, q0=GEN3_HOME) -> None:
        if params is None:
            params = load_default_plant_parameters()
        if not isinstance(params, PlantParameters):
            raise InvalidParameter(f"params must be PlantParameters, got {type(params).__name__}")
        self.params = params
        self.perturbation = MappingProxyType(
            sample_model_error(params.model_error_seed) if params.model_error else {}
        )
        m = self.model = build_plant_model(params, self.perturbation)
        d = self.data = mujoco.MjData(m)
        self._scratch = mujoco.MjData(m)
        self._substeps = params.physics_substeps

        joint = m.joint
        self.q_qposadr = np.array([joint(n).qposadr[0] for n in JOINT_NAMES])
        self.q_dofadr = np.array([joint(n).dofadr[0] for n in JOINT_NAMES])
        motors = [f"motor_{i}" for i in range(1, N_JOINTS + 1)]
        self.phi_qposadr = np.array([joint(n).qposadr[0] for n in motors])
        self.phi_dofadr = np.array([joint(n).dofadr[0] for n in motors])
        self._actuator_ids = np.array([m.actuator(f"tau_{i}").id for i in range(1, 8)])
        if not np.array_equal(self._actuator_ids, np.arange(N_JOINTS)):
            raise RuntimeError("actuators are expected in joint order")
        self.tool_site_id = m.site("tool_point").id
        self.flange_site_id = m.site("flange").id
        self.tool_body_id = int(m.site_bodyid[self.tool_site_id])
        self._obstacle_geom = m.geom("obstacle").id
        if m.site_bodyid[self.flange_site_id] != self.tool_body_id:
            raise RuntimeError("flange and tool sites must sit on one body")

        # Preallocated per-tick storage (no allocation in step() but the
        # Measurement's copy); the kernels address it by _LAYOUT offsets.
        self._buf = np.zeros(_BUFFER_SIZE)
        b, sl = self._buf, _SLICES
        self._b_tool_pos = b[sl["tool_position"]]
        fext = b[sl["f_ext_true"]]
        self._fext_f, self._fext_n = fext[:3], fext[3:]
        # MuJoCo addresses of q, phi (qpos) and dq, dphi (qvel), joint order.
        self._adr = np.array(
            [self.q_qposadr, self.phi_qposadr, self.q_dofadr, self.phi_dofadr], dtype=np.int64
        )
        self._jac = np.zeros((6, m.nv))
        self._jacp, self._jacr = self._jac[:3], self._jac[3:]
        self._zero6 = np.zeros(6)
        self._stiffness = np.array(params.joint_stiffness)
        self._limit = np.array(params.torque_limit)
        self._noise_scale = np.concatenate(
            [
                np.full(N_JOINTS, params.torque_sensor_noise),
                np.full(3, params.ft_force_noise),
                np.full(3, params.ft_torque_noise),
            ]
        )
        self._ctrl = d.ctrl
        self._qpos, self._qvel = d.qpos, d.qvel
        self._qfrc_applied = d.qfrc_applied
        self._site_xpos, self._site_xmat = d.site_xpos, d.site_xmat

        self._obstacle = ObstacleSettings(
            enabled=params.obstacle_enabled,
            height=params.obstacle_height,
            stiffness=params.obstacle_stiffness,
            damping=params.obstacle_damping,
            friction=params.obstacle_friction,
        )
        self._in_contact = False
        self._q0 = self._check_configuration(q0)
        self.reset()
        self.omega_max = stiffest_mode(m, self._scratch_at(self._q0))
        omega_h = self.omega_max * m.opt.timestep
        if omega_h > MAX_OMEGA_H:
            raise InvalidParameter(
                f"physics_substeps={self._substeps} gives h={m.opt.timestep * 1e3:.3g} ms; "
                f"the stiffest mode is {self.omega_max:.0f} rad/s, omega*h={omega_h:.2f} "
                f"> {MAX_OMEGA_H} (explicit springs diverge at 2): use at least "
                f"{math.ceil(self.omega_max * CONTROL_PERIOD / MAX_OMEGA_H)} sub-steps"
            )

    # -- state ------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated time [s] (ticks since ``reset`` times ``dt``)."""
        return self._tick * CONTROL_PERIOD

    @property
    def obstacle(self) -> ObstacleSettings:
        """The obstacle as it is now."""
        return self._obstacle

    @property
    def obstacle_enabled(self) -> bool:
        """Whether the obstacle exists now."""
        return self._obstacle.enabled

    @property
    def obstacle_height(self) -> float:
        """World z of the obstacle surface now [m]."""
        return self._obstacle.height

    @property
    def obstacle_stiffness(self) -> float:
        """Obstacle penalty stiffness now [N/m]."""
        return self._obstacle.stiffness

    def reset(self, q0=None) -> Measurement:
        """Put the arm at rest at ``q0`` [rad] with the springs pre-loaded.

        ``phi0 = q0 + G_true(q0) / k_f`` with the plant's true gravity (from
        MuJoCo, model error included), so that ``tau_motor = G_true(q0)``
        holds the arm still. Restarts time, the sensor noise sequence and the
        human wrench (zero).
        """
        q0 = self._q0 if q0 is None else self._check_configuration(q0)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self.q_qposadr] = q0
        d.qpos[self.phi_qposadr] = q0
        mujoco.mj_forward(m, d)
        gravity = d.qfrc_bias[self.q_dofadr].copy()
        d.qpos[self.phi_qposadr] = q0 + gravity / self._stiffness
        mujoco.mj_forward(m, d)
        self._tick = 0
        self._wrench_applied = False  # qfrc_applied is zero after mj_resetData
        self._rng = np.random.default_rng(self.params.noise_seed)
        self._noise_block_index = -1
        self._buf[:] = 0.0
        self._sense()
        return self._snapshot()

    def _check_configuration(self, q) -> np.ndarray:
        q = _input_vector(q, N_JOINTS, "q0")
        m = self.model
        for i, name in enumerate(JOINT_NAMES):
            jid = m.joint(name).id
            if m.jnt_limited[jid]:
                low, high = m.jnt_range[jid]
                if not low <= q[i] <= high:
                    raise InvalidParameter(
                        f"q0[{i}] = {q[i]:.4g} rad is outside {name}'s range [{low:.4g}, {high:.4g}]"
                    )
        return q.copy()

    def _scratch_at(self, q: np.ndarray | None = None) -> mujoco.MjData:
        """The scratch data at the current state (or at link angles ``q``),
        at rest and unloaded: ground-truth queries never touch ``data``."""
        s = self._scratch
        s.qpos[:] = self.data.qpos
        if q is not None:
            s.qpos[self.q_qposadr] = q
        s.qvel[:] = 0.0
        s.ctrl[:] = 0.0
        s.qfrc_applied[:] = 0.0
        return s

    # -- the tick ---------------------------------------------------------

    def step(self, tau_motor, human_wrench=None) -> Measurement:
        """Advance one control tick (``dt`` = 1 ms, ``physics_substeps`` steps).

        Args:
            tau_motor: motor torques [N m] (7,), saturated at ``torque_limit``
                and held over the tick (eq. 6, ``tau_i``).
            human_wrench: force [N] and moment [N m] at {E}, world axes (6,),
                held over the tick; None means zero.

        Returns:
            The measurement at the end of the tick.

        Raises:
            VdcError: wrong shape or non-finite input (the state is unchanged).
            SimulationDiverged: the physics produced a non-finite state.
        """
        tau = tau_motor if _is_vector(tau_motor, N_JOINTS) else _input_vector(
            tau_motor, N_JOINTS, "tau_motor"
        )
        if human_wrench is None:
            wrench = self._zero6
        elif _is_vector(human_wrench, 6):
            wrench = human_wrench
        else:
            wrench = _input_vector(human_wrench, 6, "human_wrench")
        m, d = self.model, self.data
        # The contact wrench was evaluated from the current state (end of the
        # previous tick): both are applied at {E} and held for this tick.
        if not _apply_inputs(tau, wrench, self._limit, self._ctrl, self._buf):
            # Not finite: raise the message of the checked path.
            _input_vector(tau, N_JOINTS, "tau_motor")
            _input_vector(wrench, 6, "human_wrench")
        if human_wrench is not None or self._in_contact or self._wrench_applied:
            self._qfrc_applied[:] = 0.0
            mujoco.mj_applyFT(
                m, d, self._fext_f, self._fext_n, self._b_tool_pos, self.tool_body_id,
                self._qfrc_applied,
            )
            self._wrench_applied = human_wrench is not None or self._in_contact
        mujoco.mj_step(m, d, self._substeps)
        self._tick += 1
        if not _all_finite(self._qvel):
            raise SimulationDiverged(
                f"non-finite state at t={self.time:.3f} s; call reset()"
            )
        self._sense()
        return self._snapshot()

    def measure(self) -> Measurement:
        """The measurement of the current state (same noise sample as the
        last tick's, so it repeats ``step``'s return value)."""
        self._sense()
        return self._snapshot()

    def _sense(self) -> None:
        """Refresh kinematics, contact and sensors from ``data`` into the buffer."""
        m, d = self.model, self.data
        # mj_step leaves xpos/site_xpos at the start of its last sub-step;
        # mj_jacSite needs mj_comPos's cdof and subtree_com.
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        site = self.tool_site_id
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, site)
        row = self._noise_row()
        obs = self._obstacle
        self._in_contact = _read_sensors(
            self._qpos, self._qvel, self._adr, self._stiffness, self._site_xpos,
            self._site_xmat, site, self._jac, self._noise_tau, self._noise_flange,
            self._noise_tool, row, obs.enabled, obs.height, obs.stiffness, obs.damping,
            obs.friction, self._buf,
        )

    def _noise_row(self) -> int:
        block, row = divmod(self._tick, _NOISE_BLOCK)
        while self._noise_block_index < block:
            # Blocks are drawn in order, so the noise of tick k depends only
            # on noise_seed and k (measure() never consumes noise).
            raw = self._rng.standard_normal((_NOISE_BLOCK, 13)) * self._noise_scale
            self._noise_tau = raw[:, :7].copy()
            self._noise_flange = raw[:, 7:].copy()
            # Noise [e_f; e_n] (flange axes, moment about the flange) seen at
            # {E}: moment e_n - [0, 0, L] x e_f = e_n + [L e_fy, -L e_fx, 0].
            tool = raw[:, 7:].reshape(_NOISE_BLOCK, 2, 3).copy()
            tool[:, 1, 0] += TOOL_POINT_OFFSET * tool[:, 0, 1]
            tool[:, 1, 1] -= TOOL_POINT_OFFSET * tool[:, 0, 0]
            self._noise_tool = tool
            self._noise_block_index += 1
        return row

    def _snapshot(self) -> Measurement:
        b = self._buf.copy()
        b.flags.writeable = False
        return Measurement(
            self._tick * CONTROL_PERIOD, *[b[s] for s in _VECTOR_FIELDS], self._in_contact,
            b[_SLICES["tool_position"]], b[_SLICES["tool_rotation"]].reshape(3, 3),
            b[_SLICES["tool_velocity"]],
        )

    # -- settings and ground truth ------------------------------------------

    def set_obstacle(
        self,
        enabled: bool | None = None,
        height: float | None = None,
        stiffness: float | None = None,
        damping: float | None = None,
        friction: float | None = None,
    ) -> ObstacleSettings:
        """Change the obstacle between ticks (None keeps a setting).

        Validated like ``PlantParameters`` (stiffness in (0, 2e5] N/m,
        damping in [0, 300] N s/m: the penalty force is explicit and held for
        1 ms). The contact wrench is
        re-evaluated at once, so ``measure()`` and the next tick see it.
        """
        o = self._obstacle
        checked = PlantParameters(
            obstacle_enabled=o.enabled if enabled is None else enabled,
            obstacle_height=o.height if height is None else height,
            obstacle_stiffness=o.stiffness if stiffness is None else stiffness,
            obstacle_damping=o.damping if damping is None else damping,
            obstacle_friction=o.friction if friction is None else friction,
        )
        self._obstacle = ObstacleSettings(
            enabled=checked.obstacle_enabled,
            height=checked.obstacle_height,
            stiffness=checked.obstacle_stiffness,
            damping=checked.obstacle_damping,
            friction=checked.obstacle_friction,
        )
        g = self._obstacle_geom
        self.model.geom_pos[g, 2] = self._obstacle.height - OBSTACLE_HALF_SIZE[2]
        self.model.geom_rgba[g, 3] = 0.6 if self._obstacle.enabled else 0.0
        self._sense()
        return self._obstacle

    def gravity_torque(self) -> np.ndarray:
        """The plant's true link-side gravity torque ``G(q)`` [N m] at the
        current ``q`` (MuJoCo, model error included; rotor DOFs excluded)."""
        s = self._scratch_at()
        mujoco.mj_forward(self.model, s)
        return s.qfrc_bias[self.q_dofadr].copy()

    def rigid_mass_matrix(self) -> np.ndarray:
        """The 7x7 link block of the plant's full mass matrix [kg m^2] at the
        current ``q`` (rotor armature lives in the excluded motor block)."""
        s = self._scratch_at()
        mujoco.mj_fwdPosition(self.model, s)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, s, full)
        return full[np.ix_(self.q_dofadr, self.q_dofadr)]


_UNITS = {
    "joint_stiffness": "N m/rad", "rotor_inertia": "kg m^2",
    "link_viscous": "N m s/rad", "link_coulomb": "N m",
    "motor_viscous": "N m s/rad", "motor_coulomb": "N m", "torque_limit": "N m",
    "torque_sensor_noise": "N m", "ft_force_noise": "N", "ft_torque_noise": "N m",
    "obstacle_height": "m", "obstacle_stiffness": "N/m",
    "obstacle_damping": "N s/m", "obstacle_friction": "-",
}


def describe_plant(params: PlantParameters | None = None) -> str:
    """A readable summary of the simulated robot (for ``vdc-lab info``)."""
    if params is None:
        params = load_default_plant_parameters()
    plant = Gen3Plant(params)
    lines = [
        "Simulated Kinova Gen3, 7 flexible joints (MuJoCo, eq. 6 and 8)",
        f"  control tick {CONTROL_PERIOD * 1e3:g} ms = {params.physics_substeps} x "
        f"{params.physics_timestep * 1e3:g} ms physics steps (implicitfast); "
        f"stiffest mode at q0 {plant.omega_max:.0f} rad/s, omega*h = "
        f"{plant.omega_max * params.physics_timestep:.2f}",
    ]
    for name, value in params.to_dict().items():
        unit = f" [{_UNITS[name]}]" if name in _UNITS else ""
        if isinstance(value, list):
            value = ", ".join(f"{v:g}" for v in value)
        lines.append(f"  {name}{unit}: {value}")
    if plant.perturbation:
        scales = [plant.perturbation[name].mass_scale for name in LINK_NAMES]
        grip = next(p for n, p in plant.perturbation.items() if n.startswith("robotiq"))
        lines.append(
            "  model error: link mass factors "
            + ", ".join(f"{s:.3f}" for s in scales)
            + f"; gripper {grip.mass_scale:.3f}; COM shifts <= "
            f"{max(np.linalg.norm(p.com_shift) for p in plant.perturbation.values()) * 1e3:.1f} mm"
        )
    return "\n".join(lines)


def _input_vector(value, size: int, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(f"{name} must be {size} numbers, got {value!r}") from exc
    if arr.shape != (size,):
        raise InvalidParameter(f"{name} must have shape ({size},), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidParameter(f"{name} must be finite, got {arr.tolist()}")
    return arr
