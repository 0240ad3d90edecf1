"""The URDF that vdc-lab loads for a robot: rigid tool, one coordinate per joint.

Both the controller's pinocchio model (``controller.model``) and the MuJoCo
plant (``app.plant.build``) read :func:`rigid_urdf`, so they see the same arm.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import InvalidParameter
from .robot import RobotDescription, load_robot

#: Range [rad] given to continuous joints, so that every loader keeps one
#: coordinate per joint (``controller.joint_limits`` reads it as continuous).
CONTINUOUS_LIMIT = 4.0 * np.pi
#: Top-level URDF elements that are neither links nor joints (ros2_control,
#: gazebo, transmissions): dropped, the loaders need none of them.
_KEEP = ("link", "joint", "material")


@dataclass(frozen=True)
class InertialPerturbation:
    """Multiplicative and additive changes to one link's inertial block.

    Attributes:
        mass_scale: factor on the mass and the rotational inertia [-].
        com_shift: shift of the centre of mass in the link frame [m].
    """

    mass_scale: float = 1.0
    com_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _origin(element: ET.Element | None) -> pin.SE3:
    if element is None:
        return pin.SE3.Identity()
    xyz = np.array([float(v) for v in element.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in element.get("rpy", "0 0 0").split()])
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)


def _set_origin(parent: ET.Element, placement: pin.SE3) -> None:
    element = parent.find("origin")
    if element is None:
        element = ET.SubElement(parent, "origin")
    element.set("xyz", " ".join(repr(float(v)) for v in placement.translation))
    element.set("rpy", " ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(placement.rotation)))


def _align_axis_with_z(root: ET.Element, joint: ET.Element) -> None:
    """Turn ``joint``'s frame so that its axis is +z, keeping the kinematics.

    The VDC frames {B_i} have z along the joint axis (``controller.model``).
    With ``R_a z = axis``, the joint origin becomes ``X R_a`` and everything
    placed in the child link's frame (inertial, visuals, collisions, child
    joints) is re-expressed through ``R_a^T``: the same arm, other link axes.
    """
    element = joint.find("axis")
    axis = np.array([float(v) for v in element.get("xyz").split()]) if element is not None \
        else np.array([1.0, 0.0, 0.0])
    axis /= np.linalg.norm(axis)
    z = np.array([0.0, 0.0, 1.0])
    if np.allclose(axis, z):
        return
    cross = np.cross(z, axis)
    angle = np.arctan2(np.linalg.norm(cross), axis @ z)
    direction = cross / np.linalg.norm(cross) if np.linalg.norm(cross) > 1e-12 else np.array([1.0, 0, 0])
    align = pin.SE3(pin.exp3(direction * angle), np.zeros(3))
    _set_origin(joint, _origin(joint.find("origin")) * align)
    if element is None:
        element = ET.SubElement(joint, "axis")
    element.set("xyz", "0 0 1")
    child = joint.find("child").get("link")
    inverse = align.inverse()
    for link in root.findall("link"):
        if link.get("name") == child:
            for tag in ("inertial", "visual", "collision"):
                for part in link.findall(tag):
                    _set_origin(part, inverse * _origin(part.find("origin")))
    for other in root.findall("joint"):
        if other.find("parent").get("link") == child:
            _set_origin(other, inverse * _origin(other.find("origin")))


def object_joint_names(robot: RobotDescription, root: ET.Element) -> tuple[str, ...]:
    """URDF joints whose child is one of the robot's object links."""
    objects = set(robot.object_links)
    return tuple(j.get("name") for j in root.iter("joint")
                 if j.find("child").get("link") in objects)


def rigid_urdf(robot: str | RobotDescription = "gen3",
               perturbations: dict[str, InertialPerturbation] | None = None,
               keep_geometry: bool = True) -> str:
    """URDF text of ``robot`` with a rigid tool and revolute arm joints.

    The arm's joints are renamed ``joint_1 .. joint_n`` and turned to rotate
    about their own +z (``_align_axis_with_z``: a no-op on the Gen3 and the
    FR3, the UR5's y axes); every other movable
    joint (the gripper's) becomes ``fixed`` (fingers as the URDF has them at
    zero), and continuous arm joints become revolute with
    ``+-CONTINUOUS_LIMIT``.

    Args:
        robot: a name of ``controller.robot.ROBOTS`` or a description.
        perturbations: optional per-link inertial changes (the plant's model
            error); keys are URDF link names.
        keep_geometry: drop ``<visual>``/``<collision>`` when False (the
            MuJoCo plant needs no meshes: only the tool point touches).

    Raises:
        InvalidParameter: a perturbation names an unknown link, or the URDF
            lacks a joint or link the description names.
    """
    robot = load_robot(robot)
    root = ET.fromstring(robot.urdf_text())
    for child in list(root):
        if child.tag not in _KEEP:
            root.remove(child)
    perturbations = perturbations or {}
    link_names = {link.get("name") for link in root.iter("link")}
    missing = [n for n in (*robot.links, *robot.object_links, robot.flange_link, robot.base_link)
               if n not in link_names]
    if missing:
        raise InvalidParameter(f"robot {robot.name!r}: the URDF has no link {missing}")
    unknown = set(perturbations) - link_names
    if unknown:
        raise InvalidParameter(f"perturbation names unknown links: {sorted(unknown)}")
    rename = {u: v for u, v in zip(robot.urdf_joints, robot.joint_names)}
    joints = {j.get("name") for j in root.iter("joint")}
    absent = [n for n in robot.urdf_joints if n not in joints]
    if absent:
        raise InvalidParameter(f"robot {robot.name!r}: the URDF has no joint {absent}")
    for joint in root.iter("joint"):
        name = joint.get("name")
        if name in rename:
            joint.set("name", rename[name])
            _align_axis_with_z(root, joint)
            if joint.get("type") == "continuous":
                joint.set("type", "revolute")
                limit = joint.find("limit")
                limit.set("lower", str(-CONTINUOUS_LIMIT))
                limit.set("upper", str(CONTINUOUS_LIMIT))
        elif joint.get("type") != "fixed":
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "mimic", "safety_controller"):
                for child in joint.findall(tag):
                    joint.remove(child)
    for link in root.iter("link"):
        if not keep_geometry:
            for tag in ("visual", "collision"):
                for child in link.findall(tag):
                    link.remove(child)
        pert = perturbations.get(link.get("name"))
        inertial = link.find("inertial")
        if pert is None or inertial is None:
            continue
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * pert.mass_scale))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key)) * pert.mass_scale))
        origin = inertial.find("origin")
        xyz = np.array([float(v) for v in origin.get("xyz").split()])
        origin.set("xyz", " ".join(repr(float(v)) for v in xyz + pert.com_shift))
    return ET.tostring(root, encoding="unicode")


def object_link_names(robot: str | RobotDescription = "gen3") -> tuple[str, ...]:
    """The robot's object links that carry an inertial block (the payload)."""
    robot = load_robot(robot)
    root = ET.fromstring(rigid_urdf(robot, keep_geometry=False))
    objects = set(robot.object_links)
    return tuple(link.get("name") for link in root.iter("link")
                 if link.get("name") in objects and link.find("inertial") is not None)


__all__ = ["CONTINUOUS_LIMIT", "InertialPerturbation", "object_joint_names", "object_link_names",
           "rigid_urdf"]
