"""The sweep's classifier on synthetic signals with known answers."""

import numpy as np
import pytest

from app.sweep.classifier import Thresholds, band_rms, classify, sustained_from
from app.sweep.scenario import RunSignals
from controller.errors import InvalidParameter

DT = 1e-3
N = 3000
T = np.arange(N) * DT
LIMIT = np.array([105.0] * 4 + [52.0] * 3)
WINDOWS = {"contact hold": (1500, 1900), "free rest": (2600, 3000)}


def _signals(force=None, velocity=None, tau=None, **kw) -> RunSignals:
    return RunSignals(dt=DT, contact_force=np.zeros(N) if force is None else force,
                      tool_velocity=np.zeros((N, 3)) if velocity is None else velocity,
                      tau=np.full((N, 7), 10.0) if tau is None else tau, torque_limit=LIMIT,
                      windows=WINDOWS, has_surface=True, **kw)


def test_band_rms_of_a_sine_in_the_band_is_its_amplitude_over_root_two():
    x = 2.0 * np.sin(2 * np.pi * 40.0 * T)
    assert band_rms(x, DT, (20.0, 80.0), (1000, 2000)) == pytest.approx(2.0 / np.sqrt(2), rel=0.02)
    # A 2 Hz motion of the same amplitude is outside the band.
    slow = 2.0 * np.sin(2 * np.pi * 2.0 * T)
    assert band_rms(slow, DT, (20.0, 80.0), (1000, 2000)) < 0.01


def test_a_cycle_that_grows_from_a_known_time_is_sustained_from_when_its_window_rms_passes_the_threshold():
    # 40 Hz from t = 1.5 s, amplitude 2: the 0.4 s window's RMS passes 1 when
    # the sine fills half of the window (RMS 2/sqrt(2) * sqrt(share) = 1 at share 1/2).
    x = 2.0 * np.sin(2 * np.pi * 40.0 * T) * (T >= 1.5)
    onset = sustained_from(np.outer(x, [0, 0, 1]), DT, (20.0, 80.0), 0.4, 1.0)
    assert onset == pytest.approx(1.5 + 0.2, abs=0.01)
    # The same cycle stopped at 2.5 s has ended by the last window: not sustained.
    assert sustained_from(x * (T < 2.5), DT, (20.0, 80.0), 0.4, 1.0) is None
    # A cycle from the start is sustained from its first full window.
    assert sustained_from(2.0 * np.sin(2 * np.pi * 40.0 * T), DT, (20.0, 80.0), 0.4, 1.0) == pytest.approx(0.4)


def test_a_decaying_oscillation_is_stable():
    # A 40 Hz ring-down after an impact at t = 0.5 s, 30 N, decaying with 20 1/s.
    ring = 30.0 * np.exp(-20.0 * np.clip(T - 0.5, 0, None)) * np.sin(2 * np.pi * 40 * T) * (T > 0.5)
    verdict = classify(_signals(force=15.0 + ring, velocity=np.outer(ring * 1e-3, [0, 0, 1])))
    assert verdict.verdict == "stable"
    assert verdict.metrics["oscillation_index"] < 0.1


def test_a_sustained_oscillation_in_the_band_is_a_limit_cycle():
    force = 15.0 + 3.0 * np.sin(2 * np.pi * 35.0 * T)
    verdict = classify(_signals(force=force))
    assert verdict.verdict == "limit_cycle"
    assert verdict.metrics["force_band_rms[contact hold]"] == pytest.approx(3 / np.sqrt(2), rel=0.05)


def test_a_tool_velocity_oscillation_in_free_space_is_a_limit_cycle_too():
    vel = np.outer(0.05 * np.sin(2 * np.pi * 50.0 * T), [1.0, 0.0, 0.0])
    sig = _signals(velocity=vel)
    assert classify(sig).verdict == "limit_cycle"
    assert classify(sig, Thresholds(velocity_threshold=0.05)).verdict == "stable"


def test_a_run_stopped_by_divergence_is_diverged_whatever_its_signals():
    sig = _signals(diverged="joint speed 9.1 rad/s > 8 rad/s", diverged_at=0.42)
    verdict = classify(sig)
    assert verdict.verdict == "diverged"
    assert verdict.metrics["diverged_at"] == 0.42


def test_torque_at_its_limit_for_long_enough_is_saturated():
    tau = np.full((N, 7), 10.0)
    tau[1000:1040, 1] = 105.0  # 40 ms: under 50 ms in a row and under 2 % of the run
    assert classify(_signals(tau=tau)).verdict == "stable"
    tau[1000:1070, 1] = -105.0  # 70 ms in a row
    verdict = classify(_signals(tau=tau))
    assert verdict.verdict == "saturated"
    assert verdict.metrics["longest_saturation_s"] == pytest.approx(0.070)
    # Short bursts that add up to more than 2 % of the run saturate as well.
    bursts = np.full((N, 7), 10.0)
    bursts[::40, 5] = 52.0  # 1 tick in 40 = 2.5 %
    assert classify(_signals(tau=bursts)).verdict == "saturated"


def test_thresholds_refuse_nonsense():
    with pytest.raises(InvalidParameter, match="band_hz"):
        Thresholds(band_hz=(80.0, 20.0))
    with pytest.raises(InvalidParameter, match="force_threshold"):
        Thresholds(force_threshold=0.0)
