"""Switching the control law from the dashboard in a real browser (Debian's
chromium, playwright), while the mouse holds the arm and while it drags it.

The mouse grabs the drag gizmo's z arrow where the page's own camera puts it
on the screen (projected in the page, ``GIZMO_SCREEN_JS``) and keeps its
button down; the law is switched with its key (``CONTROLLER_HOTKEYS``), as a
user holding the mouse does: the menu would need the mouse.

A drag must last through a slow page: on the loaded 2-core machine one mouse
move or page read took 2-8 s (load average 12), and a drag at the dashboard's
admittance (D_d z 125 N s/m) through the soft spring dies out within about
2.7 s of simulated time, so the tool had stopped before the key reached the
loop. The test therefore sets, in the page, the softest drag spring (50 N/m)
and a heavy D_d z (500 N s/m, inside vdc's envelope; ``benchmarks.switch_drag``
holds the drag's constants and measures it without a browser): one mouse
move then drags the tool for many seconds. While it drags, the mouse tops
the gizmo up to 20 cm ahead of the tool whenever the tool has caught up half
of it, from before the key until the loop runs the new law (its snapshot,
published after the tick's row of the record: the record then has the
switch).

Every switch is read from the loop's full-rate record (``ControlLoop.record``):
the switch tick is the first tick the new law ran. The tool's speed there is
the slope of the straight line that fits its path over the 0.1 s before;
"motion at the switch" is the tool's largest distance, over the 0.1 s after,
from that line's continuation (0 for a tool that keeps doing what it did;
the test's drag alone, with no switch, gives up to 1.1 mm, at its turns), on
a window in which the drag target did not move (``Switch.quiet``). A switch
that landed otherwise than asked (a held tool not at rest, a dragged one
slower than ``DRAGGED_SPEED``, or a mouse move inside the window) is checked
too, and the other law's key is pressed again, at most ``MAX_SWITCHES`` times.
The page's Controller folder is saved as the docs' screenshot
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
from benchmarks.switch_drag import DRAG_DAMPING, DRAG_SPRING, line_fit_figures, topped_up_target
from tests.test_controller_panel import viser_ran_its_callbacks
from tests.e2e.test_browser import (ROOT, TEST_SCALE, TEST_VIEWPORT, dismiss_notifications,
                                    live_session, open_page, start_app, wait_until)

#: The issue's bound on the tool's motion at a switch [m].
SWITCH_MOTION = 5e-3
#: A tool at the switch tick slower than this [m/s] is held still: the held
#: tool is keyed only at rest (``held_still``: under 1.7 mm/s).
HELD_SPEED = 2e-3
#: A tool at the switch tick faster than this [m/s] is being dragged. The
#: test's drag (``benchmarks.switch_drag``, its rule and constants: the mouse
#: looked at every 6 s of simulated time) moves the tool at a median 13.4
#: mm/s under vdc and 13.6 under vdc_rigid, 7.0 in the slowest 5 % of ticks
#: under either (3.7-4.0 with the mouse looked at every 10 s; the slowest
#: ticks are the turns); the held tool rests below ``HELD_SPEED``.
DRAGGED_SPEED = 3e-3
#: A change of the drag's force z in one tick [N] larger than this is a mouse
#: move (a top-up moves it by 5 N; the tool's own motion by far less).
TARGET_STEP = 0.5
#: Lifting the tool before the held switch [m of gizmo].
LIFT = 0.07
#: Switches, back and forth, before the test gives up on one landing as asked.
MAX_SWITCHES = 6
#: Mouse moves of one drag before the test gives up.
MAX_MOVES = 12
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


def tool_speed(loop, seconds: float = 0.1) -> float:
    """The tool's mean speed [m/s] over the last ``seconds`` of simulated time."""
    h = loop.history(seconds)
    return float(np.linalg.norm(h["x"][-1] - h["x"][0]) / max(np.ptp(h["t"]), 1e-3))


class Switch:
    """The first switch to law ``name`` after simulated time ``since`` [s] (the
    key's) in the loop's full-rate record.

    ``t`` [s] is the switch tick's time (the first tick ``name`` ran after
    one it did not), ``speed`` the tool's speed there [m/s], ``motion`` the
    motion at the switch [m] (module docstring), ``quiet`` whether the drag
    target stayed put over the 0.1 s either side, ``path`` (t - t_switch,
    tool position [mm]) around it for a failure's message.
    """

    def __init__(self, loop, name: str, since: float) -> None:
        sim_time_passes(loop, 0.15)  # the 0.1 s after the switch are in the record
        # The key's press returns when the page has handled its release: on a
        # loaded page seconds after the switch.
        seconds = min(loop.snapshot().t - since + 0.5, loop.config.record_seconds)
        rec = np.load(io.BytesIO(loop.record(seconds)))
        t, x = rec["t"], rec["x"]
        runs = rec["controller"] == CONTROLLER_INDEX[name]
        starts = np.flatnonzero(runs[1:] & ~runs[:-1] & (t[1:] > since)) + 1
        assert len(starts), (f"no switch to {name} in the record since {since} s", t[0], t[-1])
        k = int(starts[0])
        self.t = t0 = float(t[k])
        window = np.abs(t - t0) <= 0.1
        assert t[0] < t0 - 0.099 and t[-1] > t0 + 0.099, (t0, t[0], t[-1])
        self.speed, self.motion = line_fit_figures(t, x, k)
        self.quiet = bool(np.abs(np.diff(rec["f_human"][window, 2])).max() < TARGET_STEP)
        near = np.abs(t - t0) < 0.2
        self.path = [(round(float(ti - t0), 3), np.round(1e3 * xi, 1).tolist())
                     for ti, xi in zip(t[near][::20], x[near][::20])]

    def __str__(self) -> str:
        moved = "" if self.quiet else " (a mouse move in the window)"
        return f"{1e3 * self.motion:.2f} mm at the switch, tool at {1e3 * self.speed:.1f} mm/s{moved}"


class Mouse:
    """The mouse, button down on the gizmo's z arrow at screen (``x``, ``y``)
    [px]; ``per_metre`` [px/m] is the arrow's screen vector per metre of z."""

    def __init__(self, page, x: float, y: float, per_metre: np.ndarray) -> None:
        self.page, self.at, self.per_metre = page, np.array([x, y]), per_metre
        self.sign, self.moves = 1, 0  # +1: the tool up

    def move_gizmo(self, dz: float) -> None:
        """Move the mouse so that the gizmo moves ``dz`` [m] along z."""
        self.at = self.at + dz * self.per_metre
        size = TEST_VIEWPORT["width"], TEST_VIEWPORT["height"]
        assert all(0 < a < n for a, n in zip(self.at, size)), ("the mouse would leave the page", self.at)
        self.page.mouse.move(*self.at)


def top_up(mouse: Mouse, dash, loop, offset: float, start: float) -> bool:
    """One mouse move by ``benchmarks.switch_drag.topped_up_target``'s rule
    (the gizmo ``LEAD`` ahead of the tool along ``mouse.sign`` once the tool
    has caught up half of it; the drag turns back ``TRAVEL`` from ``start``,
    the tool's first z [m]), if it asks for one; True if the mouse moved.
    ``offset`` [m] is the gizmo's height above the held tool at rest. The
    server's gizmo is the page's once the move has returned (a drag update
    goes out at once after a pause of 50 ms)."""
    gizmo = dash.gizmo.position[2] - offset
    z, mouse.sign = topped_up_target(gizmo, loop.snapshot().tool_position[2], start, mouse.sign)
    if z == gizmo:
        return False
    assert mouse.moves < MAX_MOVES, f"{MAX_MOVES} mouse moves in one drag"
    mouse.moves += 1
    mouse.move_gizmo(z - gizmo)
    return True


def keep_dragging(mouse: Mouse, dash, loop, offset: float, start: float, done, what: str) -> None:
    """``top_up`` the drag until ``done()``."""
    wait_until(lambda: done() or (top_up(mouse, dash, loop, offset, start) and False), what=what)


def switch_back_and_forth(page, loop, laws, landed, before_key, until, what: str) -> list[Switch]:
    """Press the key of ``laws[0]``, then of ``laws[1]``, ``laws[0]``, ...
    until a switch has ``landed(switch)``, at most ``MAX_SWITCHES`` times;
    before each key ``before_key(attempt)``, after it ``until(condition,
    what)`` until the loop runs the law. Every switch is checked (no fault,
    the mouse still dragging, less than ``SWITCH_MOTION`` if the drag target
    stayed put) and printed."""
    switches = []
    for attempt in range(MAX_SWITCHES):
        name = laws[attempt % 2]
        before_key(attempt)
        since = loop.snapshot().t
        page.keyboard.press(CONTROLLER_HOTKEYS[name])
        pressed = loop.snapshot().t
        until(lambda: loop.snapshot().controller == name, f"the loop to run {name}")
        switches.append(switch := Switch(loop, name, since))
        snap = loop.snapshot()
        assert snap.dragging and snap.fault is None, snap.fault
        print(f"{what}, to {name}: {switch}; {switch.t - since:.2f} s after the key "
              f"(simulated; the press returned {pressed - since:.2f} s after it)", flush=True)
        assert not switch.quiet or switch.motion < SWITCH_MOTION, (what, name, str(switch), switch.path)
        if switch.quiet and landed(switch):
            return switches
    raise AssertionError((f"no switch of {MAX_SWITCHES} landed {what}", [str(s) for s in switches]))


def panel_screenshot(page) -> None:
    """The docs' picture: the dashboard's panel, the Controller folder on top."""
    page.get_by_text("Controller", exact=True).first.scroll_into_view_if_needed()
    page.screenshot(path=SCREENSHOT)


def grab_the_gizmo(page, dash, loop) -> Mouse:
    """Set the soft drag spring and the heavy D_d z in the page, press the
    mouse on the gizmo's z arrow."""
    dismiss_notifications(page)
    page.get_by_text("Controller", exact=True).first.wait_for()
    page.get_by_text(f"controller: {loop.snapshot().controller}").first.wait_for()
    slider_number_input(page, "Drag spring [N/m]").fill(str(int(DRAG_SPRING)))
    slider_number_input(page, "D_d z [N s/m]").fill(str(int(DRAG_DAMPING)))
    wait_until(lambda: dash.fields["drag_stiffness"].good == DRAG_SPRING
               and loop.snapshot().admittance.D_d[2] == DRAG_DAMPING,
               what="the soft drag spring and the heavy D_d z")
    loop.resume()
    wait_until(lambda: page.evaluate(GIZMO_SCREEN_JS, [0.0, 0.0, 0.08]) is not None,
               what="the gizmo on the page")
    page.mouse.click(5, 5)  # the keys go to the page, not to the number box
    base, arrow = (np.array(page.evaluate(GIZMO_SCREEN_JS, [0.0, 0.0, z])) for z in (0.0, 0.08))
    mouse = Mouse(page, *arrow, per_metre=(arrow - base) / 0.08)  # on the z arrow
    page.mouse.move(*mouse.at)
    page.mouse.down()
    return mouse


@pytest.mark.slow
def test_switching_the_law_in_the_browser_while_the_mouse_holds_and_drags_the_arm(live):
    loop, dash, browser = live
    page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    start = loop.snapshot().tool_position.copy()
    mouse = grab_the_gizmo(page, dash, loop)
    try:
        for _ in range(3):  # lift the tool: the page moves the gizmo, the spring the arm
            mouse.move_gizmo(LIFT / 3)
        wait_until(lambda: loop.snapshot().dragging, what="the drag to reach the loop")
        wait_until(lambda: loop.snapshot().tool_position[2] - start[2] > 0.01,
                   what="the held tool to rise")

        def rest(attempt: int) -> None:
            wait_until(lambda: gizmo_delivered(page, dash) and held_still(loop),
                       what="the last mouse move to reach the loop and the held tool to rest")

        held = switch_back_and_forth(page, loop, ("vdc_rigid", "vdc"),
                                     lambda sw: sw.speed < HELD_SPEED, rest,
                                     lambda done, what: wait_until(done, what=what), "held")
        page.get_by_text(re.compile(f"controller: {loop.snapshot().controller} ·")).first.wait_for()
        panel_screenshot(page)

        # Now drag, and switch while the tool moves.
        offset = float(dash.gizmo.position[2] - loop.snapshot().tool_position[2])
        print(f"the held tool is {1e3 * offset:.1f} mm below the gizmo; "
              f"{np.linalg.norm(mouse.per_metre) / 1e3:.2f} px per mm of gizmo", flush=True)

        def drag_on(attempt: int) -> None:
            mouse.moves = 0
            keep_dragging(mouse, dash, loop, offset, start[2],
                          lambda: tool_speed(loop) > 2 * DRAGGED_SPEED, "the dragged tool to move")

        laws = ("vdc", "vdc_rigid")
        if loop.snapshot().controller == "vdc":
            laws = laws[::-1]
        dragged = switch_back_and_forth(
            page, loop, laws, lambda sw: sw.speed > DRAGGED_SPEED, drag_on,
            lambda done, what: keep_dragging(mouse, dash, loop, offset, start[2], done, what), "dragged")
        page.get_by_text(re.compile(f"controller: {loop.snapshot().controller} ·")).first.wait_for()
        print(f"switches: held {len(held)}, dragged {len(dragged)}", flush=True)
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
