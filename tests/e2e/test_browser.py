"""The dashboard in a real browser: Debian's chromium driven by playwright.

Needs ``/usr/bin/chromium`` (``apt-get install chromium``; ``.ci/run`` does
it) and the ``playwright`` Python package; playwright's own browser
download is not used.  Without chromium the test is skipped.

Run as a script to refresh the README's screenshot::

    uv run python tests/e2e/test_browser.py          # writes static/dashboard.png
"""

from __future__ import annotations

import io
import os
import sys
import time

import numpy as np
import pytest

# Shared with the browser bench (app/tools/browser_bench/page.py).
from app.tools.browser_bench.page import (  # noqa: F401
    CHROMIUM_ARGS, VIEWPORT, chromium_path, dismiss_notifications, open_page, slider_number_input,
)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# The test renders fewer pixels: SwiftShader draws on the CPU, next to the 1 kHz loop.
TEST_VIEWPORT = {"width": 1100, "height": 750}
TEST_SCALE = 0.5
SLIDER_LABELS = [
    f"{name} {axis} {unit}"
    for name, unit in (("M_d", "[kg]"), ("D_d", "[N s/m]"), ("K_d", "[N/m]"))
    for axis in "xyz"
] + ["M_rot [kg m²]", "D_rot [N m s/rad]", "K_rot [N m/rad]"]


def start_app():
    """The real control loop on its thread (with ``vdc-lab``'s settings) and
    the dashboard on a free port."""
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    from app.dashboard import Dashboard, dashboard_loop_config
    from app.runtime.loop import ControlLoop

    loop = ControlLoop(dashboard_loop_config())
    loop.start()
    dash = Dashboard(loop, port=0)
    dash.start()
    return loop, dash


def largest_canvas(page) -> tuple[int, int]:
    return tuple(page.evaluate(
        "() => Array.from(document.querySelectorAll('canvas'))"
        ".map(c => [c.width, c.height]).sort((a, b) => b[0] * b[1] - a[0] * a[1])[0] || [0, 0]"
    ))


def png_pixels(data: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def test_dashboard_connects_renders_and_a_browser_slider_change_reaches_the_controller(tmp_path):
    chromium = chromium_path()
    if chromium is None:
        pytest.skip("Chromium not found: apt-get install chromium (see .ci/run); "
                    "playwright's own browser download is not used")
    sync_playwright = pytest.importorskip("playwright.sync_api").sync_playwright
    loop, dash = start_app()
    # Paused while the page loads: SwiftShader compiles its shaders on the CPU,
    # which the 1 kHz thread would otherwise share (2 cores); resumed below.
    loop.pause()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            try:
                page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
                assert page.get_by_text("Connecting...").count() == 0

                width, height = largest_canvas(page)
                assert width > 100 and height > 100, (width, height)
                page.wait_for_timeout(1_000)  # let the renderer draw a few frames
                shot = page.screenshot(path=str(tmp_path / "dashboard.png"))
                pixels = png_pixels(shot)
                assert pixels.std() > 10.0
                assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 100
                # The scene part (left of the control panel) is not blank either.
                scene = pixels[:, : pixels.shape[1] // 2]
                assert scene.std() > 5.0

                labels = page.evaluate(
                    "() => Array.from(document.querySelectorAll('label')).map(l => l.textContent)")
                missing = [label for label in SLIDER_LABELS if label not in labels]
                assert not missing, missing

                loop.resume()
                t_resumed = loop.snapshot().t
                box = slider_number_input(page, "D_d y [N s/m]")
                assert box.input_value() == "250"
                box.fill("400")
                deadline = time.monotonic() + 10.0
                while time.monotonic() < deadline:
                    if loop.snapshot().admittance.D_d[1] == 400.0:
                        break
                    time.sleep(0.05)
                np.testing.assert_allclose(loop.snapshot().admittance.D_d, [250.0, 400.0, 125.0])

                # A damping of 0 typed in the browser is refused, visibly, and reverted.
                box = slider_number_input(page, "D_d x [N s/m]")
                box.fill("0")
                page.get_by_text("D_d x [N s/m]: refused").first.wait_for(timeout=15_000)
                np.testing.assert_allclose(loop.snapshot().admittance.D_d, [250.0, 400.0, 125.0])
                assert dash.fields["D_d x [N s/m]"].handle.value == 250.0
                snap = loop.snapshot()
                assert loop.running and snap.fault is None and snap.t > t_resumed
            finally:
                browser.close()
    finally:
        dash.stop()
        loop.stop()


def write_readme_screenshot(path: str = os.path.join(ROOT, "static", "dashboard.png")) -> str:
    """The README's screenshot: section 5.3 (trajectory into the obstacle), paused in contact."""
    chromium = chromium_path()
    if chromium is None:
        raise SystemExit("Chromium not found: apt-get install chromium")
    from playwright.sync_api import sync_playwright

    loop, dash = start_app()
    loop.pause()  # while the software renderer compiles its shaders
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            try:
                page = open_page(browser, dash.url)
                dismiss_notifications(page)
                page.wait_for_timeout(2_000)
                loop.resume()
                # Set up through the widgets, as a user would.
                for key, value in (("preset", "Section 5.3: stiff in x-y, compliant in z"),
                                   ("scenario", "trajectory with obstacle"),
                                   ("obstacle_height", 0.2), ("obstacle_enabled", True),
                                   ("arrow_scale", 0.4)):
                    dash.fields[key].handle.value = value
                deadline = time.monotonic() + 60.0
                while time.monotonic() < deadline:
                    snap = loop.snapshot()
                    if snap.in_contact and snap.contact_force[2] > 40.0:
                        break
                    time.sleep(0.005)
                loop.pause()
                time.sleep(3.0)  # let the software renderer catch up
                page.screenshot(path=path)
            finally:
                browser.close()
    finally:
        dash.stop()
        loop.stop()
    return path


if __name__ == "__main__":
    print(write_readme_screenshot(*sys.argv[1:2]))
