"""The deflection term of the stiffness adaptation (controller.stiffness_adaptation)."""

import numpy as np
import pytest

from app.plant import CONTROL_PERIOD
from app.plant.parameters import PlantParameters
from controller.hierarchical import VdcGains
from controller.robot import ROBOTS
from controller.stiffness_adaptation import (
    DEFLECTION_F,
    N_ROWS,
    TORQUE_F,
    deflection_signal,
    low_pass_gain,
    sensor_error_bound,
)


def test_outside_its_dead_zone_the_signal_always_has_the_sign_of_the_stiffness_error():
    rng = np.random.default_rng(0)
    width = 0.4
    moved = 0
    for _ in range(20000):
        k_true = rng.uniform(5e3, 2e4)
        k = k_true * rng.uniform(0.5, 1.5)
        delta = rng.normal(scale=2e-3) * rng.choice([1e-3, 0.1, 1.0])
        error = rng.uniform(-width, width)  # bias, drift, noise, quantisation: |error| <= D
        filt = np.zeros((N_ROWS, 1))
        s = deflection_signal(filt, 0, k_true * delta + error, delta, k, 0.5, width)
        assert s * (k_true - k) >= 0.0
        moved += s != 0.0
    assert moved > 5000  # the dead zone does not simply block everything


def test_a_joint_whose_torque_error_stays_inside_the_dead_zone_gives_no_signal():
    filt = np.zeros((N_ROWS, 1))
    # 10 % off the stiffness, 2 N m of load: 0.2 N m of error plus a 0.15 N m bias.
    k_true, delta = 16000.0, 2.0 / 16000.0
    for _ in range(100):
        assert deflection_signal(filt, 0, k_true * delta + 0.15, delta, 0.9 * k_true, 0.1,
                                 0.4) == 0.0


def test_both_channels_start_at_the_first_sample_and_follow_one_first_order_low_pass():
    dt, cutoff = 1e-3, 3.0
    alpha = low_pass_gain(cutoff, dt)
    filt = np.zeros((N_ROWS, 1))
    deflection_signal(filt, 0, 1.0, 1e-4, 1e4, alpha, 0.0)
    assert filt[TORQUE_F, 0] == 1.0 and filt[DEFLECTION_F, 0] == 1e-4
    for _ in range(100):  # a step to 3 N m and 3e-4 rad
        deflection_signal(filt, 0, 3.0, 3e-4, 1e4, alpha, 0.0)
    expected = 1.0 + 2.0 * (1.0 - np.exp(-2.0 * np.pi * cutoff * 100 * dt))
    np.testing.assert_allclose(filt[TORQUE_F, 0], expected, rtol=1e-12)
    np.testing.assert_allclose(filt[DEFLECTION_F, 0], 1e-4 * expected, rtol=1e-12)
    # The same filter on both: the static relation tau = k delta survives it.
    assert abs(filt[TORQUE_F, 0] - 1e4 * filt[DEFLECTION_F, 0]) < 1e-12


def test_white_noise_through_the_filter_has_the_std_the_sensor_bound_assumes():
    dt, cutoff, noise = 1e-3, 3.0, 0.05
    alpha = low_pass_gain(cutoff, dt)
    rng = np.random.default_rng(1)
    filt = np.zeros((N_ROWS, 1))
    out = np.empty(200_000)
    for i, w in enumerate(noise * rng.standard_normal(out.size)):
        deflection_signal(filt, 0, w, 0.0, 1.0, alpha, 0.0)
        out[i] = filt[TORQUE_F, 0]
    measured = out[5000:].std()
    # Only the noise term: no bias, drift, quantisation.
    bound = sensor_error_bound(np.zeros(1), 0.0, 0.0, noise, np.zeros(1), 0.0, 0.0, cutoff, dt,
                               noise_sigmas=1.0)[0]
    assert measured == pytest.approx(bound, rel=0.05)


@pytest.mark.parametrize("robot", ROBOTS)
def test_each_robots_default_dead_zone_bounds_what_its_simulated_sensors_get_wrong(robot):
    # The stiffness adaptation moves only toward the truth while D >= |b'|
    # (module docstring of controller.stiffness_adaptation): the committed D
    # must cover the plant's sensor settings at the stiffest true k_f.
    plant = PlantParameters.for_robot(robot)
    gains = VdcGains.for_robot(robot)
    ts, enc = plant.torque_sensors, plant.encoders
    stiffest = np.asarray(plant.joints.joint_stiffness) * (1.0 + plant.model_error.stiffness_error)
    bound = sensor_error_bound(stiffest, ts.bias, ts.drift, ts.noise, ts.resolution,
                               enc.link_resolution, enc.motor_resolution,
                               gains.filters.kf_deflection_cutoff_hz, CONTROL_PERIOD)
    dead_zone = np.asarray(gains.adaptation.kf_dead_zone)
    print(f"\n{robot}: D {dead_zone}, sensors' bound {np.round(bound, 3)}")
    assert np.all(dead_zone >= bound)
    assert np.all(dead_zone <= 1.5 * bound)  # and not so wide that it blinds the adaptation
