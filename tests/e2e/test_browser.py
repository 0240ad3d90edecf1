"""The dashboard in a real browser: Debian's chromium driven by playwright.

Needs ``/usr/bin/chromium`` (``apt-get install chromium``; ``.ci/run`` does
it) and the ``playwright`` Python package; playwright's own browser
download is not used.  Without chromium the test is skipped.

Run as a script to refresh the README's screenshot::

    uv run python tests/e2e/test_browser.py          # writes static/dashboard.png
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import time
from urllib.parse import parse_qsl, urlencode, urlsplit, urlunsplit

import numpy as np
import pytest

# Shared with the browser bench (benchmarks/browser_bench/page.py).
from benchmarks.browser_bench.page import (  # noqa: F401
    CHROMIUM_ARGS, VIEWPORT, chromium_path, dismiss_notifications, slider_number_input,
)
from benchmarks.browser_bench.page import open_page as open_dashboard  # waits bounded by PAGE_TIMEOUT_MS

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# The test renders fewer pixels: SwiftShader draws on the CPU, next to the 1 kHz loop.
TEST_VIEWPORT = {"width": 1100, "height": 750}
TEST_SCALE = 0.5
SLIDER_LABELS = [
    f"{name} {axis} {unit}"
    for name, unit in (("M_d", "[kg]"), ("D_d", "[N s/m]"), ("K_d", "[N/m]"))
    for axis in "xyz"
] + ["M_rot [kg m²]", "D_rot [N m s/rad]", "K_rot [N m/rad]"]


def with_scene_pixel_ratio(url: str, scale: float) -> str:
    """``url`` asking viser to draw its 3-D canvas at ``scale`` device pixels per CSS pixel
    (its ``fixedDpr`` setting; any other query, the token included, kept)."""
    parts = urlsplit(url)
    query = [(k, v) for k, v in parse_qsl(parts.query, keep_blank_values=True) if k != "fixedDpr"]
    return urlunsplit(parts._replace(query=urlencode([*query, ("fixedDpr", f"{scale:g}")])))


def open_page(browser, url: str, viewport=VIEWPORT, scale: float = 1.0):
    """``benchmarks.browser_bench.page.open_page`` with the scene drawn at ``scale`` as well.

    A ``device_scale_factor`` below 1 shrinks the page but not viser's canvas:
    react-three-fiber clamps its pixel ratio to at least 1, so the 1100 x 750
    test page drew its scene at 1100 x 750 pixels; ``fixedDpr`` draws it at
    550 x 375, a quarter of SwiftShader's work per frame."""
    return open_dashboard(browser, url if scale == 1.0 else with_scene_pixel_ratio(url, scale),
                          viewport, scale)


def start_app(rendering: str = "paper"):
    """The real control loop on its thread (with ``vdc-lab``'s settings but
    normal scheduling, the admittance rendered as ``rendering``) and the
    dashboard on a free port."""
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    from app.dashboard import Dashboard, dashboard_loop_config
    from app.runtime.loop import ControlLoop

    # Without real-time scheduling: root gets SCHED_FIFO, and a FIFO loop (with
    # its FIFO companion threads) of this or another job on the shared 2 cores
    # starved chromium's renderer for minutes (a fill or click timed out at
    # 300 s). Real-time scheduling is tested in tests/test_loop.py.
    loop = ControlLoop(dashboard_loop_config(realtime=False, rendering=rendering))
    loop.start()
    dash = Dashboard(loop, port=0)
    dash.start()
    return loop, dash


#: Every wait of these tests polls for what it checks; this only bounds a
#: failure [s] (a shared machine and a software renderer can be very slow).
WAIT_S = 300.0


def page_link_poses(page) -> dict[str, tuple[list, list]]:
    """(wxyz, position) of every ``/robot/<link>`` frame as the page's scene holds it."""
    return page.evaluate(
        "() => { const d = window.__viserMutable.nodePoseData; const out = {};"
        " for (const k of Object.keys(d)) if (/^\\/robot\\/[^/]+$/.test(k) && d[k])"
        " out[k.slice(7)] = [d[k].wxyz, d[k].position]; return out; }")


def poses_match(page, snap, atol: float = 1e-6, robot: str = "gen3") -> bool:
    """The page shows the arm (``robot``) of ``snap``: every link's position and rotation
    (the page's quaternion turned into a matrix by scipy, an independent reference)."""
    from scipy.spatial.transform import Rotation

    from app.dashboard.meshes import anchor_links

    shown = page_link_poses(page)
    anchors = anchor_links(robot)
    if set(shown) != set(anchors):
        return False
    for name, T in zip(anchors, snap.link_poses):
        wxyz, position = shown[name]
        R = Rotation.from_quat([*wxyz[1:], wxyz[0]]).as_matrix()
        if not (np.allclose(position, T[:3, 3], atol=atol) and np.allclose(R, T[:3, :3], atol=atol)):
            return False
    return True


def wait_until(condition, timeout: float = WAIT_S, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def largest_canvas(page) -> tuple[int, int]:
    return tuple(page.evaluate(
        "() => Array.from(document.querySelectorAll('canvas'))"
        ".map(c => [c.width, c.height]).sort((a, b) => b[0] * b[1] - a[0] * a[1])[0] || [0, 0]"
    ))


def png_pixels(data: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def live_session(browser, make_app=start_app):
    """The body of a ``live`` fixture: the app of ``make_app()`` with its loop
    paused (SwiftShader compiles its shaders on the CPU while a page loads,
    which the 1 kHz thread would otherwise share on 2 cores), and ``browser``
    (the ``browser`` fixture's shared chromium, tests/e2e/conftest.py) to open
    pages in; the app is stopped at the end."""
    loop, dash = make_app()
    loop.pause()
    try:
        yield loop, dash, browser
    finally:
        dash.stop()
        loop.stop()


@pytest.fixture()
def live(browser):
    """``live_session`` of the default app."""
    yield from live_session(browser)


def test_dashboard_connects_renders_and_a_browser_slider_change_reaches_the_controller(live, tmp_path):
    loop, dash, browser = live
    page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    assert page.get_by_text("Connecting...").count() == 0

    width, height = largest_canvas(page)
    assert width > 100 and height > 100, (width, height)
    # The scene is drawn at TEST_SCALE (open_page's fixedDpr), not at the clamped 1.
    css_width = page.evaluate("() => Math.max(...Array.from(document.querySelectorAll('canvas'))"
                              ".map(c => c.clientWidth))")
    assert width == pytest.approx(css_width * TEST_SCALE, abs=1), (width, css_width)
    shots = []

    def drawn() -> bool:
        """A screenshot with the panel and the scene (left of the panel) drawn."""
        shot = png_pixels(page.screenshot(path=str(tmp_path / "dashboard.png")))
        shots.append(shot)
        scene = shot[:, : shot.shape[1] // 2]
        return shot.std() > 10.0 and scene.std() > 5.0

    # The software renderer draws its first frames when it can: wait for them.
    wait_until(drawn, what="the page to draw its panel and its scene")
    assert len(np.unique(shots[-1].reshape(-1, 3), axis=0)) > 100

    labels = page.evaluate(
        "() => Array.from(document.querySelectorAll('label')).map(l => l.textContent)")
    missing = [label for label in SLIDER_LABELS if label not in labels]
    assert not missing, missing

    loop.resume()
    t_resumed = loop.snapshot().t
    box = slider_number_input(page, "D_d y [N s/m]")
    assert box.input_value() == "250"
    box.fill("400")
    wait_until(lambda: loop.snapshot().admittance.D_d[1] == 400.0, what="D_d y = 400")
    np.testing.assert_allclose(loop.snapshot().admittance.D_d, [250.0, 400.0, 125.0])

    # A damping of 0 typed in the browser is refused, visibly, and reverted.
    box = slider_number_input(page, "D_d x [N s/m]")
    box.fill("0")
    page.get_by_text("D_d x [N s/m]: refused").first.wait_for()
    np.testing.assert_allclose(loop.snapshot().admittance.D_d, [250.0, 400.0, 125.0])
    wait_until(lambda: box.input_value() == "250", what="the box to show the kept 250")
    snap = loop.snapshot()
    assert loop.running and snap.fault is None and snap.t > t_resumed


def test_a_second_browser_sees_the_same_arm_and_closing_it_leaves_the_first_working(
        live, launch_browser):
    loop, dash, first_browser = live
    second_browser = launch_browser()  # a chromium process of its own, closed below
    first = open_page(first_browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    second = open_page(second_browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    # Move the arm somewhere else than its start, then hold it still.
    start = loop.snapshot().link_poses[-1][:3, 3].copy()
    loop.resume()
    loop.set_drag_target(loop.snapshot().tool_position + [0.0, 0.06, 0.03])
    # Wait for the motion itself: the loop's clock may already be past any
    # time (the fixture's loop ran in the test before), and the posted drag
    # target takes effect between ticks.
    wait_until(lambda: np.linalg.norm(loop.snapshot().link_poses[-1][:3, 3] - start) > 0.01,
               what="the dragged arm to move")
    loop.set_drag_target(None)
    loop.pause()
    wait_until(lambda: loop.snapshot().paused, what="the paused loop's last snapshot")
    snap = loop.snapshot()
    assert np.linalg.norm(snap.link_poses[-1][:3, 3] - start) > 0.005, "the arm moved"
    for page, who in ((first, "first"), (second, "second")):
        wait_until(lambda: poses_match(page, snap), what=f"the {who} browser's arm")
    loop.resume()
    # A value set in the first browser shows in the second.
    slider_number_input(first, "D_d y [N s/m]").fill("400")
    wait_until(lambda: loop.snapshot().admittance.D_d[1] == 400.0, what="D_d y = 400")
    wait_until(lambda: slider_number_input(second, "D_d y [N s/m]").input_value() == "400",
               what="the second browser's D_d y")
    second_browser.close()
    # The first browser still drives the loop.
    t_closed = loop.snapshot().t
    slider_number_input(first, "D_d y [N s/m]").fill("300")
    wait_until(lambda: loop.snapshot().admittance.D_d[1] == 300.0, what="D_d y = 300")
    wait_until(lambda: loop.snapshot().t > t_closed + 0.2, what="the loop to keep ticking")
    wait_until(lambda: len(dash.server.get_clients()) == 1, what="the server to drop the second")
    assert first.get_by_text("Connected", exact=True).count() >= 1
    assert loop.running and loop.snapshot().fault is None
    wait_until(lambda: poses_match(first, loop.snapshot(), atol=5e-3),
               what="the first browser to follow the arm")


@contextlib.contextmanager
def docs_page(make_app=start_app):
    """(loop, dash, page): a full-size page on ``make_app()``'s dashboard for the docs'
    screenshots, the loop paused (resume it once the page is up: the software renderer
    compiles its shaders first); all closed at the end."""
    chromium = chromium_path()
    if chromium is None:
        raise SystemExit("Chromium not found: apt-get install chromium")
    from playwright.sync_api import sync_playwright

    loop, dash = make_app()
    loop.pause()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            try:
                page = open_page(browser, dash.url)
                dismiss_notifications(page)
                yield loop, dash, page
            finally:
                browser.close()
    finally:
        dash.stop()
        loop.stop()


def write_readme_screenshot(path: str = os.path.join(ROOT, "static", "dashboard.png")) -> str:
    """The README's screenshot: section 5.3 (trajectory into the obstacle), paused in contact."""
    with docs_page() as (loop, dash, page):
        page.wait_for_timeout(2_000)
        loop.resume()
        # Set up through the widgets, as a user would (``Widgets.choose``: a
        # handle assignment can be put back while the last one's callback runs).
        for key, value in (("preset", "Section 5.3: stiff in x-y, compliant in z"),
                           ("scenario", "trajectory with obstacle"),
                           ("obstacle_height", 0.2), ("obstacle_enabled", True),
                           ("arrow_scale", 0.4)):
            dash.widgets.choose(key, value)
            assert dash.fields[key].good == value, dash.widgets.recent_error()
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            snap = loop.snapshot()
            if snap.in_contact and snap.contact_force[2] > 40.0:
                break
            time.sleep(0.005)
        loop.pause()
        time.sleep(3.0)  # let the software renderer catch up
        page.screenshot(path=path)
    return path


if __name__ == "__main__":
    print(write_readme_screenshot(*sys.argv[1:2]))


def test_a_compensated_dashboard_names_its_rendering_and_a_slider_still_reaches_the_controller(
        browser):
    # `vdc-lab --rendering compensated` (app/rendering.py): the page says so,
    # and a slider change arrives in the virtual-model form.
    loop, dash = start_app("compensated")
    try:
        page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
        page.get_by_text("compensated").first.wait_for()
        slider_number_input(page, "D_d z [N s/m]").fill("200")
        wait_until(lambda: loop.snapshot().admittance.D_d[2] == 200.0, what="D_d z = 200")
        assert loop.sim.controller.admittance.params.form == "virtual_model"
    finally:
        dash.stop()
        loop.stop()
