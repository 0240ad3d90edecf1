"""The UR5's contact-growth study (``studies.contact_growth``) changes one thing per case."""

import numpy as np

from app.plant.parameters import PlantParameters
from controller.gains import VdcGains
from studies.contact_growth import CASES, before_rule


def _apply(name):
    _, changes, source, *_ = CASES[name]
    plant, gains = PlantParameters.for_robot("ur5"), VdcGains.for_robot("ur5")
    for change in (before_rule, *changes):
        plant, gains = change(plant, gains)
    return plant, gains, source


def test_a_frozen_adaptation_zeroes_its_rates_and_leaves_the_others_as_described():
    _, described, _ = _apply("described")
    _, frozen, _ = _apply("frozen_motor")
    assert np.all(np.asarray(frozen.adaptation.rho_b) == 0.0)
    assert np.any(np.asarray(described.adaptation.rho_b) > 0.0)
    np.testing.assert_array_equal(frozen.adaptation.rho_a, described.adaptation.rho_a)
    assert frozen.adaptation.rho_link == described.adaptation.rho_link > 0.0
    assert frozen.filters.effective_wrench_cutoff_hz == described.filters.effective_wrench_cutoff_hz


def test_the_exact_sensor_case_removes_the_ft_sensors_noise_quantisation_and_bias_only():
    described, gains, _ = _apply("described")
    exact, exact_gains, source = _apply("exact_ft")
    ft = exact.ft_sensor
    assert source == "sensor" and described.ft_sensor.force_noise > 0.0
    assert (ft.force_noise, ft.torque_noise, ft.force_resolution, ft.torque_resolution,
            ft.force_bias, ft.torque_bias) == (0.0,) * 6
    assert ft.cutoff_hz == described.ft_sensor.cutoff_hz
    np.testing.assert_array_equal(exact_gains.adaptation.rho_b, gains.adaptation.rho_b)


def test_the_wrench_low_pass_case_halves_the_described_cut_off():
    _, described, _ = _apply("described")
    _, halved, _ = _apply("wrench_5hz")
    assert described.filters.effective_wrench_cutoff_hz == 10.0
    assert halved.filters.effective_wrench_cutoff_hz == 5.0


def test_every_case_starts_from_the_ur5_before_its_friction_rule_the_gen3s_rates():
    from controller.gains import AdaptationRates

    _, described, _ = _apply("described")
    np.testing.assert_array_equal(described.adaptation.rho_b, AdaptationRates().rho_b)
    assert np.all(VdcGains.for_robot("ur5").adaptation.rho_b == 0.0)  # the rule, as described
    _, rule, _ = _apply("frozen_motor_seed1")
    assert CASES["frozen_motor_seed1"][3] == 1 and np.all(rule.adaptation.rho_b == 0.0)
