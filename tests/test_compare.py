"""``vdc-lab compare`` on a tiny grid: its outputs, and a resume that recomputes nothing.

The runs go one after the other in the test's process (``ray=False, workers=1``;
``--no-ray --workers 1`` from the command line): the same ``compare_task`` per
run, without a local Ray's start and its workers' imports, which cost more than
the tiny grid's runs on a loaded machine. ``run_tasks`` on Ray, an interrupted
run's resume included, is tested in ``tests/sweep/test_sweep_runner.py``.
"""

import json

import pytest

from app.cli import main
from app.compare import GRIDS, CompareGrid, decide, run_compare
from app.choices import COMPARE_GRIDS
from app.sweep.runner import read_results
from controller.errors import InvalidParameter

TWO = ["vdc", "vdc_rigid"]


#: In this process, one run after the other (module docstring).
HERE = {"ray": False, "workers": 1}


def test_compare_on_a_tiny_grid_writes_the_table_the_plots_and_the_json_and_a_resumed_run_recomputes_nothing(
        tmp_path):
    out = tmp_path / "compare"
    # Interrupted after 8 runs: the outputs say what is missing ...
    part = run_compare(str(out), TWO, "tiny", progress=False, limit=8, **HERE)
    total = part["runs"]["total"]
    assert part["new_runs"] == 8 and part["runs"]["done"] == 8 and part["missing"]
    assert "Incomplete: 8 of" in (out / "comparison.md").read_text()
    # ... the second run makes exactly the others ...
    whole = run_compare(str(out), TWO, "tiny", progress=False, **HERE)
    assert whole["new_runs"] == total - 8
    assert whole["runs"] == {"total": total, "done": total} and not whole["missing"]
    lines = (out / "runs.jsonl").read_bytes()
    assert len(read_results(out / "runs.jsonl")) == total
    # ... and a third, from the command line, makes none and leaves the results alone.
    assert main(["compare", "--out", str(out), "--grid", "tiny", "--controllers", ",".join(TWO),
                 "--no-ray", "--workers", "1"]) == 0
    assert (out / "runs.jsonl").read_bytes() == lines
    # The tiny grid's FRF runs are two-second multisines: lines from 0.5 Hz, 3 periods = 6 s.
    frf_runs = [r for r in read_results(out / "runs.jsonl").values() if r["protocol"] == "frf"]
    assert len(frf_runs) == len(TWO)
    for record in frf_runs:
        assert record["sim_seconds"] == 3 * GRIDS["tiny"].frf_period_s == 6.0
        assert record["result"]["x"]["frequency_hz"][:2] == [0.5, 2.0]

    doc = json.loads((out / "comparison.json").read_text())
    assert doc["controllers"] == TWO and doc["grid"] == "tiny"
    for protocol in ("push", "tracking", "contact", "frf", "envelope", "bench"):
        assert set(doc["protocols"][protocol]) == set(TWO), protocol
        for entry in doc["protocols"][protocol].values():
            assert not entry["errors"], (protocol, entry["errors"])
    # Two robots behind every push, tracking and contact figure: a spread, not one run.
    tracking = doc["protocols"]["tracking"]["vdc"]["spread"]["rms_mm"]
    assert tracking["n"] == 2 and tracking["p5"] < tracking["p95"]
    assert doc["protocols"]["push"]["vdc"]["spread"]["z.statics_error"]["n"] == 2
    assert doc["protocols"]["envelope"]["vdc"]["points"] == 1
    text = (out / "comparison.md").read_text()
    assert "| | `vdc` | `vdc_rigid` |" in text and "## The paper's claim, measured" in text
    assert "Incomplete" not in text
    for name in ("bode_section53_x.png", "bode_section53_y.png", "bode_section53_z.png",
                 "envelopes.png"):
        assert (out / name).stat().st_size > 10_000, name
        assert f"]({name})" in text


def test_the_grids_are_the_ones_the_command_line_offers_and_a_bad_one_is_refused():
    assert tuple(GRIDS) == COMPARE_GRIDS
    with pytest.raises(InvalidParameter, match="frf_sets"):
        CompareGrid(frf_sets=("nonesuch",))
    with pytest.raises(InvalidParameter, match=r"FRF multisine period \[s\] must be within \[2, 100\]"):
        CompareGrid(frf_period_s=1.0)
    with pytest.raises(InvalidParameter, match="tiny, quick, docs, full"):
        run_compare("/nonexistent/never-written", TWO, "huge")
    with pytest.raises(InvalidParameter, match="vdc_rigid"):
        run_compare("/nonexistent/never-written", ["vdc", "nonesuch"], "tiny")


def test_a_difference_counts_only_beyond_ten_percent_and_outside_the_spread_over_seeds():
    one = lambda m: {"mean": m, "p5": m, "p95": m, "n": 1}  # noqa: E731
    assert decide(one(1.0), one(2.0), "lower") == "a"
    assert decide(one(1.0), one(2.0), "higher") == "b"
    assert decide(one(1.0), one(1.05), "lower") == "same"
    assert decide(one(-0.5), one(2.0), "closer_to_zero") == "a"
    overlapping = {"mean": 1.0, "p5": 0.5, "p95": 1.8, "n": 3}
    apart = {"mean": 1.0, "p5": 0.9, "p95": 1.1, "n": 3}
    other = {"mean": 1.6, "p5": 1.4, "p95": 1.9, "n": 3}
    assert decide(overlapping, other, "lower") == "same"
    assert decide(apart, other, "lower") == "a"
    assert decide(one(0.3), one(0.35), "higher", floor=0.1) == "same"
