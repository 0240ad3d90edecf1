"""``vdc-lab replay`` in a real Chromium: a recording of the real loop is
played back, and the timeline puts the arm where the loop had it.

The reference poses are the loop's own snapshots taken while it recorded
(MuJoCo's link frames during the run), not the replay's kinematics.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.e2e.test_browser import (TEST_SCALE, TEST_VIEWPORT, open_page, poses_match,
                                    slider_number_input, wait_until)


#: First and last logged time [s] of the recording: 0.2 s of torque zeroing, then 200 ticks.
START, END = 0.4, 1.9


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """1.5 s of the loop pulled toward +y+z from t = START, and its snapshots every 0.1 s
    (the loop starts at t = 0.2 s, after the reset's torque-sensor zeroing)."""
    from app.runtime.config import LoopConfig
    from app.runtime.loop import ControlLoop
    from app.simulation import ideal_config

    # Exact encoders: the replayed arm (drawn at the logged q) must land on the
    # live arm's pose to the browser test's tolerance.
    loop = ControlLoop(LoopConfig(simulation=ideal_config()))
    loop.run_ticks(200)
    assert loop.snapshot().t == pytest.approx(START)
    snaps = {round(loop.snapshot().t, 3): loop.snapshot()}
    loop.set_drag_target(loop.snapshot().tool_position + [0.0, 0.08, 0.04])
    for _ in range(15):
        loop.run_ticks(100)
        snaps[round(loop.snapshot().t, 3)] = loop.snapshot()
    path = tmp_path_factory.mktemp("replay") / "recording.npz"
    path.write_bytes(loop.record(1.5015))  # 1501 ticks: t = START ... END
    return path, snaps


def test_replay_moves_the_arm_and_the_timeline_puts_it_at_the_logged_pose(recording, browser):
    from app.runtime.recording import load_log
    from app.dashboard.replay import ReplayApp

    path, snaps = recording
    run = load_log(path)
    assert run.start == pytest.approx(START) and run.end == pytest.approx(END)
    moved = np.linalg.norm(snaps[END].link_poses[-1][:3, 3] - snaps[START].link_poses[-1][:3, 3])
    assert moved > 0.02, "the recording moves the arm"
    app = ReplayApp(run, port=0)
    try:
        page = open_page(browser, app.url, TEST_VIEWPORT, TEST_SCALE)
        wait_until(lambda: poses_match(page, snaps[START]), what="the arm at the log's start")
        # Play at 4x: the arm moves through the run to its last pose.
        slider_number_input(page, "Speed [×]").fill("4")
        wait_until(lambda: app.replayer.speed == 4.0, what="speed 4x")
        page.get_by_role("button", name="Play").click()
        # At 4x the 1.5 s log plays in 0.4 s: on a loaded machine it may be over
        # before the first poll, so "playing or already further on" is the sign.
        wait_until(lambda: app.replayer.playing or app.replayer.time > START + 1e-6,
                   what="playing")
        wait_until(lambda: not poses_match(page, snaps[START], atol=1e-3), what="the arm to move")
        wait_until(lambda: poses_match(page, snaps[END]), what="the arm at the log's end")
        assert not app.replayer.playing  # it stops at the end
        # The timeline: type a time, the arm goes where the loop had it then.
        for t in (0.9, 0.5, 1.3):
            slider_number_input(page, "Time [s]").fill(f"{t:g}")
            wait_until(lambda: poses_match(page, snaps[t]), what=f"the arm at t = {t} s")
            assert not poses_match(page, snaps[round(t + 0.1, 3)], atol=1e-4)
    finally:
        app.stop()


def test_the_running_dashboard_opens_an_uploaded_recording_and_goes_back_to_live(recording, browser):
    from tests.e2e.test_browser import start_app

    path, snaps = recording
    loop, dash = start_app()
    loop.pause()  # while the page loads (see test_browser.py)
    try:
        page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
        loop.resume()
        page.get_by_text("Replay a recording").first.click()
        page.locator("input[type=file]").first.set_input_files(str(path))
        wait_until(lambda: dash.replayer.active, what="the upload to open")
        assert dash.replayer.run.name == "recording.npz"
        # The pause is a posted command: the 1 kHz thread applies it between ticks.
        wait_until(lambda: loop.snapshot().paused, what="the loop to pause for the replay")
        slider_number_input(page, "Time [s]").fill(f"{END:g}")
        wait_until(lambda: poses_match(page, snaps[END]), what=f"the logged arm at t = {END:g} s")
        page.get_by_role("button", name="Back to live").click()
        wait_until(lambda: not dash.replayer.active, what="back to live")
        wait_until(lambda: poses_match(page, loop.snapshot()), what="the live arm again")
    finally:
        dash.stop()
        loop.stop()
