"""Contact measurements on synthetic signals with known answers (app/experiments/contact_analysis.py)."""

import numpy as np
import pytest

from app.experiments.contact_analysis import (band_rms, bound_margins, contact_intervals,
                                              oscillation_peak_hz, oscillation_rms, table3_spread)

DT = 1e-3


def _contacts(n_contacts=4, period=5.0, start=3.1, length=1.19):
    t = np.arange(int(n_contacts * period / DT)) * DT
    contact = np.zeros(t.size, dtype=bool)
    for i in range(n_contacts):
        contact[(t >= start + i * period) & (t < start + i * period + length)] = True
    return t, contact


def test_contact_intervals_are_the_true_runs_longer_than_50_ticks():
    contact = np.zeros(1000, dtype=bool)
    contact[100:300] = True
    contact[400:430] = True  # a 30-tick graze: left out
    contact[900:] = True
    assert contact_intervals(contact) == [(100, 300), (900, 1000)]


def test_the_chatter_metric_separates_a_decaying_ring_from_a_limit_cycle():
    t, contact = _contacts()
    intervals = contact_intervals(contact)
    slow = 20.0 + 15.0 * np.sin(2 * np.pi * 0.2 * t)  # the admittance's own motion, < 5 Hz
    decaying = slow.copy()
    cycle = slow.copy()
    for a, _ in intervals:
        s = t[a:] - t[a]
        # Every make rings the 40 Hz mode: decaying in 30 ms in the first signal ...
        decaying[a:] += 3.0 * np.exp(-s / 0.03) * np.sin(2 * np.pi * 40 * s)
    # ... sustained and growing contact by contact in the second (2 N amplitude at the end).
    for i, (a, b) in enumerate(intervals):
        cycle[a:b] += 0.5 * (i + 1) * np.sin(2 * np.pi * 40 * (t[a:b] - t[a]))
    rms_decaying = band_rms(decaying, intervals, DT)
    rms_cycle = band_rms(cycle, intervals, DT)
    print(f"\ndecaying {np.round(rms_decaying, 3)}, limit cycle {np.round(rms_cycle, 3)}")
    assert np.all(rms_decaying < 0.5)
    assert np.ptp(rms_decaying) < 0.02  # the same ring every contact: no growth
    assert rms_cycle[-1] == pytest.approx(2.0 / np.sqrt(2), rel=0.05)
    assert np.all(np.diff(rms_cycle) > 0.3)


def test_the_slow_force_and_a_100_hz_line_stay_out_of_the_band():
    t, contact = _contacts(2)
    force = 25.0 * np.sin(2 * np.pi * 1.0 * t) + 1.0 * np.sin(2 * np.pi * 150.0 * t)
    assert np.all(band_rms(force, contact_intervals(contact), DT) < 0.05)


def test_the_tool_oscillation_metric_tells_a_start_transient_from_a_sustained_18_hz_cycle():
    t = np.arange(int(6.0 / DT)) * DT
    slow = 0.01 * np.sin(2 * np.pi * 0.1 * t)  # the section 5.3 path's own motion [m]
    transient = slow + 1e-3 * np.exp(-t / 0.2) * np.sin(2 * np.pi * 17.6 * t)
    cycle = slow + 2e-3 * np.sin(2 * np.pi * 17.6 * t)
    error = np.column_stack([slow, transient, cycle])
    rms = oscillation_rms(error, DT)
    assert rms.shape == (6, 3)
    assert np.all(rms[:, 0] < 5e-6)  # 0.1 Hz of 10 mm: out of the 10-40 Hz band
    assert rms[0, 1] > 1e-4 and np.all(rms[1:, 1] < 1e-5)  # gone after the first second
    assert np.allclose(rms[1:-1, 2], 2e-3 / np.sqrt(2), rtol=0.02)  # the edges aside
    assert oscillation_peak_hz(cycle, DT) == pytest.approx(17.6, abs=0.3)


def test_table3_spread_recovers_an_exact_admittance_in_every_window():
    t, contact = _contacts()
    m, d, k = 40.0, 200.0, 1200.0
    # e and its derivatives in closed form; the analysis differences e itself.
    w1, w2 = 2 * np.pi * 0.4, 2 * np.pi * 2.3
    e = 0.02 + 0.01 * np.sin(w1 * t) + 0.003 * np.sin(w2 * t)
    de = 0.01 * w1 * np.cos(w1 * t) + 0.003 * w2 * np.cos(w2 * t)
    dde = -0.01 * w1**2 * np.sin(w1 * t) - 0.003 * w2**2 * np.sin(w2 * t)
    f = m * dde + d * de + k * e
    x = np.zeros((t.size, 3))
    x[:, 2] = e
    wrench = np.zeros((t.size, 6))
    wrench[:, 2] = f
    logs = {"x": x, "x_d": np.zeros_like(x), "f_sensor": wrench, "contact": contact}
    result = table3_spread(logs, DT, {"M": m, "D": d, "K": k})
    assert result["intervals"] == 4
    assert result["windows"] == 5 * (4 + 1)
    for p in ("M", "D", "K"):
        assert result["spread"][p]["max_error_pct"] < 0.5, (p, result["spread"][p])


def test_bound_margins_measure_each_side_as_a_fraction_of_the_box():
    lower, upper = np.array([0.0, 0.0, 1.0]), np.array([5.0, 10.0, 1.0])
    to_lower, to_upper = bound_margins(np.array([4.5, 0.0, 1.0]), lower, upper)
    assert to_lower[:2] == pytest.approx([0.9, 0.0])
    assert to_upper[:2] == pytest.approx([0.1, 1.0])
    assert np.isnan(to_lower[2]) and np.isnan(to_upper[2])  # a fixed parameter
