"""The soak: one simulated minute of random use of the real control loop.

``run_soak(minutes=1.0, seed=0)`` runs once for the module (~1 min of wall
time at the current ~0.6-0.9 ms per tick); the tests read its report. What
the soak checks is described in ``app/soak.py``.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import app.soak as soak_module
from app.cli import main
from app.soak import run_soak
from app.soak_report import KF_TOLERANCE, MAX_MEMORY_GROWTH_MB


@pytest.fixture(scope="module")
def soak(tmp_path_factory):
    path = tmp_path_factory.mktemp("soak") / "soak.json"
    report = run_soak(minutes=1.0, seed=0, json_path=str(path))
    return report, path


def test_a_simulated_minute_runs_every_tick(soak):
    report, _ = soak
    assert report.ticks == 60_000
    assert report.simulated_s == pytest.approx(60.0)


def test_the_minute_sees_no_nan_and_no_exception(soak):
    report, _ = soak
    assert report.nan_checks_failed == 0
    assert report.exceptions == []


def test_the_soak_exercises_what_it_claims(soak):
    report, _ = soak
    assert report.drags >= 10
    assert report.accepted_inputs >= 5
    assert report.scenario_switches >= 3
    assert report.obstacle_changes >= 3
    assert report.contact_ticks > 0


def test_every_invalid_input_is_refused_and_changes_nothing(soak):
    report, _ = soak
    assert report.refused_inputs >= 10
    assert report.invalid_accepted == []


def test_the_adapted_parameters_stay_within_their_bounds(soak):
    report, _ = soak
    assert report.adapted_within_bounds
    # k_f_hat is bounded to kf_nominal * (1 -/+ 0.5) (PriorsAndBounds.kf_bound_fraction).
    assert 0.5 - 1e-9 <= report.kf_hat_min_ratio <= report.kf_hat_max_ratio <= 1.5 + 1e-9


def test_kf_hat_stays_near_the_true_stiffness_and_never_moves_away_from_it(soak):
    report, _ = soak
    # Random use gives the stiffness adaptation little to learn from; what it
    # must not do is learn the wrong thing. kf_hat starts at the nominal k_f,
    # which is the true one times 1 / kf_true_over_nominal.
    start_error = np.abs(1.0 / np.array(report.kf_true_over_nominal) - 1.0)
    worst = np.maximum(1.0 - np.array(report.kf_hat_true_min),
                       np.array(report.kf_hat_true_max) - 1.0)
    print(f"\nkf_hat / k_f, worst per joint: {np.round(worst, 4)} (start {np.round(start_error, 4)})")
    assert np.all(worst <= start_error + 0.005)
    # The report's per-joint worst ratio is the one of the two farther from 1.
    np.testing.assert_allclose(np.abs(np.array(report.kf_hat_true_worst) - 1.0), worst)
    assert report.kf_hat_worst_error <= KF_TOLERANCE
    assert not any(report.kf_bound_touched)
    assert report.kf_hat_near_truth


def test_memory_does_not_grow(soak):
    report, _ = soak
    assert report.memory_start_mb > 0.0  # measured (Linux /proc)
    assert report.memory_growth_mb < MAX_MEMORY_GROWTH_MB


def test_the_report_is_ok_and_written_as_json(soak):
    report, path = soak
    assert report.ok
    data = json.loads(path.read_text())
    assert data["ok"] is True
    assert data["ticks"] == report.ticks
    assert data["deadline_misses"] == report.slow_ticks
    assert set(data) >= {f.name for f in dataclasses.fields(report)}


def test_the_same_seed_gives_the_same_run():
    # Two runs in this process, on this machine: determinism, so exact equality
    # of every figure but the timing (no stored data from another machine).
    a = run_soak(minutes=0.02, seed=3)
    b = run_soak(minutes=0.02, seed=3)
    timing = {"wall_s", "slow_ticks", "tick_p50_us", "tick_p99_us", "tick_max_us",
              "memory_start_mb", "memory_end_mb", "memory_growth_mb"}
    same = {k: v for k, v in dataclasses.asdict(a).items() if k not in timing}
    assert same == {k: v for k, v in dataclasses.asdict(b).items() if k not in timing}


def test_the_soak_command_writes_its_report_and_exits_0_when_ok(tmp_path, capsys):
    path = tmp_path / "r.json"
    assert main(["soak", "--minutes", "0.01", "--seed", "1", "--json", str(path)]) == 0
    assert json.loads(path.read_text())["ticks"] == 600
    assert '"ok": true' in capsys.readouterr().out


def test_a_fault_entry_says_what_the_loop_was_doing():
    from app.runtime import ControlLoop
    from app.soak import fault_context

    loop = ControlLoop()
    try:
        loop.run_ticks(20)
        text = fault_context(loop.snapshot())
    finally:
        loop.stop()
    assert text == "free_drag, observer, no drag, free, z M/D/K = 12.5/125/0"


def test_a_compensated_soak_counts_refused_sensor_switches_and_stays_ok(tmp_path):
    # The compensated rendering keeps the F/T sensor apart (app/rendering.py):
    # a switch to or from it is refused, counted, and harms nothing.
    path = tmp_path / "c.json"
    assert main(["soak", "--minutes", "0.3", "--seed", "2", "--rendering", "compensated",
                 "--json", str(path)]) == 0
    report = json.loads(path.read_text())
    assert report["ok"] and report["exceptions"] == [] and report["divergences"] == 0
    # Seed 2 switches scenario (and source) 5 times; one switch touches the sensor.
    assert report["scenario_switches"] >= 3
    assert report["source_refusals"] >= 1


def test_a_soak_with_json_leaves_its_report_so_far_while_it_runs(tmp_path, monkeypatch):
    written = []
    write = soak_module._write

    def record(path, report):
        write(path, report)
        written.append((json.loads(open(path).read())["complete"], report.simulated_s))

    monkeypatch.setattr(soak_module, "PROGRESS_EVERY_S", 0.2)
    monkeypatch.setattr(soak_module, "_write", record)
    soak_module.run_soak(0.01, seed=0, json_path=str(tmp_path / "s.json"))
    # Every 0.2 simulated seconds a partial report, then the complete one over it.
    assert [c for c, _ in written] == [False, False, True]
    assert [t for _, t in written] == pytest.approx([0.2, 0.4, 0.6])


def test_the_soak_reports_each_joints_closest_approach_to_its_soft_stops():
    from app.runtime import ControlLoop
    from app.soak import AT_STOP_RAD, SoakRun

    loop = ControlLoop()
    try:
        run = SoakRun(loop, np.random.default_rng(3), 300)
        home = np.asarray(loop.snapshot().q)
        while not run.done:
            run.chunk()
        report = run.finish()
    finally:
        loop.stop()
    distance = np.minimum(home - run.stops[0], run.stops[1] - home)
    limited = np.isfinite(distance)
    assert limited.sum() == 3  # the Gen3's joints 2, 4 and 6
    closest = np.array(report.soft_stop_min_rad)
    # Sampled every 100 ms from the first chunk's end: at most the home distance plus 0.3 s of motion.
    assert np.all(closest[limited] > AT_STOP_RAD) and np.all(np.isinf(closest[~limited]))
    assert np.allclose(closest[limited], distance[limited], atol=0.05)
    assert report.at_soft_stop_s == [0.0] * 7 and report.at_soft_stop_dragging_s == [0.0] * 7
