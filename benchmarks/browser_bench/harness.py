"""``vdc-lab bench --browser``: does the 1 kHz loop hold while a real browser watches?

A benchmark, not a test.  One run measures three windows of equal length on
the real :class:`app.runtime.ControlLoop` thread, in this order:

``loop alone``
    the loop thread only (no dashboard yet).
``no browser``
    loop and :class:`Dashboard` (publisher thread, viser server), no client.
``browser``
    one headless Debian chromium (playwright, software WebGL = SwiftShader)
    shows the dashboard while the mouse holds the "D_d y" slider and drags it
    back and forth (at most ``SLIDER_MOVES_PER_S`` moves per second: a move
    returns only once the page has taken it, so a slow page gets fewer).
    The browser and its driver run in a child process (``page.BrowserProcess``),
    as a user's browser would: playwright's client decodes every websocket
    frame of the page and would otherwise compete with the loop for this
    process's GIL.

From the loop itself, for each window (``report.window_figures``): the
control rate, the compute time of every tick p50/p99/max, the interval
between tick ends, the missed deadlines, the longest run of consecutive
misses, the dropped ticks, and (windows without dropped ticks) whether misses
start with a long tick or a late wake-up.  Also: which slider values reached
the controller and their latency from the mouse move; the page's frame rate;
the cores used by the loop thread, this process, chromium and everything else;
preemptions of the loop thread; vCPU steal; garbage-collector pauses
(``machine``).

How ticks are recorded
    A :class:`TickRecorder` is a tick observer of the loop
    (``ControlLoop.add_tick_observer``): after each tick the loop's pacing
    hands it the tick's compute time, end stamp and whether it missed its
    deadline, and it stores them in preallocated arrays.

Needs ``/usr/bin/chromium`` and the ``playwright`` package (a dev
dependency); without them :func:`run_browser_bench` raises
:class:`~controller.errors.RefusedCommand` saying what to install.
"""

from __future__ import annotations

import gc
import json
import math
import os
import sys
import time

import numpy as np

from controller.errors import RefusedCommand
from controller.validation import finite_number

from .machine import GcClock, MachineNoise, cpu_sample, cpu_usage, thread_scheduling
from .page import VIEWPORT, BrowserProcess, chromium_path
from .report import (WINDOWS, environment, format_report, thread_count, verdict,
                     window_figures)

#: The loop runs this long before the first window (numba caches, first allocations) [s].
WARMUP_S = 2.0
#: Slider moves per second while the mouse drags the slider.
SLIDER_MOVES_PER_S = 8.0
SLIDER_LABEL = "D_d y [N s/m]"
#: After a window's deadline, how long to wait for the drag to finish and
#: reach the controller before giving up [s] (a bound on a failure only).
DRAG_TIMEOUT_S = 120.0
#: How long the browser may take to open the page and find the slider [s].
READY_TIMEOUT_S = 600.0


class TickRecorder:
    """A tick observer that records every tick of a window.

    Per recorded tick: compute time [s], end stamp [s, perf_counter] and
    whether it missed its deadline (``app.runtime.TickInfo``). Arrays are
    preallocated: no per-tick allocation. With ``clock`` (the simulated time
    [s], read in the control thread) it also keeps the simulated time of the
    first and last recorded tick, so a window's ticks can be checked against
    the simulation's own clock without racing the loop from another thread.
    """

    def __init__(self, capacity: int, clock=None) -> None:
        self.clock = clock
        self.sim_first = self.sim_last = math.nan
        self.compute = np.full(capacity, np.nan)
        self.stamp = np.full(capacity, np.nan)
        self.missed = np.zeros(capacity, dtype=bool)
        self.count = 0
        self.recording = False
        self.calls = 0

    def __call__(self, info) -> None:
        self.calls += 1
        if self.recording and self.count < self.compute.size:
            i = self.count
            self.compute[i] = info.compute_s
            self.stamp[i] = info.end
            self.missed[i] = info.missed
            if self.clock is not None:
                self.sim_last = self.clock()
                if i == 0:
                    self.sim_first = self.sim_last
            self.count = i + 1

    def start(self) -> None:
        self.count = 0
        self.sim_first = self.sim_last = math.nan
        self.missed[:] = False
        self.recording = True

    def stop(self) -> None:
        self.recording = False


def measure_window(loop, rec: TickRecorder, seconds: float, during=None,
             noise: MachineNoise | None = None) -> dict:
    """Record ``seconds`` of ticks; ``during(deadline, end_window)`` runs
    meanwhile (else sleep) and calls ``end_window()`` at the deadline if it
    runs past it (the loop's figures cover the window, not what ``during``
    waits for after it).

    With ``noise`` the window's span is kept (``"_span"``) for
    :meth:`MachineNoise.window` once cyclictest has stopped."""
    tid = loop.thread_id
    dropped0 = loop.dropped_ticks
    t_sim0 = loop.snapshot().t
    cpu0 = cpu_sample(tid)
    gc_clock = GcClock()
    gc.callbacks.append(gc_clock)
    end: dict = {}

    def end_window() -> None:
        if not end:
            rec.stop()
            end.update(wall=time.perf_counter() - t0, t_sim=loop.snapshot().t,
                       dropped=loop.dropped_ticks, cpu=cpu_sample(tid))

    rec.start()
    t0 = time.perf_counter()
    try:
        extra = during(t0 + seconds, end_window) if during is not None else None
        remaining = t0 + seconds - time.perf_counter()
        if remaining > 0:
            time.sleep(remaining)
    finally:
        end_window()
        gc.callbacks.remove(gc_clock)
    wall = end["wall"]
    snap = loop.snapshot()
    out = window_figures(rec, wall, end["t_sim"] - t_sim0, end["dropped"] - dropped0)
    out["cpu"] = cpu_usage(cpu0, end["cpu"])
    out["gc"] = gc_clock.figures()
    out["fault"] = snap.fault
    out["thread_scheduling"] = thread_scheduling()
    if noise is not None:
        out["_span"] = (t0, t0 + wall)
    if extra is not None:
        out.update(extra)
    return out


# ------------------------------------------------------------------ browser
def _slider_window(proc: BrowserProcess, loop):
    """``during(deadline)`` for :func:`measure_window`: the child drags the slider
    while this process watches the controller's D_d y (every 5 ms), until
    the deadline and then until the child has finished its moves and the
    controller holds the value the page shows (a loaded machine can still be
    dragging at the deadline; ``DRAG_TIMEOUT_S`` only bounds a failure).
    The window's loop figures end at the deadline all the same.

    Figures: the mouse moves, the admittance changes seen at the controller
    and the latency of each move (to the first change before the next move).
    """

    def axis_value() -> float:
        return float(loop.snapshot().admittance.D_d[1])

    def during(deadline: float, end_window) -> dict:
        proc.conn.send(("go", deadline))
        changes, current = [], axis_value()
        dragged = None
        give_up = deadline + DRAG_TIMEOUT_S
        while time.perf_counter() < give_up:
            value = axis_value()
            if value != current:
                current = value
                changes.append((time.perf_counter(), value))
            if time.perf_counter() >= deadline:
                end_window()
                if dragged is None and proc.conn.poll():
                    dragged = proc.expect("dragged")
                if dragged is not None and current == dragged["page_value"]:
                    break
            time.sleep(0.005)
        if dragged is None:
            dragged = proc.expect("dragged", timeout=1.0)
        sent = np.asarray(dragged["sent"], float)
        latencies = []
        for t0, t1 in zip(sent, np.append(sent[1:], np.inf)):
            first = next((t for t, _ in changes if t0 <= t < t1), None)
            if first is not None:
                latencies.append(first - t0)
        lat = np.array(latencies) * 1e3
        move_ms = np.asarray(dragged["call_s"], float) * 1e3
        moves = len(sent)
        return {"slider": {
            "label": SLIDER_LABEL,
            "mouse_moves": moves,
            "mouse_move_call_p50_ms": float(np.median(move_ms)) if moves else math.nan,
            "mouse_move_call_max_ms": float(move_ms.max()) if moves else math.nan,
            "admittance_changes_at_controller": len(changes),
            "distinct_values": len({v for _, v in changes}),
            "latency_p50_ms": float(np.median(lat)) if len(lat) else math.nan,
            "latency_max_ms": float(lat.max()) if len(lat) else math.nan,
        }, "page_fps": dragged["page_fps"]}

    return during


def _final_slider_check(proc: BrowserProcess, loop, slider: dict) -> None:
    """After the drag: the value the page shows is the controller's value."""
    proc.conn.send(("check", float(loop.snapshot().admittance.D_d[1])))
    slider.update(proc.expect("checked", timeout=DRAG_TIMEOUT_S + 60.0))
    slider["controller_value"] = float(loop.snapshot().admittance.D_d[1])
    slider["page_matches_controller"] = slider["page_value"] == slider["controller_value"]


# ------------------------------------------------------------------- report


def run_browser_bench(seconds: float = 20.0, json_path: str | None = None, port: int = 0, *,
                      switch_interval: float = 5e-4, viewport: dict | None = None,
                      scale: float = 1.0, moves_per_s: float = SLIDER_MOVES_PER_S,
                      realtime: bool = True, machine_noise: bool = False) -> dict:
    """Measure the loop without and with a real browser; print the table, write JSON.

    Args:
        seconds: length of each window [s].
        json_path: also write the figures to this file.
        port: dashboard port on 127.0.0.1 (0 = a free one).
        switch_interval: Python's thread switch interval for the run [s]
            (the dashboard's default is 5e-4; restored afterwards).
        viewport: page size in CSS pixels (default 1400x900, the README screenshot).
        scale: device scale factor (the e2e test renders at 0.5).
        moves_per_s: slider moves per second during the browser window.
        realtime: the loop asks for real-time scheduling, as ``vdc-lab`` does
            (``app.dashboard.dashboard_loop_config``).
        machine_noise: run ``cyclictest`` beside the loop (``MachineNoise``;
            needs Debian's rt-tests).

    Raises:
        VdcError: bad arguments, or the slider is not on the page.
        RefusedCommand: chromium or playwright is missing.
    """
    seconds = finite_number(seconds, "seconds", 0.0, low_open=True)
    switch_interval = finite_number(switch_interval, "switch_interval [s]", 1e-5, 0.1)
    moves_per_s = finite_number(moves_per_s, "moves_per_s", 0.0, 50.0, low_open=True)
    try:
        import playwright.sync_api  # noqa: F401  (used by the browser process)
    except ImportError as exc:
        raise RefusedCommand("bench --browser needs the playwright package (a dev dependency: "
                             f"uv sync --group dev): {exc}") from None
    chromium = chromium_path()
    if chromium is None:
        raise RefusedCommand("bench --browser needs Chromium, which was not found on PATH or "
                             "at /usr/bin/chromium: apt-get install chromium")
    viewport = dict(viewport or VIEWPORT)

    from app.dashboard import Dashboard, dashboard_loop_config
    from app.runtime import ControlLoop

    old_interval = sys.getswitchinterval()
    sys.setswitchinterval(switch_interval)
    loop = ControlLoop(dashboard_loop_config(realtime))
    rec = TickRecorder(int(seconds * 1000 * 1.2) + 2000, clock=lambda: loop.sim.meas.t)
    loop.add_tick_observer(rec)
    loop.start()
    dash = Dashboard(loop, host="127.0.0.1", port=port, switch_interval=switch_interval)
    result: dict = {"seconds": float(seconds)}
    noise = None
    if machine_noise:
        import tempfile

        with tempfile.NamedTemporaryFile(prefix="vdc-cyclictest-", suffix=".txt", delete=False) as fh:
            noise = MachineNoise(fh.name)
    try:
        time.sleep(WARMUP_S)
        result["load_average_1min_at_start"] = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
        result["threads_in_process_at_start"] = thread_count()
        result["loop_only"] = measure_window(loop, rec, seconds, noise=noise)
        dash.start()
        time.sleep(WARMUP_S)
        result["no_browser"] = measure_window(loop, rec, seconds, noise=noise)
        status = loop.realtime_status
        result["realtime"] = {"requested": realtime, "control": status.control,
                              "companions": status.companions,
                              "cpu_latency_us": status.cpu_latency_us,
                              "reasons": list(status.reasons), "summary": status.summary()}
        proc = BrowserProcess(dash.url, chromium, viewport, scale, moves_per_s, SLIDER_LABEL)
        try:
            version = proc.expect("ready", timeout=READY_TIMEOUT_S)
            window = measure_window(loop, rec, seconds, _slider_window(proc, loop), noise=noise)
            _final_slider_check(proc, loop, window["slider"])
            result["browser"] = window
            result["environment"] = environment(switch_interval, viewport, scale, version)
        finally:
            proc.close()
    finally:
        dash.stop()
        loop.stop()
        loop.remove_tick_observer(rec)
        sys.setswitchinterval(old_interval)
        if noise is not None:
            noise.stop()
            os.unlink(noise.path)
    result["machine_noise"] = {"tool": "cyclictest (rt-tests), SCHED_FIFO 90, one thread per CPU",
                               "unavailable": noise.reason if noise is not None else "not asked"}
    for key, _ in WINDOWS:
        span = result[key].pop("_span", None)
        result[key]["machine"] = noise.window(*span) if noise is not None and span else None
    if rec.calls == 0:
        raise RuntimeError("the tick observer saw no tick: the loop did not run")
    result["verdict"] = verdict(result["browser"])
    result["verdict_no_browser"] = verdict(result["no_browser"])
    result["verdict_loop_only"] = verdict(result["loop_only"])
    print(format_report(result))
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(result, fh, indent=2)
    return result


__all__ = ["SLIDER_LABEL", "TickRecorder", "measure_window", "run_browser_bench"]
