"""The dashboard of the FR3 and of the UR5 in a real browser (Debian's
chromium, playwright), started by the real command ``vdc-lab --robot NAME``.

For each arm: the page holds one frame per published link of that arm and
every mesh of its URDF, with as many vertices as the dashboard loaded
(three.js's own buffers, counted in the page); the mouse then grabs the drag
gizmo's z arrow where the page's camera puts it (``GIZMO_SCREEN_JS``) and
lifts it, and the tool frame the page shows rises. The test saves the page in its
own temporary folder; run as a script, it is saved as the docs' screenshot of that
arm (``static/dashboard_<robot>.png``, shown on ``docs/robots.md``), so that a test
run never rewrites a tracked file.

Both arms are served with their own default rendering, the paper's
(``app.choices.dashboard_rendering``): under the compensated rendering the FR3
trips the stability watch by itself, untouched, at t = 7.5 s of simulated time
(20-80 Hz tool velocity 504 mm/s RMS, then the safe hold, which ignores a
drag), measured headless with ``ControlLoop(dashboard_loop_config(realtime=False,
robot="fr3", rendering="compensated")).run_ticks``.

Run as a script to refresh the screenshots without the test's asserts::

    uv run python tests/e2e/test_robots_browser.py      # both arms
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import numpy as np
import pytest

from tests.e2e.test_browser import (ROOT, TEST_SCALE, TEST_VIEWPORT, chromium_path,
                                    dismiss_notifications, open_page, wait_until)
from tests.e2e.test_controller_switch_browser import GIZMO_SCREEN_JS

#: The docs' screenshot of each arm.
SCREENSHOT = os.path.join(ROOT, "static", "dashboard_{robot}.png")
#: Extra ``vdc-lab`` options per arm (module docstring).
OPTIONS = {"fr3": (), "ur5": ()}
#: How far [m] the dragged tool must rise on the page.
LIFT = 0.01

#: Per ``/robot/<link>/<mesh>`` node of the page: its vertex count (three.js buffers).
PAGE_MESHES_JS = """() => {
  const m = window.__viserMutable; const out = {};
  for (const [k, o] of Object.entries(m.nodeRefFromName)) {
    if (!/^\\/robot\\/[^/]+\\/./.test(k) || !o) continue;
    let n = 0;
    o.traverse((c) => { const p = c.geometry && c.geometry.attributes.position;
                        if (p) n += p.count; });
    out[k] = n;
  }
  return out;
}"""
#: Names of the page's ``/robot/<link>`` frames.
PAGE_FRAMES_JS = """() => Object.keys(window.__viserSceneTree.getState())
  .filter(k => /^\\/robot\\/[^/]+$/.test(k)).map(k => k.slice(7))"""
#: Position [m] of the tool frame as the page holds it.
PAGE_TOOL_JS = "() => window.__viserMutable.nodePoseData['/tool'].position"


class Served:
    """``vdc-lab --robot NAME`` in a subprocess on a free port; ``url`` once it prints it."""

    def __init__(self, robot: str) -> None:
        command = os.path.join(os.path.dirname(sys.executable), "vdc-lab")
        self.lines: list[str] = []
        self.proc = subprocess.Popen(
            [command, "--robot", robot, "--port", "0", "--no-realtime", *OPTIONS[robot]],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        threading.Thread(target=self._read, daemon=True).start()
        wait_until(lambda: self.url is not None or self.proc.poll() is not None,
                   what=f"vdc-lab --robot {robot} to serve")
        assert self.proc.poll() is None, "".join(self.lines)

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)

    @property
    def url(self) -> str | None:
        for line in self.lines:
            if line.startswith("vdc-lab dashboard: "):
                return line.split(": ", 1)[1].strip()
        return None

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def expected_meshes(robot: str) -> dict[str, int]:
    """``/robot/<anchor>/<name>`` -> vertex count of every mesh the dashboard loads."""
    from app.dashboard.meshes import load_visuals

    return {f"/robot/{m.anchor}/{m.name}": len(m.vertices) for m in load_visuals(robot)}


def drag_tool_up(page) -> tuple[np.ndarray, np.ndarray]:
    """Hold the gizmo's z arrow with the mouse and lift it until the page's
    tool frame has risen by ``LIFT``; (tool before, tool after) [m]."""
    wait_until(lambda: page.evaluate(GIZMO_SCREEN_JS, [0.0, 0.0, 0.08]) is not None,
               what="the gizmo on the page")
    start = np.array(page.evaluate(PAGE_TOOL_JS), dtype=float)
    x, y = page.evaluate(GIZMO_SCREEN_JS, [0.0, 0.0, 0.08])  # on the z arrow
    page.mouse.move(x, y)
    page.mouse.down()
    try:
        # The page moves the gizmo, the loop's spring the arm. Five moves of 12 px: each
        # move waits for a frame, and a software-rendered frame of a whole arm's meshes
        # takes seconds on a loaded machine.
        for k in range(1, 6):
            page.mouse.move(x, y - 12 * k)
        wait_until(lambda: page.evaluate(PAGE_TOOL_JS)[2] - start[2] > LIFT,
                   what="the tool on the page to rise")
    finally:
        page.mouse.up()
    return start, np.array(page.evaluate(PAGE_TOOL_JS), dtype=float)


def exercise(robot: str, browser, screenshot: str | None = None) -> dict:
    """Serve ``robot``, open the page, read its frames and meshes, drag the tool up."""
    served = Served(robot)
    try:
        page = open_page(browser, served.url, TEST_VIEWPORT, TEST_SCALE)
        dismiss_notifications(page)
        want = expected_meshes(robot)
        wait_until(lambda: page.evaluate(PAGE_MESHES_JS) == want,
                   what=f"every mesh of the {robot} on the page")
        frames = set(page.evaluate(PAGE_FRAMES_JS))
        start, end = drag_tool_up(page)
        if screenshot is not None:
            page.screenshot(path=screenshot)
        return {"frames": frames, "meshes": page.evaluate(PAGE_MESHES_JS), "want": want,
                "start": start, "end": end, "alive": served.proc.poll() is None}
    finally:
        served.stop()


# The UR5 (six joints, its frames turned) in the default suite; the FR3 with
# `uv run pytest -m slow` (158 s on a loaded machine, beyond the CI budget).
@pytest.mark.parametrize("robot", [pytest.param("fr3", marks=pytest.mark.slow), "ur5"])
def test_vdc_lab_robot_draws_that_arm_and_a_mouse_drag_moves_its_tool(robot, browser, tmp_path):
    from app.dashboard.meshes import anchor_links

    seen = exercise(robot, browser, str(tmp_path / f"dashboard_{robot}.png"))
    assert seen["frames"] == set(anchor_links(robot)), "one frame per link of this arm"
    assert seen["meshes"] == seen["want"] and len(seen["want"]) >= 20, "every mesh, every vertex"
    assert seen["end"][2] - seen["start"][2] > LIFT, (seen["start"], seen["end"])
    assert seen["alive"], "the command still serves after the drag"
    assert (tmp_path / f"dashboard_{robot}.png").stat().st_size > 10_000, "the page was saved"


if __name__ == "__main__":
    from playwright.sync_api import sync_playwright

    from benchmarks.browser_bench.page import CHROMIUM_ARGS

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
        for name in sys.argv[1:] or ["fr3", "ur5"]:
            exercise(name, b, SCREENSHOT.format(robot=name))
            print(SCREENSHOT.format(robot=name))
        b.close()
