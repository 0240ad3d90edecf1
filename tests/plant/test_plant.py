"""Gen3Plant through the equations of motion: eq. 6 deflection and eq. 8 friction (pinocchio RNEA), holding, bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from app.plant import (
    Gen3Plant,
    PlantParameters,
)
from controller.errors import VdcError
from controller.model import build_arm_model, nominal_arm_model
from controller.gen3 import rigid_gen3_urdf

from .support import (
    LEGACY,
    NO_COULOMB,
    NO_MODEL_ERROR,
    QUIET,
    hold_torque,
    merged,
    plant_parameters,
    tool_jacobian,
)


def test_static_deflection_under_a_known_wrench_equals_load_over_stiffness():
    # No Coulomb friction (it would leave a stiction band of f_c / k_f) and a
    # heavy link damping so that the springs settle quickly.
    # Ideal encoders, eq. 8 friction, but the true k_f off the nominal one.
    params = plant_parameters(LEGACY, NO_COULOMB, QUIET, {
        "model_error": {"enabled": True, "seed": 3, "stiffness_error": 0.1},
        "friction": {"link_viscous": [40.0] * 7}})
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
    np.testing.assert_allclose(deflection, load / plant.joint_stiffness, rtol=0, atol=1e-8)
    assert np.all(np.abs(plant.joint_stiffness / params.joints.joint_stiffness - 1.0) > 1e-3)
    # The load is far from trivial: ~0.6 mrad of spring deflection, and the
    # wrench changes it by more than the 1e-8 rad tolerance on every joint.
    assert np.abs(deflection).max() > 5e-4
    unloaded = pin.computeGeneralizedGravity(truth.model, data, q) / plant.joint_stiffness
    assert np.all(np.abs(deflection - unloaded) > 1e-6)


#: The default (richer) friction with ideal encoders and the nominal k_f.
_DEFAULT_FRICTION = PlantParameters().friction
RICH_FRICTION = merged(LEGACY, {"friction": {
    "link_stribeck": _DEFAULT_FRICTION.link_stribeck.tolist(),
    "motor_stribeck": _DEFAULT_FRICTION.motor_stribeck.tolist(),
    "link_load_friction": _DEFAULT_FRICTION.link_load_friction,
    "motor_load_friction": _DEFAULT_FRICTION.motor_load_friction}})


#: The default friction's ripple and robot-to-robot spread on top, robot 2.
SPREAD_FRICTION = merged(RICH_FRICTION, {
    "friction": {"link_ripple": _DEFAULT_FRICTION.link_ripple,
                 "motor_ripple": _DEFAULT_FRICTION.motor_ripple},
    "model_error": {"enabled": True, "seed": 2, "friction_spread": 0.3}})


def _coulomb_level(true, side, x, v, tau_t):
    """f_c (1 + r sin(n x + p)) + f_st exp(-(v / v_st)^2) + mu |tau_t| (the
    plant's documented friction, with this robot's coefficients ``true``)."""
    ripple = 1.0 + true.ripple[side] * np.sin(true.ripple_cycles[side] * x
                                              + true.ripple_phase[side])
    return (true.coulomb[side] * ripple
            + true.stribeck[side] * np.exp(-((v / true.stribeck_velocity) ** 2))
            + true.load[side] * np.abs(tau_t))


@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("friction, speed", [(LEGACY, 0.4), (RICH_FRICTION, 0.4),
                                             (RICH_FRICTION, 0.06), (SPREAD_FRICTION, 0.4)])
def test_friction_follows_its_model_on_both_sides_of_every_joint(direction, friction, speed):
    """All joints are driven at a held speed (motor PD on a ramp).

    Link side: resisting torque = tau_t - RNEA(q, dq, ddq) (pinocchio);
    motor side: tau_motor - tau_t - I_m ddphi; both averaged over 0.3 s
    of steady motion and compared with f_v dq + f_c sign(dq) (eq. 8, legacy),
    or with the Stribeck and load terms added (default friction): at 0.06 rad/s
    the Stribeck excess is exp(-1.44) = 24 % of f_st, at 0.4 rad/s nothing;
    with the ripple and one robot's spread (``Gen3Plant.true_friction``), the
    ripple at each sample's link angle.
    """
    params = plant_parameters(NO_MODEL_ERROR, friction, QUIET)
    plant = Gen3Plant(params)
    # The robot's own inertia when it has a model error (the link side's
    # residual must hold its friction only).
    arm = (build_arm_model(rigid_gen3_urdf(dict(plant.perturbation), keep_geometry=False))
           if plant.perturbation else nominal_arm_model())
    data = arm.model.createData()
    signs = direction * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    t_ramp, dt = 0.1, plant.dt
    meas = plant.reset()
    phi0 = meas.phi.copy()
    samples, applied = [meas], []  # applied[k]: tau_motor from samples[k] on
    reported = [plant.link_friction_torque()]  # what the plant says resisted, per sample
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
        reported.append(plant.link_friction_torque())
    link, motor, expected_link, expected_motor = [], [], [], []
    window = range(len(samples) - 300, len(samples) - 1)
    for k in window:
        prev, now, nxt = samples[k - 1], samples[k], samples[k + 1]
        ddq = (nxt.dq - prev.dq) / (2 * dt)
        ddphi = (nxt.dphi - prev.dphi) / (2 * dt)
        link.append(now.tau_t - pin.rnea(arm.model, data, now.q, now.dq, ddq))
        motor.append(applied[k] - now.tau_t - params.joints.rotor_inertia * ddphi)
        # The friction of this tick was set from the state at its start.
        true = plant.true_friction
        level_q = _coulomb_level(true, 0, prev.q, prev.dq, prev.tau_t_true)
        level_phi = _coulomb_level(true, 1, prev.phi, prev.dphi, prev.tau_t_true)
        expected_link.append(true.viscous[0] * now.dq + level_q * np.sign(now.dq))
        expected_motor.append(true.viscous[1] * now.dphi + level_phi * np.sign(now.dphi))
        assert np.all(np.sign(now.dq) == signs)
    link, expected_link = np.mean(link, axis=0), np.mean(expected_link, axis=0)
    motor, expected_motor = np.mean(motor, axis=0), np.mean(expected_motor, axis=0)
    np.testing.assert_allclose(link, expected_link, rtol=0.05)
    np.testing.assert_allclose(motor, expected_motor, rtol=0.05)
    # The ground truth the plant reports (MuJoCo's damping and frictionloss
    # forces) is the friction the link dynamics (pinocchio) show.
    np.testing.assert_allclose(np.mean([reported[k] for k in window], axis=0), link, rtol=0.05)


def test_arm_holds_its_pose_on_the_spring_preload_under_gravity_torques():
    # Without Coulomb friction nothing but the spring pre-load holds the arm
    # (a pre-load from the nominal model would sag ~25 um with model error).
    # Constant torques have no position feedback, so this equilibrium is only
    # marginally stable without stiction: 5 s here, 60 s below with friction.
    plant = Gen3Plant(plant_parameters(LEGACY, {"model_error": {"enabled": True}}, NO_COULOMB))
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


def test_link_friction_reports_the_joints_it_holds_at_rest_and_not_one_that_slides():
    plant = Gen3Plant(plant_parameters(RICH_FRICTION, NO_MODEL_ERROR, QUIET))
    plant.reset()
    tau = plant.gravity_torque()
    for _ in range(200):
        plant.step(tau)
    held_at_rest = plant.link_friction_sticking()
    # 4 N m more on motor 7 than its friction (0.6 link + 0.8 motor + Stribeck) can hold.
    push = tau.copy()
    push[6] += 4.0
    for _ in range(100):
        meas = plant.step(push)
    held = plant.link_friction_sticking()
    assert held_at_rest.all()
    assert abs(meas.dq[6]) > 0.05 and not held[6]
    assert held[:6].sum() >= 4  # the rest of the arm barely feels it
