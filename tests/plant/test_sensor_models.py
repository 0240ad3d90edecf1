"""Realistic sensing: each model's documented effect on a known signal, and the ideal switch.

The sensor kernel is fed synthetic samples whose true values are known in
closed form (a ramp, a constant acceleration); the plant-level tests compare
against the old code's readings and against the true gripper's load.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from app.plant import Gen3Plant, PlantParameters
from app.plant.sensor_models import RealisticSensors
from app.plant.sensors import BUFFER_SIZE, SLICES
from controller.model import GRAVITY_UP, RigidBodyParameters, build_arm_model, nominal_arm_model
from controller.gen3 import TOOL_POINT_OFFSET, rigid_gen3_urdf

from .support import LEGACY, plant_parameters

DT = 1e-3
LEGACY_READINGS = json.loads((Path(__file__).parent / "data" / "legacy_readings.json").read_text())


def quiet(changes=None) -> PlantParameters:
    """Realistic sensors with no white noise, bias or drift unless ``changes`` (nested) ask for it."""
    base = {"torque_sensors": {"noise": 0.0, "bias": 0.0, "drift": 0.0},
            "ft_sensor": {"force_noise": 0.0, "torque_noise": 0.0, "force_bias": 0.0,
                          "torque_bias": 0.0}}
    return plant_parameters(base, changes or {})


def run_kernel(params, samples, gripper=None):
    """Feed ``samples`` (dicts of buffer fields) through RealisticSensors; the outputs."""
    grip = gripper or nominal_arm_model().obj
    sensors = RealisticSensors(params, grip, nominal_arm_model().obj, DT)
    out = []
    for k, sample in enumerate(samples):
        buf = np.zeros(BUFFER_SIZE)
        buf[SLICES["tool_rotation"]] = np.eye(3).ravel()
        for name, value in sample.items():
            buf[SLICES[name]] = value
        sensors.read(buf, k, advance=True)
        out.append(buf)
    return np.array(out), sensors


def field(out, name):
    return out[:, SLICES[name]]


# -- the ideal switch ------------------------------------------------------------


def test_ideal_sensors_and_legacy_physics_reproduce_the_old_plants_readings_to_rounding_error():
    # Not bit for bit: MuJoCo and numpy pick different SIMD paths on different
    # x86-64 CPUs, so the stored readings (made on one machine) come back a few
    # ulp off elsewhere: 3e-15 rad in q after 300 ticks, amplified to ~1e-11 N m
    # in tau_t by the joint stiffness (k (phi - q) of two nearly equal angles).
    # Each field must match to 1e-12 relative plus 1e-11 of the field's own scale
    # (its largest |value|, at least one unit): 20x above that rounding, yet a
    # real change breaks it by orders of magnitude: every joint stiffness off by
    # one part in a million moves tau_t by 1e-5 N m (checked below), realistic
    # sensing moves q by 3e-6 rad.
    def mismatches(meas, stored):
        """The fields of ``meas`` that differ from ``stored`` beyond rounding error."""
        bad = []
        for name, expected in stored.items():
            actual = np.ravel(np.asarray(getattr(meas, name), float))
            expected = np.ravel(np.asarray(expected, float))
            scale = max(1.0, float(np.abs(expected).max()))
            if actual.shape != expected.shape or not np.allclose(
                    actual, expected, rtol=1e-12, atol=1e-11 * scale):
                bad.append(name)
        return bad

    free_run = {f: v for f, v in LEGACY_READINGS.items() if f.startswith("plant_")}
    free_run = {f.removeprefix("plant_"): v for f, v in free_run.items()}

    def run(changes=None):
        plant = Gen3Plant(plant_parameters(LEGACY, changes or {}))
        rng = np.random.default_rng(3)
        for _ in range(300):
            meas = plant.step(tau + rng.normal(0, 1, 7), rng.normal(0, 5, 6))
        return meas

    tau = Gen3Plant(plant_parameters(LEGACY)).gravity_torque()
    meas = run()
    assert {f.name for f in dataclasses.fields(meas)} == set(free_run)
    assert mismatches(meas, free_run) == []
    press = Gen3Plant(plant_parameters(LEGACY, {"obstacle": {"enabled": True, "height": 0.3}}))
    for _ in range(100):
        meas = press.step(tau)
    stored_press = {"contact_wrench": LEGACY_READINGS["contact"], "ft_wrench": LEGACY_READINGS["ftc"]}
    assert mismatches(meas, stored_press) == []
    # The tolerance still bites: a one-in-a-million stiffness error fails it ...
    assert "tau_t" in mismatches(run({"model_error": {"enabled": True, "stiffness_error": 1e-6}}),
                                 free_run)
    # ... and the realistic default reads something else on the same run.
    assert {"q", "tau_t"} <= set(mismatches(run({"simulation": {"ideal_sensors": False}}), free_run))


# -- encoders ----------------------------------------------------------------------


def test_encoders_quantise_positions_and_differentiate_them_through_a_first_order_filter():
    res, cutoff, v = 1e-4, 50.0, 0.317  # a coarse encoder makes the steps visible
    params = quiet({"encoders": {"link_resolution": res, "motor_resolution": res / 4,
                                 "velocity_cutoff_hz": cutoff}})
    n = 400
    q0 = 0.123456
    samples = [dict(q=np.full(7, q0 + v * max(k - 100, 0) * DT),
                    phi=np.full(7, q0 + v * max(k - 100, 0) * DT)) for k in range(n)]
    out, _ = run_kernel(params, samples)
    q, dq = field(out, "q")[:, 0], field(out, "dq")[:, 0]
    true_q = np.array([s["q"][0] for s in samples])
    # Positions: multiples of the step, within half a step of the truth.
    np.testing.assert_allclose(q / res, np.round(q / res), atol=1e-9)
    assert np.abs(q - true_q).max() <= res / 2 + 1e-12
    assert np.abs(field(out, "phi")[:, 0] - true_q).max() <= res / 8 + 1e-12
    # Velocity: zero at rest, then the step response of 1 / (1 + s / w_c) of
    # the differenced ramp (time constant 1 / (2 pi 50) = 3.2 ms).
    np.testing.assert_array_equal(dq[:100], 0.0)
    tau = 1.0 / (2 * np.pi * cutoff)
    k63 = 100 + int(np.argmax(dq[100:] >= (1 - np.exp(-1)) * v))
    assert abs((k63 - 100) * DT - tau) < 2e-3
    assert abs(np.mean(dq[300:]) - v) < 0.01 * v
    # Quantised differences make velocity noise of about res / dt before the filter.
    assert 0 < np.std(dq[300:]) < res / DT


# -- joint torque sensors -----------------------------------------------------------


def test_torque_sensor_reads_true_torque_plus_its_seeded_bias_quantised():
    step = 0.01
    params = quiet({"torque_sensors": {"bias": 0.3, "noise": 0.05, "resolution": [step] * 7},
                    "simulation": {"noise_seed": 5}})
    plant = Gen3Plant(params)
    bias = plant.sensors.torque_bias
    assert np.all(np.abs(bias) <= 0.3) and np.abs(bias).max() > 0.05
    np.testing.assert_array_equal(bias, Gen3Plant(params).sensors.torque_bias)  # seeded
    assert not np.allclose(bias, Gen3Plant(params.with_seed(6)).sensors.torque_bias)
    tau = plant.gravity_torque()
    errors, readings = [], []
    for _ in range(2000):
        meas = plant.step(tau)
        errors.append(meas.tau_t - meas.tau_t_true)
        readings.append(meas.tau_t)
    readings = np.array(readings)
    np.testing.assert_allclose(readings / step, np.round(readings / step), atol=1e-6)
    np.testing.assert_allclose(np.mean(errors, axis=0), bias, atol=4 * 0.05 / np.sqrt(2000) + 1e-3)


def test_torque_sensor_drift_is_a_slow_first_order_process_of_the_stated_spread():
    sigma, t_drift = 0.1, 0.5
    params = quiet({"torque_sensors": {"drift": sigma, "drift_time": t_drift,
                                       "resolution": [0.0] * 7}})
    out, _ = run_kernel(params, [dict() for _ in range(20000)])
    drift = field(out, "tau_t")  # true torque 0, no bias, no noise: the drift
    assert abs(drift.std() / sigma - 1.0) < 0.25
    # Lag correlation exp(-lag / t_drift): 0.82 at 0.1 s, slow against the 1 ms tick.
    d = drift - drift.mean(axis=0)
    lag = 100
    corr = np.sum(d[:-lag] * d[lag:]) / np.sum(d * d)
    assert abs(corr - np.exp(-lag * DT / t_drift)) < 0.1


# -- F/T sensor --------------------------------------------------------------------


def test_ft_sensor_shows_the_grippers_inertial_force_under_a_known_acceleration():
    grip = nominal_arm_model().obj
    a = np.array([2.0, -1.0, 0.5])  # constant tool acceleration, world = flange axes
    params = quiet({"ft_sensor": {"force_resolution": 0.0, "torque_resolution": 0.0,
                                  "cutoff_hz": 100.0}})
    samples = [dict(tool_velocity=np.concatenate([a * k * DT, np.zeros(3)])) for k in range(300)]
    out, _ = run_kernel(params, samples)
    reading = field(out, "ft_flange")[-1]
    # Static load compensated with the true gripper: what is left is -m a at
    # the COM, and its moment c x (-m a) about the flange.
    f = -grip.mass * a
    np.testing.assert_allclose(reading[:3], f, rtol=1e-6)
    np.testing.assert_allclose(reading[3:], np.cross(grip.com, f), rtol=1e-6, atol=1e-12)
    # At {E} the same wrench with the moment moved to the tool point.
    lever = np.array([0.0, 0.0, TOOL_POINT_OFFSET])
    np.testing.assert_allclose(field(out, "ft_wrench")[-1][3:],
                               np.cross(grip.com - lever, f), rtol=1e-6, atol=1e-12)
    # The first-order filter: 100 Hz -> 63 % of the step within 1.6 ms + a tick.
    fx = field(out, "ft_flange")[:, 0]
    assert abs(fx[2] / f[0]) < 0.9 and abs(fx[10] / f[0] - 1) < 0.01


def test_ft_sensor_at_rest_reads_its_bias_plus_the_grippers_mass_error():
    params = quiet({"ft_sensor": {"force_bias": 0.2, "torque_bias": 0.01, "force_resolution": 0.0,
                                  "torque_resolution": 0.0},
                    "model_error": {"seed": 4}})
    plant = Gen3Plant(params)
    true = build_arm_model(rigid_gen3_urdf(dict(plant.perturbation), keep_geometry=False)).obj
    nominal = nominal_arm_model().obj
    assert abs(true.mass / nominal.mass - 1) > 1e-3
    tau = plant.gravity_torque()
    for _ in range(200):
        meas = plant.step(tau)
    rot = meas.tool_rotation
    g = rot.T @ -GRAVITY_UP
    load = np.concatenate([(true.mass - nominal.mass) * g,
                           np.cross(true.com, true.mass * g) - np.cross(nominal.com, nominal.mass * g)])
    expected = plant.sensors.ft_bias + load
    np.testing.assert_allclose(meas.ft_flange, expected, atol=2e-4)
    np.testing.assert_array_equal(meas.f_ext_true, 0.0)
    assert np.abs(meas.ft_flange[:3]).max() > 0.05


def test_the_gripper_load_is_compensated_with_the_nominal_gripper_only():
    # The same kernel with a gripper 10 % heavier than nominal, held still.
    nominal = nominal_arm_model().obj
    heavy = RigidBodyParameters(1.1 * nominal.mass, nominal.com, 1.1 * nominal.inertia_com)
    params = quiet({"ft_sensor": {"force_resolution": 0.0, "torque_resolution": 0.0}})
    out, _ = run_kernel(params, [dict() for _ in range(50)], gripper=heavy)
    # Flange z up (R = I): gravity -9.81 z, so the uncompensated tenth weighs down.
    np.testing.assert_allclose(field(out, "ft_flange")[-1][:3],
                               [0.0, 0.0, -0.1 * nominal.mass * 9.81], atol=1e-9)


def test_ft_sensor_quantises_at_its_resolution():
    params = quiet({"ft_sensor": {"force_resolution": 0.05, "torque_resolution": 0.002,
                                  "cutoff_hz": 499.0}})
    plant = Gen3Plant(params)
    # The filter output is a blend of quantised inputs; at its input, with a
    # cut-off near Nyquist, it takes a few ticks of a constant load to settle
    # on one quantised level.
    tau = plant.gravity_torque()
    for _ in range(100):
        meas = plant.step(tau)
    f = meas.ft_flange
    np.testing.assert_allclose(f[:3] / 0.05, np.round(f[:3] / 0.05), atol=1e-6)
    np.testing.assert_allclose(f[3:] / 0.002, np.round(f[3:] / 0.002), atol=1e-6)


@pytest.mark.parametrize("group, name", [("encoders", "velocity_cutoff_hz"),
                                         ("ft_sensor", "cutoff_hz")])
def test_filter_cutoffs_at_or_beyond_nyquist_are_refused(group, name):
    for cutoff in (500.0, 600.0):
        with pytest.raises(ValueError, match=f"{group}.{name}"):
            PlantParameters.from_dict({group: {name: cutoff}})
