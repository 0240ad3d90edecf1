"""The plant's sensors against independent references (MuJoCo's spring force, pinocchio's frames)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.plant import (
    Gen3Plant,
    PlantParameters,
)
from controller.model import nominal_arm_model
from controller.gen3 import GEN3_HOME, TOOL_POINT_OFFSET

from .support import (
    QUIET,
    hold_torque,
    nominal_plant,
    tool_jacobian,
)


def test_joint_torque_sensor_reads_the_mujoco_spring_torque():
    plant = nominal_plant(QUIET)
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
        meas.tau_t, plant.params.joints.joint_stiffness * (meas.phi - meas.q), atol=1e-9
    )
    assert np.abs(meas.tau_t).max() > 1.0  # a real load, not zeros


def test_joint_torque_sensor_noise_has_the_configured_spread():
    plant = Gen3Plant(PlantParameters.from_dict({"torque_sensors": {"noise": 0.2},
                                                   "simulation": {"ideal_sensors": True}}))
    meas = plant.reset()
    gravity = plant.gravity_torque()
    errors = []
    for _ in range(1000):
        meas = plant.step(gravity)
        errors.append(meas.tau_t - meas.tau_t_true)
    errors = np.array(errors)
    assert np.all(np.abs(errors.std(axis=0) / 0.2 - 1.0) < 0.1)
    assert np.all(np.abs(errors.mean(axis=0)) < 4 * 0.2 / np.sqrt(1000))


def test_human_wrench_at_the_tool_point_is_ground_truth_and_read_by_the_ft_sensor():
    params = PlantParameters.from_dict({"model_error": {"enabled": False},
                                        "ft_sensor": {"force_noise": 0.1, "torque_noise": 0.005},
                                        "simulation": {"ideal_sensors": True}})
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
