"""The controller's model of an arm and the paper's frames {B_i}, {T_i}, {T_O}, {O}, {E}.

This is the one place where the virtual decomposition of Figs. 1 and 3 is
read off a robot's URDF (``controller.robot_urdf.rigid_urdf`` of its
description, ``controller.robot``):

* link ``i`` (i = 1..n) is the URDF body moved by ``joint_i``; its frame
  {B_i} is the joint frame (z along the joint axis, at the joint);
* {T_i} (i = 2..n) is fixed on link ``i-1`` and coincides with {B_i} when
  ``q_i = 0``: ``B_{i-1}_X_T_i`` is the URDF joint origin of ``joint_i``;
* {T_O} is the tool flange (the description's ``flange_link``) fixed on
  link n, where the wrist F/T sensor sits;
* the *object* is the rigid tool (the description's ``object_links``, a
  gripper's fingers fixed). Its frame {O} coincides with {T_O};
* {E} is the contact point, ``tool_offset`` along the flange z axis.

Link n keeps only its own body (the object is split off again) so that the
object is exactly what the F/T sensor at the flange carries.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import pinocchio as pin

from .errors import InvalidParameter
from .robot import DEFAULT_ROBOT, ROBOTS, RobotDescription, load_robot
from .robot_urdf import InertialPerturbation, object_joint_names, rigid_urdf
from .spatial import force_transform

#: Upward gravity [m/s^2] in world axes (world z is up, gravity is -9.81 z).
GRAVITY_UP = np.array([0.0, 0.0, 9.81])


@dataclass(frozen=True)
class VdcFrames:
    """Constant frame placements of the virtual decomposition (Figs. 1, 3).

    Attributes:
        joint_placements: ``B_{i-1}_X_T_i`` for i = 1..n (``B_0`` = base),
            as (R, p) pairs [-, m].
        flange: ``B_n_X_T_O`` [-, m].
        tool: ``O_X_E`` [-, m].
        base_U_T: ``B_{i-1}_U_T_i`` (n x 6 x 6), the constant force transforms.
        flange_U: ``B_n_U_T_O`` (6x6).
        tool_U: ``O_U_E`` (6x6).
    """

    joint_placements: tuple[pin.SE3, ...]
    flange: pin.SE3
    tool: pin.SE3
    base_U_T: np.ndarray = field(repr=False)
    flange_U: np.ndarray = field(repr=False)
    tool_U: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class RigidBodyParameters:
    """Inertial parameters of one VDC rigid body, in its own frame.

    Attributes:
        mass: [kg].
        com: centre of mass in the body frame [m].
        inertia_com: rotational inertia about the centre of mass, body axes
            [kg m^2].
    """

    mass: float
    com: np.ndarray
    inertia_com: np.ndarray

    def theta(self) -> np.ndarray:
        """The 13-parameter vector of eq. (29) (see ``rigid_body``)."""
        m, (rx, ry, rz), i = self.mass, self.com, self.inertia_com
        return np.array(
            [
                m, m * rx, m * ry, m * rz,
                m * rx * rx, m * ry * ry, m * rz * rz,
                m * rx * ry - i[0, 1], m * rx * rz - i[0, 2], m * ry * rz - i[1, 2],
                i[0, 0], i[1, 1], i[2, 2],
            ]
        )


@dataclass(frozen=True)
class ArmModel:
    """The controller's nominal model of an arm: pinocchio plus VDC frames.

    Attributes:
        model: n-DOF pinocchio model, the tool merged into joint n.
        tool_frame_id: pinocchio frame id of {E}.
        flange_frame_id: pinocchio frame id of {T_O}.
        frames: the constant VDC frame placements.
        links: inertial parameters of links 1..n in {B_i} (link n without the object).
        obj: inertial parameters of the object (tool) in {O}.
        robot: the description the model was built from.
    """

    model: pin.Model
    tool_frame_id: int
    flange_frame_id: int
    frames: VdcFrames
    links: tuple[RigidBodyParameters, ...]
    obj: RigidBodyParameters
    robot: RobotDescription = field(default_factory=lambda: load_robot(DEFAULT_ROBOT), repr=False)

    @property
    def nv(self) -> int:
        return self.model.nv

    def tool_pose(self, data: pin.Data, q: np.ndarray) -> pin.SE3:
        """World pose of {E} at ``q`` [rad] (updates ``data``)."""
        pin.framesForwardKinematics(self.model, data, q)
        return data.oMf[self.tool_frame_id]


def _body_parameters(inertia: pin.Inertia) -> RigidBodyParameters:
    return RigidBodyParameters(
        mass=float(inertia.mass),
        com=np.array(inertia.lever),
        inertia_com=np.array(inertia.inertia),
    )


def build_arm_model(urdf_text: str | None = None, *,
                    robot: str | RobotDescription = DEFAULT_ROBOT) -> ArmModel:
    """Load the nominal n-DOF model of ``robot`` and its VDC frames.

    Args:
        urdf_text: URDF to load (for example a perturbed one); by default the
            robot's nominal rigid-tool URDF (``rigid_urdf``).
        robot: a name of ``controller.robot.ROBOTS`` or a description.

    Raises:
        InvalidParameter: an unknown robot, or a URDF that does not hold the
            description's chain (one coordinate per joint, in order).
    """
    robot = load_robot(robot)
    n = robot.n_joints
    if urdf_text is None:
        urdf_text = rigid_urdf(robot, keep_geometry=False)
    model = pin.buildModelFromXML(urdf_text)
    if model.nv != n or model.nq != n:
        raise InvalidParameter(f"robot {robot.name!r}: expected a {n}-DOF chain, got "
                               f"nq={model.nq}, nv={model.nv}")
    for i, name in enumerate(robot.joint_names, start=1):
        if model.names[i] != name:
            raise InvalidParameter(f"joint {i} is {model.names[i]!r}, expected {name!r}")
    flange_id = model.getFrameId(robot.flange_link)
    # Copy: the placement is a view into the frame vector, which addFrame reallocates.
    flange = model.frames[flange_id].placement.copy()  # in joint-n frame
    tool_in_flange = pin.SE3(np.eye(3), np.array([0.0, 0.0, robot.tool_offset]))
    tool_id = model.addFrame(
        pin.Frame("tool_point", n, flange_id, flange * tool_in_flange, pin.FrameType.OP_FRAME)
    )
    # The tool's fixed bodies were merged into joint n; their inertias are
    # kept on the FIXED_JOINT frames, which lets the object be split off again.
    object_joints = set(object_joint_names(robot, ET.fromstring(urdf_text)))
    obj_in_bn = pin.Inertia.Zero()
    for frame in model.frames:
        if (frame.parentJoint == n and frame.type == pin.FrameType.FIXED_JOINT
                and frame.name in object_joints):
            obj_in_bn += frame.placement.act(frame.inertia)
    last = model.inertias[n] - obj_in_bn
    links = [_body_parameters(model.inertias[i]) for i in range(1, n)]
    links.append(_body_parameters(last))
    obj = _body_parameters(flange.actInv(obj_in_bn))
    placements = tuple(model.jointPlacements[i] for i in range(1, n + 1))
    frames = VdcFrames(
        joint_placements=placements,
        flange=flange,
        tool=tool_in_flange,
        base_U_T=np.stack(
            [force_transform(p.rotation, p.translation) for p in placements]
        ),
        flange_U=force_transform(flange.rotation, flange.translation),
        tool_U=force_transform(tool_in_flange.rotation, tool_in_flange.translation),
    )
    return ArmModel(
        model=model,
        tool_frame_id=tool_id,
        flange_frame_id=flange_id,
        frames=frames,
        links=tuple(links),
        obj=obj,
        robot=robot,
    )


@lru_cache(maxsize=None)
def _nominal_cached(name: str) -> ArmModel:
    return build_arm_model(robot=name)


def nominal_arm_model(robot: str | RobotDescription = DEFAULT_ROBOT) -> ArmModel:
    """The nominal model of ``robot``, built once per process and shipped robot
    (treat as read-only); a description that is not a shipped one is built anew.

    Raises:
        InvalidParameter: an unknown robot name (the message lists ``ROBOTS``).
    """
    if isinstance(robot, RobotDescription):
        if robot.name in ROBOTS and robot is load_robot(robot.name):
            return _nominal_cached(robot.name)
        return build_arm_model(robot=robot)
    return _nominal_cached(load_robot(robot).name)


__all__ = ["GRAVITY_UP", "ArmModel", "InertialPerturbation", "RigidBodyParameters", "VdcFrames",
           "build_arm_model", "nominal_arm_model"]
