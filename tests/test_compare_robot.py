"""``vdc-lab compare --robot NAME``: every run of the comparison is on that arm."""

from __future__ import annotations

from app.compare._grid import grid_named, items
from app.sweep.fingerprint import code_fingerprint


def test_every_run_names_the_arm_and_the_gen3_keys_stay_as_they_were():
    grid = grid_named("tiny")
    gen3, gen3_keys = items(grid, ["vdc", "position_admittance"], "/tmp/x")
    ur5, ur5_keys = items(grid, ["vdc", "position_admittance"], "/tmp/x", "ur5")
    assert len(ur5) == len(gen3) and set(ur5_keys).isdisjoint(gen3_keys)
    assert all(it["robot"] == "ur5" and "robot=ur5" in key for it, key in zip(ur5, ur5_keys))
    assert all("robot" not in it and "robot" not in key for it, key in zip(gen3, gen3_keys))
    envelope = [it for it in ur5 if it["protocol"] == "envelope"]
    assert envelope and all(it["spec"]["robot"] == "ur5" for it in envelope)
    assert code_fingerprint("ur5") != code_fingerprint()


def test_a_comparison_task_runs_a_baseline_on_the_ur5():
    from app.compare._tasks import compare_task

    record = compare_task({"protocol": "bench", "controller": "position_admittance", "seed": 0,
                           "ticks": 20, "robot": "ur5"})
    assert "error" not in record and record["result"]["whole_tick_median_us"] > 0
