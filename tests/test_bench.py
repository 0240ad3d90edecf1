"""``vdc-lab bench``: structure of the printed table and of the JSON (no timing asserts)."""

import json

import numpy as np
import pytest

from app.bench import STAGES, loglog_slope, run_bench
from app.cli import main


@pytest.fixture(scope="module")
def bench_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "bench.json"
    result = run_bench(json_path=str(path), ticks=20)
    return result, json.loads(path.read_text())


def test_json_file_holds_the_same_figures_as_the_returned_result(bench_run):
    result, written = bench_run
    assert written == json.loads(json.dumps(result))


def test_every_stage_has_a_positive_median_and_p99_not_below_it(bench_run):
    tick = bench_run[1]["tick"]
    assert tick["ticks"] == 20
    for name in STAGES:
        stats = tick[name]
        assert 0.0 < stats["median_us"] <= stats["p99_us"] <= stats["max_us"]


def test_stages_are_parts_of_the_whole_tick_and_the_ratio_is_controller_over_plant(bench_run):
    tick = bench_run[1]["tick"]
    # Medians of parts need not add up, but no part's median exceeds the whole's max.
    for name in ("plant_step", "observer", "vdc_admittance", "controller"):
        assert tick[name]["median_us"] <= tick["whole_tick"]["max_us"]
    ratio = tick["controller"]["median_us"] / tick["plant_step"]["median_us"]
    assert tick["controller_to_plant_ratio"] == pytest.approx(ratio)
    assert tick["real_time_factor"] == pytest.approx(1000.0 / tick["whole_tick"]["median_us"])


def test_scaling_covers_7_to_56_links_with_the_slope_of_its_costs(bench_run):
    scaling = bench_run[1]["scaling"]
    assert scaling["links"] == [7, 14, 28, 56]
    costs = [scaling["vdc_cost_us"][str(n)] for n in scaling["links"]]
    assert all(c > 0.0 for c in costs)
    assert scaling["loglog_slope"] == pytest.approx(loglog_slope(scaling["links"], costs))
    fit = scaling["linear_fit_us"]
    assert np.polyfit(scaling["links"], costs, 1) == pytest.approx([fit["per_link"], fit["fixed"]])


def test_targets_and_verdicts_are_reported(bench_run):
    written = bench_run[1]
    assert set(written["targets"]) == set(written["meets_targets"])
    assert all(isinstance(v, bool) for v in written["meets_targets"].values())


def test_loglog_slope_of_a_power_law_is_its_exponent():
    n = np.array([7, 14, 28, 56])
    assert loglog_slope(n, 3.0 * n**1.0) == pytest.approx(1.0)
    assert loglog_slope(n, 0.1 * n**4.0) == pytest.approx(4.0)


def test_command_prints_every_stage_ratio_costs_and_slope(tmp_path, capsys):
    path = tmp_path / "b.json"
    assert main(["bench", "--ticks", "10", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    for label in ("plant step", "observer", "VDC + admittance", "whole tick",
                  "controller / plant cost ratio", "log-log slope", "linear fit"):
        assert label in out
    for n in (7, 14, 28, 56):
        assert f"n = {n:>3}:" in out
    assert json.loads(path.read_text())["tick"]["ticks"] == 10


def test_bench_times_the_tick_of_the_arm_it_is_given(tmp_path, capsys):
    path = tmp_path / "ur5.json"
    assert main(["bench", "--robot", "ur5", "--ticks", "10", "--json", str(path)]) == 0
    assert "ticks (ur5)" in capsys.readouterr().out
    written = json.loads(path.read_text())
    assert written["robot"] == "ur5"
    assert written["tick"]["joints"] == 6  # the six-joint simulation's own ticks
