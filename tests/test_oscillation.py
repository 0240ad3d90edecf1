"""The band-energy detector (controller/oscillation.py) on synthetic signals, against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from controller.errors import InvalidParameter
from controller.oscillation import OscillationWatch, OscillationWatchParameters

DT = 1e-3


def feed(watch, velocity, force=None, saturated=None):
    """Feed (n, 3) rows (and per-tick torque saturation flags); the tick index of the
    first firing (None: never) and the RMS trace."""
    force = np.zeros_like(velocity) if force is None else force
    saturated = np.zeros(len(velocity), bool) if saturated is None else saturated
    fired, rms = None, np.empty(len(velocity))
    for k, (v, f, s) in enumerate(zip(velocity, force, saturated)):
        if (watch.update(np.ascontiguousarray(v), np.ascontiguousarray(f), bool(s))
                and fired is None):
            fired = k
        rms[k] = watch.rms
    return fired, rms


def sine(freq, amplitude, seconds, axis=2):
    t = np.arange(int(round(seconds / DT))) * DT
    x = np.zeros((len(t), 3))
    x[:, axis] = amplitude * np.sin(2 * np.pi * freq * t)
    return x


def test_the_band_rms_is_scipys_causal_band_pass_averaged_over_the_window():
    rng = np.random.default_rng(0)
    v = rng.normal(0.0, 0.02, (3000, 3))
    params = OscillationWatchParameters()
    _, rms = feed(OscillationWatch(params), v)
    sos = signal.butter(params.order, params.band_hz, btype="bandpass", fs=1 / DT, output="sos")
    y = signal.sosfilt(sos, v, axis=0)
    a = 1 - np.exp(-DT / params.window_s)
    energy = signal.lfilter([a], [1, -(1 - a)], (y ** 2).sum(axis=1))
    np.testing.assert_allclose(rms, np.sqrt(energy), rtol=1e-9, atol=1e-12)


def test_a_sustained_40_hz_oscillation_fires_once_after_the_sustain_time():
    watch = OscillationWatch()
    fired, _ = feed(watch, sine(40.0, 0.03 / np.sqrt(0.5), 1.0))  # 30 mm/s RMS
    # The average needs a few window constants to pass 10 mm/s, then 0.4 s must pass.
    assert fired is not None and 400 <= fired <= 550
    assert watch.fired and watch.peak_ratio == pytest.approx(3.0, rel=0.05)


def test_below_the_threshold_or_outside_the_band_it_never_fires():
    for freq, rms in ((40.0, 0.008), (3.0, 0.3), (200.0, 0.3)):
        watch = OscillationWatch()
        fired, _ = feed(watch, sine(freq, rms * np.sqrt(2), 2.0))
        assert fired is None, (freq, rms)


def test_an_impact_that_rings_for_less_than_the_sustain_time_does_not_fire():
    t = np.arange(1000) * DT
    v = np.zeros((1000, 3))
    # Rings out with a 20 ms time constant; peaks near 1.7x the threshold.
    v[:, 0] = 0.08 * np.exp(-t / 0.02) * np.sin(2 * np.pi * 35 * t)
    fired, rms = feed(OscillationWatch(OscillationWatchParameters(sustain_s=0.1)), v)
    assert rms.max() > 0.015 and fired is None


def bursts(on_s, off_s, seconds, rms=0.03):
    """40 Hz at ``rms`` [m/s] switched on for ``on_s``, off for ``off_s``, repeated."""
    v = sine(40.0, rms * np.sqrt(2), seconds)
    t = np.arange(len(v)) * DT
    v[(t % (on_s + off_s)) >= on_s] = 0.0
    return v


def test_an_intermittent_oscillation_broken_by_short_dips_accumulates_and_fires():
    v = bursts(0.15, 0.15, 3.0)
    fired, rms = feed(OscillationWatch(), v)
    assert fired is not None and fired < 1500
    assert rms.min() < 0.01 * 0.5  # it does dip well below the threshold between bursts
    unbroken = OscillationWatchParameters(leak=1e3)  # the count restarts at every dip
    assert feed(OscillationWatch(unbroken), v)[0] is None


def test_a_slow_ring_down_above_the_threshold_for_longer_than_the_sustain_does_not_fire():
    t = np.arange(2000) * DT
    v = np.zeros((2000, 3))
    v[:, 2] = 0.1 * np.sqrt(2) * np.exp(-t / 0.3) * np.sin(2 * np.pi * 40 * t)  # 100 mm/s RMS
    fired, rms = feed(OscillationWatch(), v)
    assert np.sum(rms > 0.01) > 600 and fired is None  # above for > 0.6 s, falling
    assert feed(OscillationWatch(OscillationWatchParameters(ringdown_share=0.0)), v)[0] is not None


def test_an_oscillation_the_applied_force_drives_does_not_fire():
    v = sine(40.0, 0.05, 1.0)
    force = sine(40.0, 5.0, 1.0)  # a user shaking the tool at 40 Hz
    assert feed(OscillationWatch(), v, force)[0] is None
    assert feed(OscillationWatch(), v)[0] is not None


def test_an_oscillation_that_takes_a_torque_to_its_limit_fires_before_its_sustain_ring_down_or_not():
    t = np.arange(1000) * DT
    v = np.zeros((1000, 3))
    v[:, 2] = 0.1 * np.sqrt(2) * np.exp(-t / 0.3) * np.sin(2 * np.pi * 40 * t)  # a falling burst
    k = np.arange(1000)
    saturated = (k >= 100) & (k < 200) & (k % 2 == 0)  # every other tick of 0.1-0.2 s: 50 ticks
    watch = OscillationWatch()
    fired, _ = feed(watch, v, saturated=saturated)
    assert fired is not None and 150 <= fired < 200 and watch.cause == "saturation"
    assert feed(OscillationWatch(), v)[0] is None  # the same burst, unsaturated: a ring-down
    off = OscillationWatchParameters(saturation_s=0.0)
    assert feed(OscillationWatch(off), v, saturated=saturated)[0] is None


def test_a_saturated_torque_without_an_oscillation_in_the_band_does_not_fire():
    v = sine(40.0, 0.008 * np.sqrt(2), 2.0)  # 8 mm/s: below the threshold
    assert feed(OscillationWatch(), v, saturated=np.ones(len(v), bool))[0] is None


def test_the_saturated_ticks_count_within_one_oscillating_episode_only():
    # Bursts of 40 ms above the threshold, 20 saturated ticks in each, apart by 0.4 s
    # of quiet: the count starts again with each burst.
    v = bursts(0.04, 0.4, 3.0, rms=0.05)
    saturated = np.zeros(len(v), bool)
    on = np.flatnonzero(np.any(v != 0.0, axis=1))
    saturated[on[(on % 440) >= 20]] = True
    assert feed(OscillationWatch(), v, saturated=saturated)[0] is None


def test_rearm_lets_it_fire_again_and_reset_forgets_the_signal():
    watch = OscillationWatch()
    v = sine(40.0, 0.05, 0.7)
    assert feed(watch, v)[0] is not None
    watch.rearm()
    fired, _ = feed(watch, v)
    assert fired == 399 and watch.fired  # filters kept: it fires exactly 0.4 s later
    watch.reset()
    assert watch.rms == 0.0 and watch.peak_ratio == 0.0 and watch.fired_at is None


@pytest.mark.parametrize("bad", [dict(band_hz=(80.0, 20.0)), dict(band_hz=(20.0, 600.0)),
                                 dict(band_hz="wide"), dict(order=0), dict(window_s=0.0),
                                 dict(velocity_threshold=float("nan")), dict(sustain_s=0.0),
                                 dict(input_threshold=-1.0), dict(leak=-1.0),
                                 dict(ringdown_share=1.5), dict(saturation_s=-0.01)])
def test_bad_settings_are_refused_with_their_name(bad):
    with pytest.raises(InvalidParameter):
        OscillationWatchParameters(**bad)
