"""Scoring FRF summaries against the sliders' admittance (app/experiments/rendering_match.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.choices import DASHBOARD_CONTROLLER, DASHBOARD_RENDERING
from app.experiments.rendering_match import closest, match_table, rendering_match

ROOT = Path(__file__).resolve().parents[1]
SUMMARIES = ("static/report/frf/summary.json", "static/report/frf_compensated/summary.json")


def _summary(rendering: str, error_db: float, error_deg: float, refused=()) -> dict:
    """One set, free and contact, observer- and sensor-fed, a flat error on every line."""
    freq = [0.05, 0.1, 1.0, 2.0, 3.0, 4.0]  # 4 lines in 0.1-3 Hz
    axis = {"frequency_hz": freq, "magnitude_error_db": [error_db] * 6,
            "phase_error_deg": [error_deg] * 6}
    run = {a: axis for a in "xyz"}
    return {"rendering": rendering,
            "runs": {"s": {"free": {"observer": run, "sensor": run},
                           "contact": {"observer": run},
                           "held": {"observer": {a: {**axis, "magnitude_error_db": [0.0] * 6,
                                                      "phase_error_deg": [0.0] * 6} for a in "xyz"}}}},
            "refused": {k: "outside the envelope" for k in refused}}


def test_lines_within_a_db_and_five_degrees_over_the_band_are_counted_observer_fed():
    good = rendering_match(_summary("compensated", 0.5, -4.0))
    assert (good.lines, good.within, good.fraction) == (24, 24, 1.0)  # 2 runs x 3 axes x 4 lines
    bad = rendering_match(_summary("paper", 0.5, 6.0))  # the phase misses
    assert bad.within == 0 and bad.median_deg == pytest.approx(6.0)
    assert closest(_summary("paper", 0.5, 6.0), _summary("compensated", 0.5, -4.0)).rendering == "compensated"


def test_a_refused_run_counts_its_lines_as_misses():
    m = rendering_match(_summary("compensated", 0.0, 0.0, refused=("t/free/observer", "t/free/sensor")))
    assert (m.lines, m.within, m.refused) == (36, 24, 1)


def test_the_dashboard_opens_on_what_the_committed_frf_summaries_measure_closest():
    summaries = [json.loads((ROOT / f).read_text()) for f in SUMMARIES]
    best = closest(*summaries)
    assert (best.controller, best.rendering) == (DASHBOARD_CONTROLLER, DASHBOARD_RENDERING)
    assert any("(closest)" in line and DASHBOARD_RENDERING in line for line in match_table(*summaries))
