"""The MuJoCo plant against independent references (pinocchio, eq. 6, eq. 8).

Pinocchio loads the same URDF text independently of MuJoCo, so agreement of
kinematics, mass matrix, gravity and Jacobians is real evidence. Friction and
the flexible joints are checked through the equations of motion (pinocchio's
RNEA on the link side, ``I_m ddphi`` on the motor side), not by reading back
the parameters the plant was given.
"""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.plant import (
    DEFAULT_PARAMETERS_PATH,
    MODEL_ERROR_COM,
    MODEL_ERROR_MASS,
    Gen3Plant,
    PlantParameters,
    describe_plant,
    load_default_plant_parameters,
)
from controller.errors import VdcError
from controller.model import (
    GEN3_HOME,
    LINK_NAMES,
    TOOL_POINT_OFFSET,
    build_arm_model,
    nominal_arm_model,
    rigid_gen3_urdf,
)
from controller.spatial import orientation_error

QUIET = dict(torque_sensor_noise=0.0, ft_force_noise=0.0, ft_torque_noise=0.0)
NO_COULOMB = dict(link_coulomb=[0.0] * 7, motor_coulomb=[0.0] * 7)
NO_FRICTION = dict(link_viscous=[0.0] * 7, motor_viscous=[0.0] * 7, **NO_COULOMB)
#: Ranges [rad] for random configurations (joints 2, 4, 6 inside their limits).
Q_LOW = np.array([-np.pi, -2.2, -np.pi, -2.5, -np.pi, -2.0, -np.pi])
Q_HIGH = -Q_LOW


def nominal_plant(**changes) -> Gen3Plant:
    return Gen3Plant(PlantParameters(model_error=False, **changes))


def random_configurations(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(Q_LOW, Q_HIGH, size=(n, 7))


def hold_torque(plant: Gen3Plant, meas, phi_ref, kp=3000.0, kd=100.0, gravity=None):
    """Motor-side PD on phi around ``phi_ref`` plus a gravity feed-forward."""
    if gravity is None:
        gravity = plant.gravity_torque()
    return gravity + kp * (phi_ref - meas.phi) - kd * meas.dphi


def tool_jacobian(arm, data, q) -> np.ndarray:
    """Pinocchio's 6x7 Jacobian of {E}, ``[v; w]`` in world axes."""
    pin.computeJointJacobians(arm.model, data, q)
    pin.framesForwardKinematics(arm.model, data, q)
    return pin.getFrameJacobian(arm.model, data, arm.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)


# -- kinematics and rigid-body dynamics ---------------------------------------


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
    plant = Gen3Plant(PlantParameters(model_error=True, model_error_seed=7))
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
        m = Gen3Plant(PlantParameters(model_error=True, model_error_seed=seed)).model
        return np.concatenate([m.body_mass, m.body_ipos.ravel(), m.body_inertia.ravel()])

    np.testing.assert_array_equal(inertial(11), inertial(11))
    assert not np.allclose(inertial(11), inertial(12))


# -- flexible joints (eq. 6) --------------------------------------------------


def test_joint_torque_sensor_reads_the_mujoco_spring_torque():
    plant = nominal_plant(**QUIET)
    rng = np.random.default_rng(0)
    meas = plant.reset()
    gravity = plant.gravity_torque()
    for _ in range(50):
        meas = plant.step(gravity + rng.normal(0.0, 10.0, 7))
    # MuJoCo's own tendon spring force at this state, on q and on phi.
    probe = mujoco.MjData(plant.model)
    probe.qpos[:] = plant.data.qpos
    mujoco.mj_forward(plant.model, probe)
    np.testing.assert_allclose(meas.tau_t, probe.qfrc_spring[plant.q_dofadr], atol=1e-9)
    np.testing.assert_allclose(meas.tau_t, -probe.qfrc_spring[plant.phi_dofadr], atol=1e-9)
    np.testing.assert_allclose(
        meas.tau_t, plant.params.joint_stiffness * (meas.phi - meas.q), atol=1e-9
    )
    assert np.abs(meas.tau_t).max() > 1.0  # a real load, not zeros


def test_joint_torque_sensor_noise_has_the_configured_spread():
    plant = Gen3Plant(PlantParameters(torque_sensor_noise=0.2))
    meas = plant.reset()
    gravity = plant.gravity_torque()
    errors = []
    for _ in range(1000):
        meas = plant.step(gravity)
        errors.append(meas.tau_t - meas.tau_t_true)
    errors = np.array(errors)
    assert np.all(np.abs(errors.std(axis=0) / 0.2 - 1.0) < 0.1)
    assert np.all(np.abs(errors.mean(axis=0)) < 4 * 0.2 / np.sqrt(1000))


def test_static_deflection_under_a_known_wrench_equals_load_over_stiffness():
    # No Coulomb friction (it would leave a stiction band of f_c / k_f) and a
    # heavy link damping so that the springs settle quickly.
    params = PlantParameters(
        model_error=True, model_error_seed=3, link_viscous=[40.0] * 7, **NO_COULOMB, **QUIET
    )
    plant = Gen3Plant(params)
    truth = build_arm_model(rigid_gen3_urdf(dict(plant.perturbation), keep_geometry=False))
    data = truth.model.createData()
    wrench = np.array([12.0, -8.0, 20.0, 1.0, -0.6, 0.8])
    meas = plant.reset()
    phi_ref, gravity0 = meas.phi.copy(), plant.gravity_torque()
    for k in range(2500):
        ramp = min(1.0, k / 800.0)
        meas = plant.step(hold_torque(plant, meas, phi_ref, gravity=gravity0), ramp * wrench)
    assert np.abs(meas.dq).max() < 1e-6
    q = meas.q
    load = pin.computeGeneralizedGravity(truth.model, data, q) - tool_jacobian(truth, data, q).T @ wrench
    deflection = meas.phi - meas.q
    np.testing.assert_allclose(deflection, load / params.joint_stiffness, rtol=0, atol=1e-8)
    # The load is far from trivial: ~0.6 mrad of spring deflection, and the
    # wrench changes it by more than the 1e-8 rad tolerance on every joint.
    assert np.abs(deflection).max() > 5e-4
    unloaded = pin.computeGeneralizedGravity(truth.model, data, q) / params.joint_stiffness
    assert np.all(np.abs(deflection - unloaded) > 1e-6)


# -- friction (eq. 8) ---------------------------------------------------------


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_friction_follows_eq8_on_both_sides_of_every_joint(direction):
    """All joints are driven at a held 0.4 rad/s (motor PD on a ramp).

    Link side: resisting torque = tau_t - RNEA(q, dq, ddq) (pinocchio);
    motor side: tau_motor - tau_t - I_m ddphi; both averaged over 0.3 s
    of steady motion and compared with f_v dq + f_c sign(dq).
    """
    params = PlantParameters(model_error=False, **QUIET)
    plant = Gen3Plant(params)
    arm = nominal_arm_model()
    data = arm.model.createData()
    signs = direction * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    speed, t_ramp, dt = 0.4, 0.1, plant.dt
    meas = plant.reset()
    phi0 = meas.phi.copy()
    samples, applied = [meas], []  # applied[k]: tau_motor from samples[k] on
    for k in range(500):
        t = k * dt
        if t < t_ramp:  # smooth start: velocity 0.5 (1 - cos) up to `speed`
            vel = 0.5 * speed * (1.0 - np.cos(np.pi * t / t_ramp))
            pos = 0.5 * speed * (t - t_ramp / np.pi * np.sin(np.pi * t / t_ramp))
        else:
            vel, pos = speed, 0.5 * speed * t_ramp + speed * (t - t_ramp)
        tau = (
            plant.gravity_torque()
            + 4000.0 * (phi0 + signs * pos - meas.phi)
            + 150.0 * (signs * vel - meas.dphi)
        )
        meas = plant.step(tau)
        samples.append(meas)
        applied.append(meas.tau_motor)
    link, motor, expected_link, expected_motor = [], [], [], []
    for k in range(len(samples) - 300, len(samples) - 1):
        prev, now, nxt = samples[k - 1], samples[k], samples[k + 1]
        ddq = (nxt.dq - prev.dq) / (2 * dt)
        ddphi = (nxt.dphi - prev.dphi) / (2 * dt)
        link.append(now.tau_t - pin.rnea(arm.model, data, now.q, now.dq, ddq))
        motor.append(applied[k] - now.tau_t - params.rotor_inertia * ddphi)
        expected_link.append(params.link_viscous * now.dq + params.link_coulomb * np.sign(now.dq))
        expected_motor.append(
            params.motor_viscous * now.dphi + params.motor_coulomb * np.sign(now.dphi)
        )
        assert np.all(np.sign(now.dq) == signs)
    link, expected_link = np.mean(link, axis=0), np.mean(expected_link, axis=0)
    motor, expected_motor = np.mean(motor, axis=0), np.mean(expected_motor, axis=0)
    np.testing.assert_allclose(link, expected_link, rtol=0.05)
    np.testing.assert_allclose(motor, expected_motor, rtol=0.05)


# -- stability and holding -----------------------------------------------------


def test_arm_holds_its_pose_on_the_spring_preload_under_gravity_torques():
    # Without Coulomb friction nothing but the spring pre-load holds the arm
    # (a pre-load from the nominal model would sag ~25 um with model error).
    # Constant torques have no position feedback, so this equilibrium is only
    # marginally stable without stiction: 5 s here, 60 s below with friction.
    plant = Gen3Plant(PlantParameters(model_error=True, **NO_COULOMB))
    meas = plant.reset()
    start = meas.tool_position.copy()
    tau = plant.gravity_torque()
    for _ in range(5000):
        meas = plant.step(tau)
    drift = np.linalg.norm(meas.tool_position - start)
    assert drift < 1e-3
    assert drift < 5e-6


def test_default_plant_stays_finite_and_in_place_for_60_s_under_gravity_torques():
    plant = Gen3Plant()
    meas = plant.reset()
    start = meas.tool_position.copy()
    tau = plant.gravity_torque()
    for _ in range(60000):
        meas = plant.step(tau)
    assert meas.t == pytest.approx(60.0)
    assert np.isfinite(plant.data.qpos).all() and np.isfinite(plant.data.qvel).all()
    assert np.linalg.norm(meas.tool_position - start) < 1e-3


def test_one_millisecond_physics_step_diverges_where_the_sub_stepped_plant_does_not():
    # Frictionless, so that no damping hides the explicit-spring instability.
    plant = nominal_plant(**NO_FRICTION)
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
    with pytest.raises(VdcError, match="physics_substeps"):
        nominal_plant(physics_substeps=2)


# -- external wrenches at {E} -------------------------------------------------


def test_human_wrench_at_the_tool_point_is_ground_truth_and_read_by_the_ft_sensor():
    params = PlantParameters(model_error=False, ft_force_noise=0.1, ft_torque_noise=0.005)
    plant = Gen3Plant(params)
    arm = nominal_arm_model()
    data = arm.model.createData()
    wrench = np.array([15.0, -10.0, 5.0, 0.8, 0.3, -0.5])
    meas = plant.reset()
    phi_ref = meas.phi.copy()
    flange_err, tool_err = [], []
    for _ in range(200):
        q_before = meas.q
        meas = plant.step(hold_torque(plant, meas, phi_ref), wrench)
        # Applied at {E}: the generalized force is J_E(q)^T F (pinocchio),
        # on the link joints only.
        jac = tool_jacobian(arm, data, q_before)
        applied = plant.data.qfrc_applied
        np.testing.assert_allclose(applied[plant.q_dofadr], jac.T @ wrench, rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(applied[plant.phi_dofadr], 0.0)
        np.testing.assert_array_equal(meas.human_wrench, wrench)
        np.testing.assert_array_equal(meas.f_ext_true, wrench)
        assert not meas.in_contact
        # The ideal flange reading from pinocchio's flange and tool frames.
        pin.framesForwardKinematics(arm.model, data, meas.q)
        flange = data.oMf[arm.flange_frame_id]
        lever = data.oMf[arm.tool_frame_id].translation - flange.translation
        ideal = np.concatenate(
            [flange.rotation.T @ wrench[:3],
             flange.rotation.T @ (wrench[3:] + np.cross(lever, wrench[:3]))]
        )
        flange_err.append(meas.ft_flange - ideal)
        tool_err.append(meas.ft_wrench - meas.f_ext_true)
    sigma_flange = np.array([0.1] * 3 + [0.005] * 3)
    # At {E} the moment also carries the lever arm times the force noise.
    sigma_tool = np.array([0.1] * 3 + [np.hypot(0.005, TOOL_POINT_OFFSET * 0.1)] * 3)
    for err, sigma in ((np.array(flange_err), sigma_flange), (np.array(tool_err), sigma_tool)):
        assert np.all(np.abs(err) < 5 * sigma)
        assert np.all(np.abs(err.mean(axis=0)) < 3 * sigma / np.sqrt(len(err)) + 1e-9)
    # The noise is really there, with the configured size in flange axes.
    spread = np.array(flange_err).std(axis=0) / sigma_flange
    assert np.all((spread > 0.8) & (spread < 1.2))


def test_contact_force_is_stiffness_times_penetration_plus_damping():
    plant = nominal_plant(**QUIET)
    meas = plant.reset()
    phi_ref = meas.phi.copy()
    z0 = meas.tool_position[2]
    height, k, c, mu = z0 + 0.002, 2.0e4, 100.0, 0.3
    plant.set_obstacle(enabled=True, height=height, stiffness=k, damping=c, friction=mu)
    meas = plant.measure()
    assert meas.in_contact
    assert meas.contact_wrench[2] == pytest.approx(k * 0.002, rel=1e-9)
    arm = nominal_arm_model()
    data = arm.model.createData()
    push = np.array([6.0, -3.0, 0.0, 0.0, 0.0, 0.0])  # a sideways push: friction
    normals = []
    for _ in range(400):
        q_before, contact_before = meas.q, meas.contact_wrench
        meas = plant.step(hold_torque(plant, meas, phi_ref), push)
        # The contact wrench of the previous sample acted at {E} over this tick.
        jac = tool_jacobian(arm, data, q_before)
        np.testing.assert_allclose(
            plant.data.qfrc_applied[plant.q_dofadr], jac.T @ (contact_before + push),
            rtol=1e-9, atol=1e-9,
        )
        pen = height - meas.tool_position[2]
        assert meas.in_contact == (pen > 0)
        v = meas.tool_velocity
        expected = max(0.0, k * pen - c * v[2]) if pen > 0 else 0.0
        assert meas.contact_wrench[2] == pytest.approx(expected, rel=1e-9, abs=1e-9)
        tangential = meas.contact_wrench[:2]
        assert np.linalg.norm(tangential) <= mu * meas.contact_wrench[2] + 1e-12
        assert tangential @ v[:2] <= 0.0
        np.testing.assert_array_equal(meas.contact_wrench[3:], 0.0)
        np.testing.assert_allclose(meas.f_ext_true, meas.contact_wrench + push, atol=1e-12)
        normals.append(meas.contact_wrench[2])
    # The surface really pushed the tool up, with tens of newtons.
    assert meas.tool_position[2] > z0 + 1e-4
    assert 5.0 < np.mean(normals[-100:]) < k * 0.002
    # Disabled: no force even though the tool is below the surface height.
    plant.set_obstacle(enabled=False)
    meas = plant.step(hold_torque(plant, meas, phi_ref))
    assert meas.tool_position[2] < height
    assert not meas.in_contact
    np.testing.assert_array_equal(meas.contact_wrench, 0.0)
    np.testing.assert_array_equal(meas.f_ext_true, 0.0)


# -- parameters and input validation -----------------------------------------


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"joint_stiffness": [16e3, 16e3, -16e3, 16e3, 7.1e3, 7.1e3, 7.1e3]}, "joint_stiffness"),
        ({"link_viscous": [2.5, 2.5, float("nan"), 2.5, 1.5, 1.5, 1.5]}, "link_viscous"),
        ({"rotor_inertia": [0.3] * 6}, "rotor_inertia"),
        ({"motor_coulomb": {"joint_8": 1.0}}, "unknown joint"),
        ({"ft_force_noise": -0.1}, "ft_force_noise"),
        ({"obstacle_stiffness": float("inf")}, "obstacle_stiffness"),
        ({"physics_substeps": 0}, "physics_substeps"),
        ({"model_error": "yes"}, "model_error"),
    ],
)
def test_bad_parameters_are_refused_with_a_clear_message(changes, message):
    with pytest.raises(VdcError, match=message):
        PlantParameters.from_dict(changes)


def test_unknown_key_in_a_parameter_dict_is_refused():
    with pytest.raises(VdcError, match="unknown plant parameter"):
        PlantParameters.from_dict({"joint_stifness": [16e3] * 7})


def test_a_single_joint_can_be_set_by_name():
    params = PlantParameters.from_dict({"link_viscous": {"joint_7": 0.25}})
    assert params.link_viscous[6] == 0.25
    assert params.link_viscous[0] == PlantParameters().link_viscous[0]


def test_default_parameter_file_matches_the_documented_defaults():
    data = json.loads(DEFAULT_PARAMETERS_PATH.read_text())
    assert data == PlantParameters().to_dict()
    assert load_default_plant_parameters().to_dict() == PlantParameters.from_dict(data).to_dict()


def test_plant_description_names_every_parameter_and_the_stiffest_mode():
    text = describe_plant()
    for name in PlantParameters().to_dict():
        assert name in text
    assert "rad/s" in text and "model error" in text


def test_bad_step_input_raises_and_leaves_the_plant_unchanged():
    plant = Gen3Plant()
    twin = Gen3Plant()
    tau = plant.gravity_torque()
    plant.step(tau)
    twin.step(tau)
    qpos, qvel, t = plant.data.qpos.copy(), plant.data.qvel.copy(), plant.time
    bad_inputs = [
        dict(tau_motor=np.full(7, np.nan)),
        dict(tau_motor=np.zeros(6)),
        dict(tau_motor=tau, human_wrench=[0, 0, np.inf, 0, 0, 0]),
        dict(tau_motor=["a"] * 7),
    ]
    for bad in bad_inputs:
        with pytest.raises(VdcError):
            plant.step(**bad)
    np.testing.assert_array_equal(plant.data.qpos, qpos)
    np.testing.assert_array_equal(plant.data.qvel, qvel)
    assert plant.time == t
    # ... and the next good tick is the one a plant that never saw them takes.
    a, b = plant.step(tau, np.ones(6)), twin.step(tau, np.ones(6))
    for name in ("q", "phi", "tau_t", "ft_wrench", "tool_position"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_bad_obstacle_settings_are_refused_and_leave_the_obstacle_unchanged():
    plant = nominal_plant()
    before = plant.obstacle
    for bad in (dict(stiffness=-1.0), dict(height=float("nan")), dict(enabled=1)):
        with pytest.raises(VdcError):
            plant.set_obstacle(**bad)
    assert plant.obstacle == before


# -- measurements ------------------------------------------------------------


def test_measurements_are_immutable_snapshots_and_measure_repeats_the_last_sample():
    plant = Gen3Plant()
    tau = plant.gravity_torque()
    first = plant.step(tau, np.array([5.0, 0, 0, 0, 0, 0]))
    saved = {f.name: np.copy(getattr(first, f.name)) for f in dataclasses.fields(first)}
    again = plant.measure()
    for name in ("q", "tau_t", "ft_wrench", "ft_flange", "tool_velocity"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name))
    for _ in range(20):
        plant.step(tau + 1.0)
    for name, value in saved.items():
        np.testing.assert_array_equal(getattr(first, name), value)
    with pytest.raises(ValueError):
        first.q[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.t = 0.0


def test_reset_restarts_time_and_reproduces_the_same_noisy_run():
    plant = Gen3Plant()
    tau = plant.gravity_torque()
    run = [plant.step(tau + 0.5) for _ in range(30)]
    plant.reset(GEN3_HOME)
    assert plant.time == 0.0
    rerun = [plant.step(tau + 0.5) for _ in range(30)]
    for a, b in zip(run, rerun):
        np.testing.assert_array_equal(a.tau_t, b.tau_t)
        np.testing.assert_array_equal(a.ft_flange, b.ft_flange)
        assert a.t == b.t
