import numpy as np
import pinocchio as pin
import pytest

from controller.errors import InvalidParameter, VdcError
from controller.model import InertialPerturbation, build_arm_model, nominal_arm_model
from controller.gen3 import TOOL_POINT_OFFSET, rigid_gen3_urdf


def test_the_bracelet_and_the_gripper_add_up_to_pinocchios_last_body():
    arm = nominal_arm_model()
    link7, obj = arm.links[6], arm.obj
    total = pin.Inertia(link7.mass, link7.com, link7.inertia_com) + arm.frames.flange.act(
        pin.Inertia(obj.mass, obj.com, obj.inertia_com)
    )
    np.testing.assert_allclose(total.matrix(), arm.model.inertias[7].matrix(), atol=1e-12)
    assert 0.6 < obj.mass < 1.0  # the Robotiq 2F-85 with its fingers


def test_tool_point_sits_between_the_fingertips_along_the_flange_axis():
    arm = nominal_arm_model()
    data = arm.model.createData()
    q = pin.neutral(arm.model)
    pin.framesForwardKinematics(arm.model, data, q)
    flange = data.oMf[arm.flange_frame_id]
    tool = data.oMf[arm.tool_frame_id]
    offset = flange.actInv(tool.translation)
    np.testing.assert_allclose(offset, [0.0, 0.0, TOOL_POINT_OFFSET], atol=1e-12)
    np.testing.assert_allclose(tool.rotation, flange.rotation, atol=1e-12)


def test_the_constant_force_transforms_match_pinocchios_dual_action():
    arm = nominal_arm_model()
    for placement, u in zip(arm.frames.joint_placements, arm.frames.base_U_T):
        np.testing.assert_allclose(u, placement.toDualActionMatrix(), atol=1e-12)
    np.testing.assert_allclose(arm.frames.flange_U, arm.frames.flange.toDualActionMatrix(), atol=1e-12)


def test_theta_holds_the_13_parameters_of_eq_29():
    body = nominal_arm_model().links[2]
    theta = body.theta()
    m, r, ic = body.mass, body.com, body.inertia_com
    assert theta[0] == m
    np.testing.assert_allclose(theta[1:4], m * r)
    np.testing.assert_allclose(theta[10:], np.diag(ic))
    assert theta[7] == pytest.approx(m * r[0] * r[1] - ic[0, 1])


def test_a_perturbed_description_changes_the_mass_and_com():
    pert = {"forearm_link": InertialPerturbation(mass_scale=1.05, com_shift=(0.002, 0.0, 0.0))}
    arm = build_arm_model(rigid_gen3_urdf(pert, keep_geometry=False))
    nominal = nominal_arm_model()
    assert arm.links[3].mass == pytest.approx(1.05 * nominal.links[3].mass)
    np.testing.assert_allclose(arm.links[3].com - nominal.links[3].com, [0.002, 0, 0], atol=1e-12)


def test_a_perturbation_of_an_unknown_link_is_refused():
    with pytest.raises(VdcError, match="unknown links"):
        rigid_gen3_urdf({"elbow_of_doom": InertialPerturbation()})


def _reference_model(name):
    """pinocchio's model of the arm straight from its URDF: the tool's movable
    joints locked at zero, the continuous joints read as (cos, sin) pairs."""
    import xml.etree.ElementTree as ET

    from controller.robot import load_robot

    robot = load_robot(name)
    full = pin.buildModelFromXML(robot.urdf_text())
    lock = [full.getJointId(n) for n in full.names[1:] if n not in robot.urdf_joints]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    assert [model.names[i] for i in range(1, model.njoints)] == list(robot.urdf_joints)
    del ET
    return model


def _configuration(model, q):
    """pinocchio's q of ``model`` for joint angles ``q`` (continuous joints as cos, sin)."""
    out = []
    for i, joint in enumerate(model.joints[1:]):
        out.extend([np.cos(q[i]), np.sin(q[i])] if joint.nq == 2 else [q[i]])
    return np.array(out)


@pytest.mark.parametrize("name", ["gen3", "fr3", "ur5"])
def test_vdc_recursion_as_inverse_dynamics_equals_rnea_of_the_robots_own_urdf(name):
    from controller.vdc import vdc_inverse_dynamics

    arm = nominal_arm_model(name)
    reference = _reference_model(name)
    data = reference.createData()
    rng = np.random.default_rng(3)
    n = arm.nv
    assert n == reference.nv == (6 if name == "ur5" else 7)
    worst = 0.0
    for _ in range(20):
        q, dq, ddq = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-10, 10, n)
        tau = vdc_inverse_dynamics(arm, q, dq, ddq)
        ref = pin.rnea(reference, data, _configuration(reference, q), dq, ddq)
        worst = max(worst, float(np.abs(tau - ref).max()))
    assert worst < 1e-8


def test_an_unknown_robot_has_no_arm_model():
    with pytest.raises(InvalidParameter, match="gen3, fr3, ur5"):
        nominal_arm_model("kuka")
