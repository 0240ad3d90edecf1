"""The browser side of the bench: Debian's chromium driven by playwright, in a
child process of its own (:class:`BrowserProcess`), and the page helpers it
uses (shared with the real-browser test, ``tests/e2e/test_browser.py``).

Needs ``/usr/bin/chromium`` (``apt-get install chromium``) and the
``playwright`` package (a dev dependency); playwright's own browser download
is not used.
"""

from __future__ import annotations

import math
import os
import shutil
import time

import numpy as np

from controller.errors import InvalidParameter

CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
    # WebGL without a GPU: chromium falls back to SwiftShader (software).
    "--enable-unsafe-swiftshader",
]
#: The README screenshot's size (what a user sees).
VIEWPORT = {"width": 1400, "height": 900}
#: After the page is connected, before the browser window starts [s]
#: (SwiftShader compiles its shaders, the scene arrives).
SETTLE_S = 3.0
#: The drag sweeps this part of the slider's track (1..5000 N s/m): about
#: 200..800 N s/m, around the default 250, so the arm stays well damped.
SLIDER_SPAN = (0.04, 0.16)
#: Every wait on the page [ms]: only a bound on a failure (on a loaded
#: machine a software renderer took two minutes to connect).
PAGE_TIMEOUT_MS = 300_000

_RAF_COUNTER = """() => {
  window.__benchFrames = 0;
  const count = () => { window.__benchFrames++; requestAnimationFrame(count); };
  requestAnimationFrame(count);
}"""


def chromium_path() -> str | None:
    """The chromium executable, or None when it is not installed."""
    for candidate in (shutil.which("chromium"), "/usr/bin/chromium"):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    return None


def open_page(browser, url: str, viewport=VIEWPORT, scale: float = 1.0):
    """Open the dashboard and wait until it is connected and the robot has
    arrived (a mesh under one of its ``/robot/<link>`` frames, whichever arm)."""
    page = browser.new_page(viewport=viewport, device_scale_factor=scale)
    page.set_default_timeout(PAGE_TIMEOUT_MS)
    page.goto(url)
    page.get_by_text("Connected", exact=True).first.wait_for()
    page.wait_for_function(
        "() => window.__viserSceneTree && Object.keys(window.__viserSceneTree.getState())"
        ".some(k => /^\\/robot\\/[^/]+\\/./.test(k))",
    )
    return page


def dismiss_notifications(page, wait_ms: int = 3_000) -> None:
    """Close the 'software WebGL' notice (SwiftShader) so it does not cover the scene."""
    buttons = page.locator(".mantine-Notification-root .mantine-Notification-closeButton")
    try:
        buttons.first.wait_for(timeout=wait_ms)
    except Exception:
        return  # no notice (a real GPU)
    for button in buttons.all():
        try:
            button.click(timeout=2_000, force=True)
        except Exception:
            pass
    try:
        buttons.first.wait_for(state="detached", timeout=2_000)
    except Exception:  # still there: hide it, it is only a notice
        page.evaluate("() => document.querySelectorAll('.mantine-Notification-root')"
                      ".forEach(n => n.style.display = 'none')")


def slider_row(page, label: str):
    """The row of the slider labelled ``label`` (its track, thumb and number box)."""
    return page.locator("label", has_text=label).first.locator(
        "xpath=ancestor::div[.//input[not(@type='hidden')]][1]")


def slider_number_input(page, label: str):
    """The number box next to the slider labelled ``label``."""
    return slider_row(page, label).locator("input:not([type='hidden'])").first


def browser_driver(conn, url: str, chromium: str, viewport: dict, scale: float,
                    label: str, moves_per_s: float) -> None:
    """The browser side, in a child process of its own (``multiprocessing``, spawn).

    A user's browser is another process: playwright's Python client, which
    decodes every websocket frame of the page, must not share the GIL with
    the 1 kHz thread.  Protocol over ``conn``: sends ``("ready", version)``;
    on ``("go", deadline)`` drags the slider until ``deadline``
    [s, perf_counter: CLOCK_MONOTONIC, the parent's clock], at least one
    move even past it, and sends ``("dragged", figures)`` with the value the
    page shows after the drag; on ``("check", value)`` waits (at most
    ``PAGE_TIMEOUT_MS``) for the page to show ``value`` and sends
    ``("checked", figures)``.  Any failure
    is sent as ``("error", text)``.
    """
    import traceback

    try:
        from playwright.sync_api import sync_playwright

        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            try:
                page = open_page(browser, url, viewport, scale)
                dismiss_notifications(page)
                time.sleep(SETTLE_S)
                path, y = _slider_path(page, label)
                page.evaluate(_RAF_COUNTER)
                conn.send(("ready", browser.version))
                _, deadline = conn.recv()
                frames0 = page.evaluate("() => window.__benchFrames")
                t_frames = time.perf_counter()
                figures = _drag_slider(page, path, y, moves_per_s, deadline)
                frames = page.evaluate("() => window.__benchFrames") - frames0
                figures["page_fps"] = frames / (time.perf_counter() - t_frames)
                figures["page_value"] = _thumb_value(page, label)
                conn.send(("dragged", figures))
                _, value = conn.recv()
                conn.send(("checked", _page_slider_value(page, label, value)))
            finally:
                browser.close()
    except BaseException:
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


def _slider_path(page, label: str) -> tuple[np.ndarray, float]:
    """Mouse x positions [px] of a triangle wave across ``SLIDER_SPAN`` of
    ``label``'s slider track, and the track's y [px]."""
    track = slider_row(page, label).locator(".mantine-Slider-track").first
    track.scroll_into_view_if_needed()
    box = track.bounding_box()
    if box is None or box["width"] < 20:
        raise InvalidParameter(f"slider {label!r} not found or too narrow on the page: {box}")
    y = box["y"] + box["height"] / 2
    lo, hi = (box["x"] + f * box["width"] for f in SLIDER_SPAN)
    pixels = np.arange(math.ceil(lo), math.floor(hi) + 1, dtype=float)
    return np.concatenate((pixels, pixels[-2:0:-1])), y


def _drag_slider(page, path: np.ndarray, y: float, moves_per_s: float, deadline: float) -> dict:
    """Hold the mouse on the slider and drag it along ``path`` until
    ``deadline`` (at most ``moves_per_s``; a move returns once the page has
    taken it), and at least once: on a loaded machine the mouse-down alone
    can outlast a short window.  Returns the send time of every move and
    each call's length."""
    period = 1.0 / moves_per_s
    sent, call_s = [], []
    page.mouse.move(path[0], y)
    page.mouse.down()
    k = 1
    next_move = time.perf_counter()
    while not sent or time.perf_counter() < deadline:
        # The call returns once the renderer has taken the event: on a
        # starved machine that is the page's own input lag, so the latency
        # is counted from before it.
        t_sent = time.perf_counter()
        page.mouse.move(float(path[k % len(path)]), y)
        k += 1
        sent.append(t_sent)
        call_s.append(time.perf_counter() - t_sent)
        next_move += period
        now = time.perf_counter()
        if now - next_move > period:
            next_move = now  # fell behind: do not burst
        elif next_move > now:
            time.sleep(max(0.0, min(next_move, deadline) - now))
    page.mouse.up()
    return {"sent": sent, "call_s": call_s}


def _thumb_value(page, label: str) -> float:
    """The value the thumb of ``label``'s slider shows."""
    thumb = slider_row(page, label).locator("[role=slider]").first
    return float(thumb.get_attribute("aria-valuenow"))


def _page_slider_value(page, label: str, value: float) -> dict:
    """What the page shows for ``label`` once it equals ``value`` (or after ``PAGE_TIMEOUT_MS``)."""
    shown = math.nan
    deadline = time.monotonic() + PAGE_TIMEOUT_MS / 1e3
    while time.monotonic() < deadline:
        shown = _thumb_value(page, label)
        if shown == value:
            break
        time.sleep(0.05)
    return {"page_value": shown, "page_number_box": slider_number_input(page, label).input_value()}


class BrowserProcess:
    """The child process of ``browser_driver`` and its pipe."""

    def __init__(self, url: str, chromium: str, viewport: dict, scale: float, moves_per_s: float,
                 label: str):
        import multiprocessing

        # spawn: a fresh interpreter (no copy of the loop's threads); the
        # parent's real-time class is not inherited (SCHED_RESET_ON_FORK).
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=browser_driver, name="vdc-bench-browser", daemon=True,
            args=(child, url, chromium, viewport, scale, label, moves_per_s))
        self.process.start()
        child.close()

    def expect(self, kind: str, timeout: float = 120.0):
        """The payload of the next message, which must be ``kind``."""
        if not self.conn.poll(timeout):
            raise RuntimeError(f"the browser process sent nothing for {timeout:g} s (waiting for {kind!r})")
        try:
            got, payload = self.conn.recv()
        except EOFError:
            self.process.join(timeout=5.0)
            raise RuntimeError(f"the browser process ended (exit code {self.process.exitcode}) "
                               f"while this one waited for {kind!r}") from None
        if got == "error":
            raise RuntimeError(f"the browser process failed:\n{payload}")
        if got != kind:
            raise RuntimeError(f"the browser process sent {got!r}, expected {kind!r}")
        return payload

    def close(self) -> None:
        self.conn.close()
        self.process.join(timeout=20.0)
        if self.process.is_alive():
            self.process.kill()


__all__ = ["CHROMIUM_ARGS", "PAGE_TIMEOUT_MS", "VIEWPORT", "BrowserProcess", "browser_driver", "chromium_path",
           "dismiss_notifications", "open_page", "slider_number_input", "slider_row"]
