"""What one frame of the dashboard costs SwiftShader, per chromium setting of the browser tests.

The real-browser tests (``tests/e2e/``) draw the scene in software, and every
playwright action (a click's "stable" check, a scroll) waits for frames. For
each setting, on one paused dashboard (``tests.e2e.test_browser.start_app``):
a fresh chromium opens the page at the tests' viewport, and over ``--window``
seconds (from ``SETTLE_S`` after the arm arrived) the page's animation frames and the CPU seconds of every chromium
process are counted; then one trial click and one scroll are timed. The
settings: the docs' chromium (``CHROMIUM_ARGS``, 4x MSAA, the canvas at a pixel
ratio of 1 whatever the device scale), without multisampling
(``TEST_CHROMIUM_ARGS``), with viser's ``fixedDpr`` at the tests' scale, and
both (what the tests run)::

    uv run python -m benchmarks.browser_frame_cost --json static/report/browser_frame_cost.json

A measurement, not a test: its figures depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import glob
import os
import time

from benchmarks.output import report

#: Counts the page's animation frames (``window.__frames``), installed before viser's scripts.
_COUNT_FRAMES = """
window.__frames = 0;
const raf = window.requestAnimationFrame.bind(window);
window.requestAnimationFrame = (cb) => raf((t) => { window.__frames++; cb(t); });
"""

#: True once a mesh of the arm is on the page (as ``open_page`` waits for).
ROBOT_ARRIVED_JS = ("() => window.__viserSceneTree && Object.keys(window.__viserSceneTree.getState())"
                    ".some(k => /^\\/robot\\/[^/]+\\/./.test(k))")


def chromium_cpu_seconds() -> float:
    """CPU seconds [s] of every chromium process below this one."""
    tick = os.sysconf("SC_CLK_TCK")
    children: dict[int, list[tuple[int, str, list[str]]]] = {}
    for stat in glob.glob("/proc/[0-9]*/stat"):
        try:
            raw = open(stat).read()
        except OSError:
            continue
        name = raw.split("(", 1)[1].rsplit(")", 1)[0]
        fields = raw.rsplit(")", 1)[1].split()
        children.setdefault(int(fields[1]), []).append((int(stat.split("/")[2]), name, fields))
    total, todo = 0.0, [os.getpid()]
    while todo:
        for pid, name, fields in children.get(todo.pop(), []):
            if "chrom" in name:
                total += (int(fields[11]) + int(fields[12])) / tick
            todo.append(pid)
    return total


def measure(p, url: str, args: list[str], dpr: bool, window_s: float) -> dict:
    """One setting's figures (module docstring)."""
    from benchmarks.browser_bench.page import PAGE_TIMEOUT_MS, SETTLE_S
    from tests.e2e.test_browser import (TEST_SCALE, TEST_VIEWPORT, chromium_path,
                                        dismiss_notifications, with_scene_pixel_ratio)

    browser = p.chromium.launch(executable_path=chromium_path(), args=args)
    try:
        context = browser.new_context(viewport=TEST_VIEWPORT, device_scale_factor=TEST_SCALE)
        context.add_init_script(_COUNT_FRAMES)
        page = context.new_page()
        page.set_default_timeout(PAGE_TIMEOUT_MS)
        t0 = time.monotonic()
        page.goto(with_scene_pixel_ratio(url, TEST_SCALE) if dpr else url)
        page.get_by_text("Connected", exact=True).first.wait_for()
        page.wait_for_function(ROBOT_ARRIVED_JS)
        opened = time.monotonic() - t0
        dismiss_notifications(page)
        time.sleep(SETTLE_S)  # the first frames compile the shaders: not counted
        frames0, cpu0, t0 = page.evaluate("() => window.__frames"), chromium_cpu_seconds(), time.monotonic()
        time.sleep(window_s)
        frames, cpu = page.evaluate("() => window.__frames") - frames0, chromium_cpu_seconds() - cpu0
        elapsed = time.monotonic() - t0
        t0 = time.monotonic()
        page.get_by_role("button", name="Zero the F/T sensor").click(trial=True)
        click = time.monotonic() - t0
        t0 = time.monotonic()
        page.get_by_text("Stability watch").first.scroll_into_view_if_needed()
        scroll = time.monotonic() - t0
        canvas = page.evaluate("() => Array.from(document.querySelectorAll('canvas'))"
                               ".map(c => [c.width, c.height]).sort((a, b) => b[0] * b[1] - a[0] * a[1])[0]")
        return {"canvas_px": canvas, "open_s": opened, "frames_per_s": frames / elapsed,
                "chromium_cores": cpu / elapsed, "cpu_s_per_frame": cpu / max(frames, 1),
                "trial_click_s": click, "scroll_s": scroll, "load_average": os.getloadavg()[0]}
    finally:
        browser.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--window", type=float, default=10.0, help="counting window per setting [s]")
    parser.add_argument("--json", help="also write the figures here")
    opts = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    from benchmarks.browser_bench.page import CHROMIUM_ARGS
    from tests.e2e.conftest import TEST_CHROMIUM_ARGS
    from tests.e2e.test_browser import start_app

    settings = {"docs' chromium": (CHROMIUM_ARGS, False), "no MSAA": (TEST_CHROMIUM_ARGS, False),
                "fixedDpr": (CHROMIUM_ARGS, True), "no MSAA + fixedDpr (the tests')": (TEST_CHROMIUM_ARGS, True)}
    loop, dash = start_app()
    loop.pause()
    try:
        with sync_playwright() as p:
            result = {name: measure(p, dash.url, args, dpr, opts.window)
                      for name, (args, dpr) in settings.items()}
    finally:
        dash.stop()
        loop.stop()
    lines = [f"{name}: canvas {r['canvas_px']}, {r['cpu_s_per_frame']:.2f} CPU s a frame, "
             f"{r['frames_per_s']:.2f} frames/s, trial click {r['trial_click_s']:.1f} s, "
             f"scroll {r['scroll_s']:.1f} s, load {r['load_average']:.1f}" for name, r in result.items()]
    return report("\n".join(lines), result, opts.json)


if __name__ == "__main__":
    raise SystemExit(main())
