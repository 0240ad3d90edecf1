"""Push profiles: each shape's waveform against its definition, and bad inputs refused."""

from __future__ import annotations

import numpy as np
import pytest

from app.push import PUSH_AXES, PushProfile
from controller.errors import InvalidParameter

DT = 1e-3


def ticks(p: PushProfile) -> np.ndarray:
    return np.arange(int(round(p.duration / DT))) * DT


def test_a_step_holds_its_amplitude_for_its_duration_on_its_axis_only():
    p = PushProfile("fz", "step", 10.0, 2.0)
    np.testing.assert_array_equal(p.samples(), np.full(2000, 10.0))
    np.testing.assert_array_equal(p(0.5), [0, 0, 10.0, 0, 0, 0])
    assert not p(2.0).any() and not p(-0.001).any()  # off outside [0, T)


def test_a_ramp_rises_linearly_to_its_amplitude_and_a_pulse_is_on_for_its_width():
    ramp = PushProfile("fx", "ramp", -4.0, 1.0)
    np.testing.assert_allclose(ramp.samples(), -4.0 * ticks(ramp) / 1.0)
    pulse = PushProfile("ny", "pulse", 0.5, 1.0, pulse_width=0.25)
    t = ticks(pulse)
    np.testing.assert_array_equal(pulse.samples(), np.where(t < 0.25, 0.5, 0.0))
    assert pulse(0.1)[4] == 0.5 and pulse.unit == "N m"


def test_a_chirp_is_the_linear_sweep_of_its_band_repeated_every_period():
    p = PushProfile("fz", "chirp", 3.0, 4.0, f_min=0.5, f_max=8.0, periods=4)
    t = ticks(p)
    tau = np.mod(t, 1.0)
    # sin of the phase 2 pi (f0 tau + (f1 - f0) tau^2 / (2 T_p)): instantaneous f0 -> f1.
    expected = 3.0 * np.sin(2 * np.pi * (0.5 * tau + 7.5 * tau**2 / 2.0))
    np.testing.assert_allclose(p.samples(), expected, atol=1e-9)
    np.testing.assert_allclose(p.samples()[:1000], p.samples()[1000:2000])


def test_a_multisine_has_equal_lines_only_in_its_band_and_its_peak_is_the_amplitude():
    p = PushProfile("fy", "multisine", 6.0, 8.0, f_min=0.5, f_max=5.0, periods=4)
    x = p.samples()
    assert np.max(np.abs(x)) == pytest.approx(6.0, rel=1e-9)
    one = x[:2000]
    np.testing.assert_allclose(x[2000:4000], one, atol=1e-9)  # periodic
    spectrum = np.abs(np.fft.rfft(one)) / len(one) * 2
    freq = np.fft.rfftfreq(len(one), DT)
    band = (freq >= 0.5 - 1e-9) & (freq <= 5.0 + 1e-9)
    np.testing.assert_array_equal(freq[band], p.lines / p.period)
    np.testing.assert_allclose(spectrum[band], spectrum[band][0], rtol=1e-6)
    assert spectrum[~band].max() < 1e-9 * spectrum[band].max()
    negative = PushProfile("fy", "multisine", -6.0, 8.0, f_min=0.5, f_max=5.0)
    np.testing.assert_allclose(negative.samples(), -x, atol=1e-9)


def test_a_profile_is_the_wrench_function_simulation_run_takes():
    from app.simulation import Simulation, ideal_config

    sim = Simulation(ideal_config(torque_tare_s=0.0))
    p = PushProfile("fz", "step", 5.0, 0.05)
    sim.run(0.03, wrench=p)
    np.testing.assert_array_equal(sim.human, [0, 0, 5.0, 0, 0, 0])
    assert sim.meas.f_ext_true[2] == pytest.approx(5.0, abs=1e-6)


@pytest.mark.parametrize("kwargs, words", [
    (dict(axis="fw"), "push axis must be one of 'fx', 'fy', 'fz', 'nx', 'ny', 'nz'"),
    (dict(shape="square"), "push shape must be one of 'step', 'ramp', 'pulse', 'chirp', 'multisine'"),
    (dict(amplitude=0.0), "must be non-zero"),
    (dict(amplitude=150.0), "push amplitude [N] on fz must be within [-100, 100]"),
    (dict(axis="nx", amplitude=20.0), "push amplitude [N m] on nx must be within [-10, 10]"),
    (dict(amplitude=float("nan")), "must be finite"),
    (dict(amplitude="10"), "must be a number"),
    (dict(duration=0.0), "push duration [s] must be within [0.01, 60]"),
    (dict(duration=1.0005), "whole number of milliseconds"),
    (dict(shape="pulse", pulse_width=3.0), "pulse width [s] must be within (0, 2]"),
    (dict(shape="chirp", f_min=5.0, f_max=2.0), "f_max [Hz] must be above f_min = 5 Hz"),
    (dict(shape="chirp", f_max=80.0), "f_max [Hz] must be within (0, 50]"),
    (dict(shape="chirp", periods=2), "periods (chirp, multisine) must be within [3, 100]"),
    (dict(shape="chirp", duration=1.0, periods=3), "whole number of milliseconds"),
    (dict(shape="multisine", f_min=1.0, f_max=1.5), "needs at least 2 lines"),
])
def test_bad_push_parameters_are_refused_with_a_message_naming_the_valid_range(kwargs, words):
    values = dict(axis="fz", shape="step", amplitude=10.0, duration=2.0) | kwargs
    with pytest.raises(InvalidParameter) as err:
        PushProfile(**values)
    assert words in str(err.value)


def test_every_axis_pushes_its_own_component():
    for i, axis in enumerate(PUSH_AXES):
        w = PushProfile(axis, "step", 1.0, 1.0)(0.0)
        np.testing.assert_array_equal(w, np.eye(6)[i])
