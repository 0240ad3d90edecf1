"""``vdc-lab bench --browser`` end to end, in short windows: the harness works
(the browser in its own process drags a real slider, the loop records every
tick); its figures are not judged here (a benchmark, not a test).

Nothing here depends on the machine being idle: the harness waits for the
page, for at least one mouse move and for the controller to hold the page's
value (its timeouts only bound a failure), and the tick counts are checked
against the simulated time the loop advanced, not against the wall clock.

Marked ``slow`` (``uv run pytest -m slow``): it runs a benchmark, three
measurement windows and a browser in its own process (80 s of the default
suite's time on the last CI); the dashboard's own real-browser tests
(``test_browser.py``) keep a slider change made in Chromium in the default suite."""

from __future__ import annotations

import json

import pytest

from tests.e2e.test_browser import TEST_SCALE, TEST_VIEWPORT, chromium_path


@pytest.mark.slow
def test_the_browser_bench_drags_a_slider_from_its_own_process_and_reports_every_window(tmp_path):
    if chromium_path() is None:
        pytest.skip("Chromium not found: apt-get install chromium (see .ci/run)")
    pytest.importorskip("playwright.sync_api")
    from benchmarks.browser_bench import TARGETS, WINDOWS, run_browser_bench

    out = tmp_path / "bench.json"
    # Normal scheduling, as start_app (its comment): the harness works either way.
    result = run_browser_bench(seconds=3.0, json_path=str(out), viewport=TEST_VIEWPORT,
                               scale=TEST_SCALE, moves_per_s=4.0, realtime=False)
    assert json.loads(out.read_text()) == json.loads(json.dumps(result))
    for key, _ in WINDOWS:
        window = result[key]
        # The recorder saw every tick the loop ran in the window, however many
        # a busy machine allowed: as many as the simulation's clock advanced
        # between its first and last recorded tick (read in the control
        # thread; a snapshot read from this thread races the loop by a GIL
        # switch interval or more on a loaded machine).
        assert window["ticks"] > 0 and window["ticks"] == window["sim_clock_ticks"]
        assert window["tick_p50_us"] <= window["tick_p99_us"] <= window["tick_max_us"]
        assert window["fault"] is None
        assert window["thread_scheduling"]["vdc-control-1kHz"]
        assert set(result[f"verdict_{key}" if key != "browser" else "verdict"]) == {
            "rate", "tick_p99", "no_miss_bursts", "no_dropped_ticks", "no_fault", "all"}
    slider = result["browser"]["slider"]
    assert slider["mouse_moves"] >= 1
    assert slider["admittance_changes_at_controller"] >= 1
    assert slider["page_matches_controller"], slider
    # The browser ran in a child process: none of its CPU is this process's.
    cpu = result["browser"]["cpu"]["by_command_cores"]
    assert any(name.startswith("chromium") for name in cpu)
    assert result["realtime"]["requested"] is False
    assert result["realtime"]["summary"].startswith("control thread normal")
    assert TARGETS["longest_miss_burst_max"] == 1
