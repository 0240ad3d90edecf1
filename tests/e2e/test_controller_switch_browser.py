"""Switching the control law from the dashboard in a real browser (Debian's
chromium, playwright), while the mouse holds the arm and while it drags it.

The mouse grabs the drag gizmo's z arrow where the page's own camera puts it
on the screen (projected in the page, ``GIZMO_SCREEN_JS``) and keeps its
button down; the law is switched with its key (``CONTROLLER_HOTKEYS``), as a
user holding the mouse does: the menu would need the mouse. The drag spring
is set soft (50 N/m) first, so that one mouse move drags the arm for seconds
(time constant (D_d + drag damping) / spring) and the key can be pressed
while the tool is seen moving, however slow the page. "Motion at the switch"
is the tool's largest distance, over the 0.1 s after the law took over
(``Simulation.controller_started_at``), from the straight line that fits its
path over the 0.1 s before: 0 for a tool that keeps doing what it did. The
page's Controller folder is saved as the docs' screenshot
(``static/controller_selector.png``).
"""

from __future__ import annotations

import io
import os
import re

import numpy as np
import pytest

from app.choices import DASHBOARD_RENDERING
from app.dashboard.controller_panel import CONTROLLER_HOTKEYS
from app.runtime.record import CONTROLLER_INDEX
from benchmarks.browser_bench.page import slider_number_input
from tests.test_controller_panel import viser_ran_its_callbacks
from tests.e2e.test_browser import (ROOT, TEST_SCALE, TEST_VIEWPORT, dismiss_notifications,
                                    live_session, open_page, start_app, wait_until)

#: The issue's bound on the tool's motion at a switch [m].
SWITCH_MOTION = 5e-3
#: The soft drag spring [N/m] (the slider's minimum).
DRAG_SPRING = 50.0
#: A tool faster than this [m/s] is being dragged (a held one, ``held_still``,
#: rests below 1.7 mm/s).
DRAGGED_SPEED = 3e-3
SCREENSHOT = os.path.join(ROOT, "static", "controller_selector.png")

#: Screen position [px] of a point given in the gizmo's frame [m], or null
#: before the page has a camera and the gizmo.
GIZMO_SCREEN_JS = """(local) => {
  const m = window.__viserMutable; const o = m && m.nodeRefFromName['/drag'];
  if (!o || !m.camera || !m.canvas) return null;
  const p = o.position.clone().set(local[0], local[1], local[2]);
  o.localToWorld(p); p.project(m.camera);
  const r = m.canvas.getBoundingClientRect();
  return [r.left + (p.x + 1) / 2 * r.width, r.top + (1 - p.y) / 2 * r.height];
}"""


@pytest.fixture()
def live(browser):
    """``test_browser.live_session`` of the dashboard as ``vdc-lab`` opens it."""
    yield from live_session(browser, lambda: start_app(DASHBOARD_RENDERING))


def sim_time_passes(loop, seconds: float) -> None:
    t = loop.snapshot().t
    wait_until(lambda: loop.snapshot().t >= t + seconds, what=f"{seconds} s of simulated time")


def gizmo_delivered(page, dash) -> bool:
    """The server has the gizmo pose the page shows (the page has sent its
    last drag update: a loaded page can stall between mouse moves)."""
    shown = page.evaluate("() => window.__viserMutable.nodePoseData['/drag'].position")
    return bool(np.allclose(shown, dash.gizmo.position, atol=1e-6))


def held_still(loop) -> bool:
    """The tool moved less than 0.5 mm over the last 0.3 s of simulated time
    (the page has delivered the last mouse move, the spring has settled)."""
    h = loop.history(0.3)
    return len(h["t"]) >= 25 and float(np.ptp(h["x"], axis=0).max()) < 5e-4


def motion_at_switch(loop) -> tuple[float, float]:
    """The tool's largest distance [m] from the straight-line continuation
    of its path over 0.1 s after the law took over (module docstring), and
    its speed on that line [m/s]."""
    t0 = loop.sim.controller_started_at
    sim_time_passes(loop, 0.15)
    h = loop.history(loop.config.history_seconds)
    t, x = h["t"], h["x"]
    before, after = (t >= t0 - 0.1) & (t < t0), (t >= t0) & (t <= t0 + 0.1)
    assert before.sum() >= 8 and after.sum() >= 8, (t0, t[0], t[-1])
    fit = np.polynomial.polynomial.polyfit(t[before] - t0, x[before], 1)  # (2, 3)
    line = fit[0] + np.outer(t[after] - t0, fit[1])
    return float(np.linalg.norm(x[after] - line, axis=1).max()), float(np.linalg.norm(fit[1]))


def tool_speed(loop, seconds: float = 0.05) -> float:
    """The tool's mean speed [m/s] over the last ``seconds`` of simulated time."""
    h = loop.history(seconds)
    return float(np.linalg.norm(h["x"][-1] - h["x"][0]) / max(np.ptp(h["t"]), 1e-3))


def panel_screenshot(page) -> None:
    """The docs' picture: the dashboard's panel, the Controller folder on top."""
    page.get_by_text("Controller", exact=True).first.scroll_into_view_if_needed()
    page.screenshot(path=SCREENSHOT)


def recent_path(loop) -> list:
    """(t - t_switch, tool position [mm]) over 0.2 s around the switch, for a failure's message."""
    t0 = loop.sim.controller_started_at
    h = loop.history(loop.config.history_seconds)
    keep = np.abs(h["t"] - t0) < 0.2
    return [(round(float(t - t0), 3), np.round(1e3 * x, 1).tolist())
            for t, x in zip(h["t"][keep][::2], h["x"][keep][::2])]


def press_law_key(page, loop, name: str) -> None:
    """Press law ``name``'s key (the mouse stays where it is), and wait until the loop runs it."""
    page.keyboard.press(CONTROLLER_HOTKEYS[name])
    wait_until(lambda: loop.snapshot().controller == name, what=f"the loop to run {name}")


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason="the drag half can miss its precondition under load: in 1 of 7 "
                   "runs (load 17-19) the key reached the loop after the dragged tool had come to "
                   "rest (0.3 mm/s at the switch); every switch measured stayed under 0.6 mm, no fault")
def test_switching_the_law_in_the_browser_while_the_mouse_holds_and_drags_the_arm(live):
    loop, dash, browser = live
    page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    dismiss_notifications(page)
    page.get_by_text("Controller", exact=True).first.wait_for()
    page.get_by_text(f"controller: {loop.snapshot().controller}").first.wait_for()
    slider_number_input(page, "Drag spring [N/m]").fill(str(int(DRAG_SPRING)))
    wait_until(lambda: dash.fields["drag_stiffness"].good == DRAG_SPRING, what="the soft drag spring")
    loop.resume()
    wait_until(lambda: page.evaluate(GIZMO_SCREEN_JS, [0.0, 0.0, 0.08]) is not None,
               what="the gizmo on the page")
    page.mouse.click(5, 5)  # the keys go to the page, not to the number box
    start = loop.snapshot().tool_position.copy()
    x, y = page.evaluate(GIZMO_SCREEN_JS, [0.0, 0.0, 0.08])  # on the z arrow
    page.mouse.move(x, y)
    page.mouse.down()
    try:
        for k in range(1, 16):  # lift the tool: the page moves the gizmo, the spring the arm
            page.mouse.move(x, y - 3 * k)
        wait_until(lambda: loop.snapshot().dragging, what="the drag to reach the loop")
        wait_until(lambda: loop.snapshot().tool_position[2] - start[2] > 0.01,
                   what="the held tool to rise")
        wait_until(lambda: gizmo_delivered(page, dash) and held_still(loop),
                   what="the last mouse move to reach the loop and the held tool to rest")
        target = np.array(dash.gizmo.position, dtype=float)
        press_law_key(page, loop, "vdc_rigid")
        held, speed = motion_at_switch(loop)
        snap = loop.snapshot()
        assert snap.dragging and snap.fault is None, snap.fault
        panel_screenshot(page)
        moved = np.array(dash.gizmo.position, dtype=float) - target
        assert held < SWITCH_MOTION, (held, "gizmo moved by", moved, recent_path(loop))
        assert speed < DRAGGED_SPEED, ("not held still at the switch", speed)
        print(f"held: {1e3 * held:.2f} mm at the switch, tool at {1e3 * speed:.1f} mm/s")
        page.get_by_text("controller: vdc_rigid").first.wait_for()

        # Now drag: one move of the mouse, and the key while the arm follows it.
        page.mouse.move(x, y - 105)
        wait_until(lambda: tool_speed(loop) > 7 * DRAGGED_SPEED, what="the dragged tool to move")
        press_law_key(page, loop, "vdc")
        dragged, speed = motion_at_switch(loop)
        snap = loop.snapshot()
        assert snap.dragging and snap.fault is None, snap.fault
        assert speed > DRAGGED_SPEED, ("the tool had come to rest before the switch", speed)
        assert dragged < SWITCH_MOTION, (dragged, speed, recent_path(loop))
        print(f"dragged: {1e3 * dragged:.2f} mm at the switch, tool at {1e3 * speed:.1f} mm/s")
        page.get_by_text(re.compile("controller: vdc ·")).first.wait_for()
    finally:
        page.mouse.up()
    assert np.linalg.norm(loop.snapshot().tool_position - start) > 0.01  # the mouse moved the arm
    assert loop.running and loop.snapshot().fault is None


def laws_since(loop, t: float) -> list[str]:
    """The laws the loop ran since simulated time ``t`` [s], in order (no repeats),
    from its full-rate record."""
    rec = np.load(io.BytesIO(loop.record(min(loop.snapshot().t - t + 0.1, 30.0))))
    names = {i: name for name, i in CONTROLLER_INDEX.items()}
    runs = [names[c] for c in rec["controller"][rec["t"] >= t]]
    return [c for i, c in enumerate(runs) if i == 0 or c != runs[i - 1]]


# Slow (56-191 s at load 7-27) and not a witness of the echo fix: it passed once without
# it too, the race being rare in a real browser; tests/test_controller_panel.py forces it.
@pytest.mark.slow
def test_a_second_law_key_pressed_at_once_is_the_law_that_runs_and_its_refusals_reach_the_page(live):
    loop, dash, browser = live
    page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    dismiss_notifications(page)
    page.get_by_text("controller: vdc ·").first.wait_for()
    loop.resume()
    page.mouse.click(5, 5)
    t_keys = loop.snapshot().t
    page.keyboard.press(CONTROLLER_HOTKEYS["vdc_rigid"])
    page.keyboard.press(CONTROLLER_HOTKEYS["vdc"])  # while vdc_rigid is being built
    wait_until(lambda: loop.sim.controller_started_at > t_keys and loop.snapshot().controller == "vdc"
               and laws_since(loop, t_keys) == ["vdc", "vdc_rigid", "vdc"],
               what="the loop to run vdc_rigid, then vdc")
    viser_ran_its_callbacks(dash)  # the menu's callbacks of both keys have run
    sim_time_passes(loop, 0.05)  # and what they posted has been applied
    assert laws_since(loop, t_keys) == ["vdc", "vdc_rigid", "vdc"], laws_since(loop, t_keys)
    page.get_by_text("controller: vdc ·").first.wait_for()
    # An M_d z outside vdc's envelope, typed in the page, is refused there with the envelope's reason.
    outside = loop.snapshot().admittance.replace(M_d=[*loop.snapshot().admittance.M_d[:2], 62.5])
    reason = loop.envelope.verdict(outside).reason
    slider_number_input(page, "M_d z [kg]").fill("62.5")
    wait_until(lambda: (page.get_by_text(reason).count() > 0
                        or loop.snapshot().admittance.M_d[2] == 62.5),
               what="the M_d z typed to be refused or taken")
    assert loop.snapshot().admittance.M_d[2] == 12.5 and loop.snapshot().controller == "vdc"
    page.get_by_text(re.compile("refused: M_d z")).first.wait_for()
    assert loop.running and loop.snapshot().fault is None
