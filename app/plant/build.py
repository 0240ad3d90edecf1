"""The MuJoCo model of a flexible-joint arm, and the seeded model error.

``build_plant_model`` compiles, with ``mujoco.MjSpec``, the same URDF the
controller's pinocchio model reads (``controller.robot_urdf.rigid_urdf`` of
the robot's description, no meshes), extended to the reduced Spong model of eq. 6: every link hinge
``q_i`` gets a sibling rotor body with a hinge ``phi_i`` (the reflected rotor
inertia is its ``armature``), a fixed tendon ``q_i - phi_i`` of stiffness
``k_f`` couples them, and a ``motor`` actuator on ``phi_i`` saturates at the
torque limit. Friction (eq. 8) is joint ``damping`` plus ``frictionloss`` on
both sides. ``sample_model_error`` draws the true plant's inertial deviation
from the nominal URDF; ``stiffest_mode`` bounds the physics step. Why the
numbers are what they are (solref, step, integrator) is in the README,
"The simulated robot".
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
import scipy.linalg

from controller.errors import InvalidParameter
from controller.model import GRAVITY_UP, InertialPerturbation
from controller.robot import DEFAULT_ROBOT, RobotDescription, load_robot
from controller.robot_urdf import object_link_names, rigid_urdf

from .parameters import MODEL_ERROR_COM, MODEL_ERROR_MASS, PlantParameters

#: Mass [kg] and principal inertia [kg m^2] of a rotor body: negligible on
#: purpose (the link-side mass matrix then matches pinocchio's to ~1e-9
#: relative); the rotor inertia is the joint armature.
ROTOR_BODY_MASS = 1e-9
ROTOR_BODY_INERTIA = 1e-12
#: The physics integrator: ``Euler``, whose implicit damping is what
#: ``implicitfast`` computes on this model (``tests/plant/test_build.py``
#: compares their readings) at fewer instructions per step.
PLANT_INTEGRATOR = mujoco.mjtIntegrator.mjINT_EULER
#: Visual obstacle: half extents [m] and centre (x, y) [m] of the box.
OBSTACLE_HALF_SIZE = (0.35, 0.35, 0.005)
OBSTACLE_CENTER_XY = (0.45, 0.0)


def gripper_link_names(robot: str | RobotDescription = DEFAULT_ROBOT) -> tuple[str, ...]:
    """URDF links of the robot's tool with inertia (the paper's object, the payload)."""
    return object_link_names(robot)


def sample_model_error(seed: int,
                       robot: str | RobotDescription = DEFAULT_ROBOT) -> dict[str, InertialPerturbation]:
    """The seeded inertial perturbation of the true plant (URDF link -> change).

    Each of the n arm links, and the tool as one rigid body (the same
    change on all its URDF links, so its total mass and inertia scale by the
    same factor and its centre of mass moves by the same vector), gets a
    mass/inertia factor ``1 + U(-0.05, 0.05)`` and a centre-of-mass shift
    uniform in a ball of radius 3 mm [m] (link axes), drawn from
    ``np.random.default_rng(seed)``.
    """
    robot = load_robot(robot)
    rng = np.random.default_rng(seed)
    out: dict[str, InertialPerturbation] = {}
    gripper = gripper_link_names(robot)
    for group in [(name,) for name in robot.links] + [gripper]:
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


def sample_stiffness_error(seed: int, error: float, n_joints: int = 7) -> np.ndarray:
    """Factors (n,) on the nominal ``k_f``: ``1 + U(-error, error)`` per joint [-].

    Drawn from ``np.random.default_rng([seed, 1])``, a stream of its own, so
    that the inertial perturbation of the same seed is unchanged.
    """
    rng = np.random.default_rng([seed, 1])
    return 1.0 + rng.uniform(-error, error, n_joints)


def build_plant_model(
    params: PlantParameters,
    perturbation: Mapping[str, InertialPerturbation] | None = None,
    joint_stiffness: np.ndarray | None = None,
    robot: str | RobotDescription = DEFAULT_ROBOT,
) -> mujoco.MjModel:
    """Compile the flexible-joint ``robot`` (see the module docstring).

    Names: link hinges ``joint_i``, motor hinges ``motor_i``, rotor bodies
    ``rotor_i``, tendons ``spring_i``, actuators ``tau_i`` (i = 1..n), sites
    ``flange`` ({T_O}) and ``tool_point`` ({E}) on the last link, visual
    geom ``obstacle``. Native contacts are disabled: the obstacle is a
    penalty force computed by the plant (``app.plant.contact``).
    ``joint_stiffness`` [N m/rad] (n,) is the true ``k_f`` of the springs
    (``params.joints.joint_stiffness`` if None).

    Raises:
        InvalidParameter: ``params`` are for another number of joints.
    """
    robot = load_robot(robot)
    if params.n_joints != robot.n_joints:
        raise InvalidParameter(f"plant parameters for {params.n_joints} joints on the "
                               f"{robot.n_joints}-joint {robot.name}: use "
                               f"PlantParameters.for_robot({robot.name!r})")
    if joint_stiffness is None:
        joint_stiffness = params.joints.joint_stiffness
    urdf = rigid_urdf(robot, dict(perturbation or {}), keep_geometry=False)
    spec = mujoco.MjSpec.from_string(urdf)
    # Keep the visual-only obstacle geom (the URDF importer discards
    # non-colliding geoms by default); the URDF itself has no geometry.
    spec.compiler.discardvisual = False
    h = params.simulation.physics_timestep
    # The stiffest solref MuJoCo accepts: frictionloss then acts as
    # f_c sign(dq) at every speed that matters (MuJoCo's default 0.02 s makes
    # it a saturating damper that under-brakes the light joints).
    friction_ref = [2.0 * h, 1.0]

    # {T_O} and {E} as sites on the flange body; the compiler fuses the
    # jointless tool bodies into the last link and keeps the sites.
    flange = spec.body(robot.flange_link)
    flange.add_site(name="flange", size=[0.005, 0, 0])
    flange.add_site(name="tool_point", pos=[0.0, 0.0, robot.tool_offset], size=[0.005, 0, 0])
    continuous = robot.continuous_joints

    for i, name in enumerate(robot.joint_names):
        joint = spec.joint(name)
        link = joint.parent
        joint.damping = [params.friction.link_viscous[i], 0.0, 0.0]
        joint.frictionloss = params.friction.link_coulomb[i]
        joint.solref_friction = friction_ref
        joint.armature = 0.0
        joint.limited = (
            mujoco.mjtLimited.mjLIMITED_FALSE
            if name in continuous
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
            armature=params.joints.rotor_inertia[i],
            damping=[params.friction.motor_viscous[i], 0.0, 0.0],
            frictionloss=params.friction.motor_coulomb[i],
            solref_friction=friction_ref,
            limited=mujoco.mjtLimited.mjLIMITED_FALSE,
        )
        # L = q - phi, force -k L: +k (phi - q) on q and -k (phi - q) on phi.
        spring = spec.add_tendon(
            name=f"spring_{i + 1}",
            stiffness=[float(joint_stiffness[i]), 0.0, 0.0],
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
        actuator.ctrlrange = [-params.joints.torque_limit[i], params.joints.torque_limit[i]]

    # Visual-only obstacle (contype = conaffinity = 0): the contact is the
    # penalty force of Gen3Plant, computed at {E}.
    spec.worldbody.add_geom(
        name="obstacle",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(OBSTACLE_HALF_SIZE),
        pos=[*OBSTACLE_CENTER_XY, params.obstacle.height - OBSTACLE_HALF_SIZE[2]],
        rgba=[0.55, 0.45, 0.35, 0.6 if params.obstacle.enabled else 0.0],
        contype=0,
        conaffinity=0,
        group=1,
    )

    opt = spec.option
    opt.timestep = h
    # Euler with implicit joint damping (eulerdamp, on by default): stable on
    # the light wrist; stiffness stays explicit (see stiffest_mode). With motor
    # actuators (no velocity-dependent force) and no tendon damping, the
    # velocity derivative implicitfast would build is exactly this diagonal
    # damping, so both integrate the same; Euler skips building it.
    opt.integrator = PLANT_INTEGRATOR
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
    against the full mass matrix (links and rotors). The explicit spring
    integration is stable only while ``omega h < 2``. Updates ``data``.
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
