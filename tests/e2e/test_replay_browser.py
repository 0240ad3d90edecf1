"""``vdc-lab replay`` in a real Chromium: a recording of the real loop is
played back, and the timeline puts the arm where the loop had it.

The reference poses are the loop's own snapshots taken while it recorded
(MuJoCo's link frames during the run), not the replay's kinematics.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.e2e.test_browser import (CHROMIUM_ARGS, TEST_SCALE, TEST_VIEWPORT, chromium_path,
                                    open_page, poses_match, slider_number_input, wait_until)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """1.5 s of the loop pulled toward +y+z from t = 0.2 s, and its snapshots every 0.1 s."""
    from app.runtime.loop import ControlLoop

    loop = ControlLoop()
    loop.run_ticks(200)
    snaps = {round(loop.snapshot().t, 3): loop.snapshot()}
    loop.set_drag_target(loop.snapshot().tool_position + [0.0, 0.08, 0.04])
    for _ in range(15):
        loop.run_ticks(100)
        snaps[round(loop.snapshot().t, 3)] = loop.snapshot()
    path = tmp_path_factory.mktemp("replay") / "recording.npz"
    path.write_bytes(loop.record(1.5015))  # 1501 ticks: t = 0.200 ... 1.700 s
    return path, snaps


def test_replay_moves_the_arm_and_the_timeline_puts_it_at_the_logged_pose(recording):
    chromium = chromium_path()
    if chromium is None:
        pytest.skip("Chromium not found: apt-get install chromium (see .ci/run)")
    sync_playwright = pytest.importorskip("playwright.sync_api").sync_playwright
    from app.dashboard.recording import load_log
    from app.dashboard.replay import ReplayApp

    path, snaps = recording
    run = load_log(path)
    assert run.start == pytest.approx(0.2) and run.end == pytest.approx(1.7)
    moved = np.linalg.norm(snaps[1.7].link_poses[-1][:3, 3] - snaps[0.2].link_poses[-1][:3, 3])
    assert moved > 0.02, "the recording moves the arm"
    app = ReplayApp(run, port=0)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            page = open_page(browser, app.url, TEST_VIEWPORT, TEST_SCALE)
            wait_until(lambda: poses_match(page, snaps[0.2]), what="the arm at the log's start")
            # Play at 4x: the arm moves through the run to its last pose.
            slider_number_input(page, "Speed [×]").fill("4")
            wait_until(lambda: app.replayer.speed == 4.0, what="speed 4x")
            page.get_by_role("button", name="Play").click()
            wait_until(lambda: app.replayer.playing, what="playing")
            wait_until(lambda: not poses_match(page, snaps[0.2], atol=1e-3), what="the arm to move")
            wait_until(lambda: poses_match(page, snaps[1.7]), what="the arm at the log's end")
            assert not app.replayer.playing  # it stops at the end
            # The timeline: type a time, the arm goes where the loop had it then.
            for t in (0.9, 0.5, 1.3):
                slider_number_input(page, "Time [s]").fill(f"{t:g}")
                wait_until(lambda: poses_match(page, snaps[t]), what=f"the arm at t = {t} s")
                assert not poses_match(page, snaps[round(t + 0.1, 3)], atol=1e-4)
            browser.close()
    finally:
        app.stop()
