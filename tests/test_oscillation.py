"""The band-energy detector (controller/oscillation.py) on synthetic signals, against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from controller.errors import InvalidParameter
from controller.oscillation import OscillationWatch, OscillationWatchParameters

DT = 1e-3


def feed(watch, velocity, force=None):
    """Feed (n, 3) rows; the tick index of the first firing (None: never) and the RMS trace."""
    force = np.zeros_like(velocity) if force is None else force
    fired, rms = None, np.empty(len(velocity))
    for k, (v, f) in enumerate(zip(velocity, force)):
        if watch.update(np.ascontiguousarray(v), np.ascontiguousarray(f)) and fired is None:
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
                                 dict(ringdown_share=1.5)])
def test_bad_settings_are_refused_with_their_name(bad):
    with pytest.raises(InvalidParameter):
        OscillationWatchParameters(**bad)
