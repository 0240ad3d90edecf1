"""The Sensors and stability folder in real Chromium: tare buttons, the watch, the posture sliders.

Run as a script to refresh the docs' screenshot::

    uv run python tests/e2e/test_sensors_browser.py   # writes static/dashboard_sensors.png
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from tests.e2e.test_browser import (ROOT, TEST_SCALE, TEST_VIEWPORT, dismiss_notifications,
                                    live_session, open_page, slider_number_input, wait_until)

SHOT = os.path.join(ROOT, "static", "dashboard_sensors.png")


@pytest.fixture()
def live(browser):
    yield from live_session(browser)


def exercise(page, loop, dash, screenshot: str) -> None:
    """Zero both sensors with the buttons, set the posture sliders, one refusal; screenshot."""
    dismiss_notifications(page)
    loop.resume()
    wait_until(lambda: loop.snapshot().t > 0.5, what="the loop to run")
    page.get_by_role("button", name="Zero the F/T sensor").click()
    wait_until(lambda: loop.snapshot().tared_at[0] is not None, what="the F/T zeroing")
    page.get_by_text("F/T sensor zeroed at t =").first.wait_for()
    torque_at = loop.snapshot().tared_at[1]
    page.get_by_role("button", name="Zero the joint torque sensors").click()
    wait_until(lambda: loop.snapshot().tared_at[1] != torque_at
               or dash.widgets.recent_error() is not None, what="the torque zeroing")
    assert loop.snapshot().tared_at[1] != torque_at, dash.widgets.recent_error()
    box = slider_number_input(page, "Posture stiffness k_p [1/s]")
    box.fill("5")
    wait_until(lambda: np.allclose(loop.snapshot().posture, (5.0, 0.0)), what="k_p = 5")
    box = slider_number_input(page, "Posture damping k_v [-]")
    box.fill("0.3")
    wait_until(lambda: np.allclose(loop.snapshot().posture, (5.0, 0.3)), what="k_v = 0.3")
    box.fill("7")  # out of range: refused, visibly, and reverted
    page.get_by_text("Posture damping k_v [-]: refused").first.wait_for()
    wait_until(lambda: float(box.input_value()) == pytest.approx(0.3), what="the box to show 0.3")
    page.get_by_text("Stability watch").first.wait_for()
    page.get_by_role("button", name="Zero the F/T sensor").scroll_into_view_if_needed()
    page.screenshot(path=screenshot)
    snap = loop.snapshot()
    assert snap.fault is None and np.allclose(snap.posture, (5.0, 0.3))


def test_the_tare_buttons_and_posture_sliders_work_from_chromium(live, tmp_path):
    loop, dash, browser = live
    page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    exercise(page, loop, dash, str(tmp_path / "sensors.png"))
    assert os.path.getsize(tmp_path / "sensors.png") > 10_000


def write_screenshot(path: str = SHOT) -> str:
    from playwright.sync_api import sync_playwright

    from tests.e2e.test_browser import CHROMIUM_ARGS, chromium_path, start_app

    loop, dash = start_app()
    loop.pause()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
            try:
                exercise(open_page(browser, dash.url), loop, dash, path)
            finally:
                browser.close()
    finally:
        dash.stop()
        loop.stop()
    return path


if __name__ == "__main__":
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    print(write_screenshot(*sys.argv[1:2]))
