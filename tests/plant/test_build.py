"""The MuJoCo model against pinocchio (the same URDF, loaded independently), the model error and the physics step."""

from __future__ import annotations

from dataclasses import fields

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.plant import (
    MODEL_ERROR_COM,
    MODEL_ERROR_MASS,
    Gen3Plant,
    PlantParameters,
)
from app.plant.build import PLANT_INTEGRATOR
from controller.errors import VdcError
from controller.model import build_arm_model, nominal_arm_model
from controller.gen3 import GEN3_HOME, LINK_NAMES, rigid_gen3_urdf
from controller.spatial import orientation_error

from .support import (
    NO_FRICTION,
    nominal_plant,
    random_configurations,
)


def test_tool_point_pose_matches_pinocchio_over_random_configurations():
    plant = nominal_plant()
    arm = nominal_arm_model()
    data = arm.model.createData()
    m, d = plant.model, plant.data
    for q in random_configurations(100):
        d.qpos[plant.q_qposadr] = q
        mujoco.mj_kinematics(m, d)
        pose = arm.tool_pose(data, q)
        position = d.site_xpos[plant.tool_site_id]
        rotation = d.site_xmat[plant.tool_site_id].reshape(3, 3)
        assert np.linalg.norm(position - pose.translation) < 1e-6
        assert np.linalg.norm(orientation_error(pose.rotation, rotation)) < 1e-6


def test_rigid_link_mass_matrix_and_gravity_match_pinocchio_without_model_error():
    plant = nominal_plant()
    arm = nominal_arm_model()
    data = arm.model.createData()
    for q in random_configurations(8, seed=1):
        plant.reset(q)
        mass = plant.rigid_mass_matrix()
        mass_pin = pin.crba(arm.model, data, q)
        assert np.linalg.norm(mass - mass_pin) < 1e-6 * np.linalg.norm(mass_pin)
        gravity = plant.gravity_torque()
        gravity_pin = pin.computeGeneralizedGravity(arm.model, data, q)
        assert np.linalg.norm(gravity - gravity_pin) < 1e-6 * np.linalg.norm(gravity_pin)


def test_model_error_is_the_recorded_perturbation_and_within_its_bounds():
    plant = Gen3Plant(PlantParameters.from_dict({"model_error": {"enabled": True, "seed": 7}}))
    nominal = nominal_arm_model()
    m = plant.model
    # True link masses (MuJoCo, gripper fused into the bracelet body) against
    # the controller's nominal ones (pinocchio, gripper merged into joint 7).
    ratios = []
    for i, name in enumerate(LINK_NAMES, start=1):
        ratio = m.body_mass[m.body(name).id] / nominal.model.inertias[i].mass
        ratios.append(ratio)
        assert abs(ratio - 1.0) <= MODEL_ERROR_MASS + 1e-12
    assert np.sum(np.abs(np.array(ratios) - 1.0) > 0.005) >= 3
    for pert in plant.perturbation.values():
        assert abs(pert.mass_scale - 1.0) <= MODEL_ERROR_MASS
        assert np.linalg.norm(pert.com_shift) <= MODEL_ERROR_COM
    # Pinocchio loaded with the recorded perturbation reproduces the plant's
    # dynamics, while the nominal model does not.
    truth = build_arm_model(rigid_gen3_urdf(dict(plant.perturbation), keep_geometry=False))
    q = random_configurations(1, seed=3)[0]
    plant.reset(q)
    gravity = plant.gravity_torque()
    gravity_true = pin.computeGeneralizedGravity(truth.model, truth.model.createData(), q)
    gravity_nominal = pin.computeGeneralizedGravity(
        nominal.model, nominal.model.createData(), q
    )
    assert np.linalg.norm(gravity - gravity_true) < 1e-6 * np.linalg.norm(gravity_true)
    assert np.linalg.norm(gravity - gravity_nominal) > 1e-3 * np.linalg.norm(gravity_true)
    mass_true = pin.crba(truth.model, truth.model.createData(), q)
    assert np.linalg.norm(plant.rigid_mass_matrix() - mass_true) < 1e-6 * np.linalg.norm(mass_true)


def test_same_model_error_seed_gives_the_same_plant_and_another_seed_does_not():
    def inertial(seed):
        m = Gen3Plant(PlantParameters.from_dict({"model_error": {"enabled": True, "seed": seed}})).model
        return np.concatenate([m.body_mass, m.body_ipos.ravel(), m.body_inertia.ravel()])

    np.testing.assert_array_equal(inertial(11), inertial(11))
    assert not np.allclose(inertial(11), inertial(12))


def test_one_millisecond_physics_step_diverges_where_the_sub_stepped_plant_does_not():
    # Frictionless, so that no damping hides the explicit-spring instability.
    plant = nominal_plant(NO_FRICTION)
    assert plant.omega_max * 1e-3 > 2.0 > 4 * plant.omega_max * 1e-4
    rng = np.random.default_rng(0)
    pushes = rng.normal(0.0, 5.0, size=(300, 7))
    tau = plant.gravity_torque()
    for push in pushes:
        meas = plant.step(tau + push)
    assert np.abs(meas.dq).max() < 5.0
    # The same model and inputs with one 1 ms physics step per tick.
    m = plant.model
    plant.reset()
    d = mujoco.MjData(m)
    d.qpos[:] = plant.data.qpos
    m.opt.timestep = 1e-3
    exploded = False
    for push in pushes:
        d.ctrl[:] = tau + push
        mujoco.mj_step(m, d)
        if not np.isfinite(d.qvel).all() or np.abs(d.qvel).max() > 1e3:
            exploded = True
            break
    assert exploded
    with pytest.raises(VdcError, match="simulation.physics_substeps"):
        nominal_plant({"simulation": {"physics_substeps": 2}})


def test_the_euler_plant_reads_what_the_implicitfast_plant_reads_through_friction_limits_and_contact():
    # The plant integrates with Euler (PLANT_INTEGRATOR) because, on this model,
    # MuJoCo's implicitfast computes the same step at more cost: its velocity
    # derivative is the joint damping alone (motor actuators have no
    # velocity-dependent force, the tendons no damping), which Euler's
    # implicit damping also uses. So every reading of the default (realistic)
    # plant must agree with implicitfast's to rounding error, 1e-12 relative
    # plus 1e-11 of each field's scale (the tolerance of the legacy-readings
    # test), over a run that slides and sticks in friction, presses a joint
    # limit and touches the obstacle; a one-in-a-million change of the joint
    # damping breaks it (checked below).
    q0 = GEN3_HOME.copy()
    q0[5] = -2.05  # 0.04 rad from joint 6's lower limit

    def run(integrator, damping_scale=1.0):
        plant = Gen3Plant(q0=q0)
        plant.model.opt.integrator = integrator
        plant.model.dof_damping[:] *= damping_scale
        plant.set_obstacle(enabled=True, height=plant.measure().tool_position[2] + 0.003)
        hold = plant.gravity_torque()
        rng = np.random.default_rng(5)
        rows, limit_rows, contact_ticks = [], 0, 0
        for _ in range(400):
            tau = hold + rng.normal(0.0, 2.0, 7)
            tau[5] -= 8.0  # towards the limit
            meas = plant.step(tau, rng.normal(0.0, 5.0, 6))
            rows.append(np.concatenate([np.ravel(getattr(meas, f.name)) for f in fields(meas)
                                        if f.name not in ("t", "in_contact")]))
            d = plant.data
            limit_rows += int(np.sum(d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT))
            contact_ticks += meas.in_contact
        return np.array(rows), limit_rows, contact_ticks

    def agree(a, b):
        scale = np.maximum(1.0, np.abs(a).max(axis=0))
        return bool(np.all(np.abs(a - b) <= 1e-12 * np.abs(a) + 1e-11 * scale))

    euler, limit_rows, contact_ticks = run(PLANT_INTEGRATOR)
    assert limit_rows > 0 and contact_ticks > 0  # the run exercises both
    implicitfast, _, _ = run(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    assert agree(euler, implicitfast)
    assert not agree(euler, run(mujoco.mjtIntegrator.mjINT_IMPLICITFAST, 1.0 + 1e-6)[0])
