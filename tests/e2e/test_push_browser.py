"""The scripted push in a real Chromium: the "Start push" button clicked with the
mouse, the 10 N z step on M/D/K = 20/300/1500 (observer-fed) runs in the live
loop and the page shows the measured motion over the analytic response.

Tolerance: 13 % RMS error over the peak desired response.  The loop runs
on its own thread here (``realtime=False``, as the other browser tests) and
the push starts on whatever tick the click lands on, after a reset.  Measured
so far: 6.6-8.0 % headless (start times 0.3-20 s, noise seeds 1-4), 8.0 % live
without a browser, and 7.3 %, 7.9 %, 9.9 % and 11.1 % in four browser runs (the
spread above the headless one is not explained yet); those figures were
measured before the default observer recipe became ``identified``.  13 % still fails the right loop's
motion compared with K = 1200 (13.4-13.9 % headless) or 1800 (22.2-22.8 %), but
not a loop rendering M = 40 instead of 20 (7.4-9.5 % headless on the
``identified`` recipe, ``python -m benchmarks.push_tolerance``): that one only
``tests/test_push_panel.py`` checks, at 6 %.

Run as a script to refresh the docs' screenshot::

    uv run python tests/e2e/test_push_browser.py      # writes static/dashboard_push.png
"""

from __future__ import annotations

import csv
import io
import os
import sys

import numpy as np
import pytest

from tests.e2e.test_browser import (ROOT, TEST_SCALE, TEST_VIEWPORT, dismiss_notifications,
                                    docs_page, live_session, open_page, png_pixels, wait_until)

TOLERANCE_PERCENT = 13.0


def push_app():
    """``start_app`` with M/D/K = 20/300/1500 on z, fed by the observer."""
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    from app.dashboard import Dashboard
    from app.runtime.config import LoopConfig
    from app.runtime.loop import ControlLoop
    from app.simulation import SimulationConfig
    from controller.admittance import AdmittanceParameters

    adm = AdmittanceParameters(M_d=[25.0, 25.0, 20.0], D_d=[250.0, 250.0, 300.0],
                               K_d=[0.0, 0.0, 1500.0])
    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(admittance=adm,
                                                              force_source="observer")))
    loop.start()
    dash = Dashboard(loop, port=0)
    dash.start()
    return loop, dash


def click(page, name: str) -> None:
    """Click the button ``name`` with the mouse, at its middle."""
    button = page.get_by_role("button", name=name, exact=True)
    button.scroll_into_view_if_needed()
    box = button.bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)


def click_push_and_wait(page, loop, dash):
    """Reset (the push starts from rest at the start pose, as in the headless test), open
    the folder, click "Start push" with the mouse, wait for the page to state the error."""
    t = loop.snapshot().t
    click(page, "Reset")
    wait_until(lambda: loop.snapshot().t < t, what="the reset")
    wait_until(lambda: loop.snapshot().t > 0.5, what="0.3 s at rest after the reset")
    page.get_by_text("Scripted push", exact=True).first.click()
    click(page, "Start push")
    wait_until(lambda: (loop.push_trace() is not None and loop.push_trace().state == "done"),
               what="the push to run to its end")
    page.get_by_text("step of 10 N on fz for 2 s: done").first.wait_for()
    page.get_by_text("Push: measured vs desired motion").first.scroll_into_view_if_needed()
    return dash.push.comparison


@pytest.fixture()
def live(browser):
    yield from live_session(browser, push_app)


@pytest.mark.slow
def test_the_push_button_clicked_in_chromium_runs_the_10_n_step_and_the_page_states_its_error(live, tmp_path):
    loop, dash, browser = live
    page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    loop.resume()
    c = click_push_and_wait(page, loop, dash)
    assert c.trace.state == "done" and len(c.t) == 2000 and c.trace.mdk == (20.0, 300.0, 1500.0)
    np.testing.assert_array_equal(c.force, 10.0)
    print(c.summary())
    assert c.error_percent < TOLERANCE_PERCENT, c.summary()
    page.get_by_text(f"RMS error {c.error_percent:.2f} % of the peak desired response").first.wait_for()
    shot = png_pixels(page.screenshot(path=str(tmp_path / "push.png")))
    assert shot.std() > 10.0
    # The plot's data, downloaded through the Plots tab's export folder with the mouse.
    page.get_by_role("tab", name="Plots").click()
    page.get_by_text("Export a plot", exact=True).first.click()
    page.get_by_label("Plot").first.click()
    page.get_by_role("option", name="Push: measured vs desired motion").click()
    wait_until(lambda: "Push: measured" in page.get_by_label("Plot").first.input_value(),
               what="the plot picked")
    with page.expect_download() as download:
        page.get_by_role("button", name="Download CSV").click()
    text = open(download.value.path()).read()
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == ["t [s]", "measured [m]", "desired [m]"]
    values = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(values[:, 1], c.measured)
    np.testing.assert_array_equal(values[:, 2], c.desired)


def write_docs_screenshot(path: str = os.path.join(ROOT, "static", "dashboard_push.png")) -> str:
    """The docs' screenshot: the push folder after the 10 N z step (the test's scenario, full size)."""
    with docs_page(push_app) as (loop, dash, page):
        loop.resume()
        c = click_push_and_wait(page, loop, dash)
        page.get_by_text(f"RMS error {c.error_percent:.2f} %").first.wait_for()
        # The result line at the top of the panel: the plot under it in view.
        page.get_by_text("Stop push").first.evaluate("e => e.scrollIntoView({block: 'start'})")
        dismiss_notifications(page, wait_ms=500)
        page.wait_for_timeout(2_000)  # the software renderer draws the plot
        page.screenshot(path=path)
        print(c.summary())
    return path


if __name__ == "__main__":
    print(write_docs_screenshot(*sys.argv[1:2]))
