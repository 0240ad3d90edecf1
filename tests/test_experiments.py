"""Shortened runs of every experiment command write valid outputs."""

import json

import numpy as np
import pytest

from app.cli import main
from app.experiments.common import LOG_FIELDS


def _check_log(path, n_min):
    log = np.load(path)
    for key in LOG_FIELDS:
        assert key in log.files, key
    n = log["t"].shape[0]
    assert n >= n_min
    for key in ("f_true", "f_sensor", "f_est"):
        assert log[key].shape == (n, 6)
        assert np.all(np.isfinite(log[key]))
    assert log["x"].shape == log["x_d"].shape == (n, 3)
    assert log["contact"].dtype == bool
    for key in ("q", "dq", "phi", "tau_t"):
        assert log[key].shape == (n, 7)
    return log


@pytest.fixture(scope="module")
def all_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp")
    assert main(["experiment", "all", "--out", str(out), "--seed", "3", "--time-scale", "0.3"]) == 0
    return out


def test_estimation_writes_table2_beside_the_paper_and_the_estimate_follows_the_truth(all_out):
    summary = json.loads((all_out / "estimation" / "summary.json").read_text())
    for axis in ("x", "y", "z", "rx"):
        row = summary["axes"][axis]
        assert set(row) >= {"vs_truth", "vs_sensor", "paper"}
        # A shortened run pushes hard and fast; the estimate must still track.
        assert row["vs_truth"]["rms_error_pct"] < 10.0
    log = _check_log(all_out / "estimation" / "log.npz", 5000)
    assert np.max(np.abs(log["f_true"][:, 0])) == pytest.approx(25.0, rel=0.01)
    assert (all_out / "estimation" / "fig4_5_estimation.png").stat().st_size > 10_000


def test_drag_reports_estimated_minus_fitted_force_and_the_tool_moves(all_out):
    summary = json.loads((all_out / "drag" / "summary.json").read_text())
    for axis in ("x", "y", "z"):
        assert summary["axes"][axis]["displacement_range"] > 0.01
        assert np.isfinite(summary["axes"][axis]["rms_est_minus_fit"])
    assert summary["axes"]["rx"]["rotation_range"] > 0.05
    for name in ("fig7_drag_translation.png", "fig8_drag_rotation.png"):
        assert (all_out / "drag" / name).stat().st_size > 10_000
    _check_log(all_out / "drag" / "log.npz", 3000)


def test_contact_runs_with_both_force_sources_and_identifies_the_admittance(all_out):
    summary = json.loads((all_out / "contact" / "summary.json").read_text())
    for source in ("sensor", "observer"):
        run = summary["runs"][source]
        assert run["contact_intervals_s"], "the tool never touched the obstacle"
        ident = run["table3"]["identified"]
        assert all(np.isfinite(v) for v in ident.values())
        # The obstacle holds the tool back: it stays above the desired dip.
        deepest = run["deepest_point"]
        assert deepest["x_z"] > deepest["x_d_z"] + 0.005
        assert deepest["measured_force"] > 5.0
        assert run["max_y_error_in_contact"] < 0.02  # 3x faster than the paper here
        log = _check_log(all_out / "contact" / source / "log.npz", 3000)
        assert log["contact"].any()
        assert (all_out / "contact" / source).glob("fig1*_contact_*.png")


def test_the_report_holds_our_tables_beside_the_papers_with_figures(all_out):
    report = (all_out / "report.md").read_text()
    for needle in ("Table 2", "Table 3", "paper", "5.53", "1228.8", "![estimation]"):
        assert needle in report
