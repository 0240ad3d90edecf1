"""``vdc-lab bench --browser``: does the 1 kHz loop hold while a real browser watches?

A benchmark, not a test.  One run measures three windows of equal length on
the real :class:`app.runtime.loop.ControlLoop` thread, in this order:

``loop alone``
    the loop thread only (no dashboard yet).
``no browser``
    loop and :class:`Dashboard` (publisher thread, viser server), no client.
``browser``
    one headless Debian chromium (playwright, software WebGL = SwiftShader)
    shows the dashboard while the mouse holds the "D_d y" slider and drags it
    back and forth (at most ``SLIDER_MOVES_PER_S`` moves per second: a move
    returns only once the page has taken it, so a slow page gets fewer).
    The browser and its driver run in a child process, as a user's browser
    would: playwright's client decodes every websocket frame of the page and
    would otherwise compete with the loop for this process's GIL.

From the loop itself, for each window: the control rate (ticks / wall
seconds), the compute time of every tick (the loop's own ``_tick_times``
entry of that tick) p50/p99/max, the interval between tick ends, the missed
deadlines, the longest run of consecutive misses, the dropped ticks, and
(windows without dropped ticks) whether misses start with a long tick or a
late wake-up.  Also: which slider values reached the controller
(``snapshot().admittance``) and their latency from the mouse move; the page's
frame rate (a ``requestAnimationFrame`` counter); the cores used by the loop
thread, this process (by thread), chromium (by process type) and everything
else; preemptions of the loop thread; vCPU steal; garbage-collector pauses.

How ticks are recorded
    The loop thread calls ``self._tick()``; for the run, the instance
    attribute ``loop._tick`` is a thin recorder around the original bound
    method (``_TickRecorder``): the pacing code that is measured is the
    loop's own ``_run``.  After each tick the recorder copies the loop's own
    compute time and end stamp into preallocated arrays, and on entering the
    next tick reads ``missed_deadlines``, which ``_run`` has incremented if the
    previous tick finished after its deadline.  Cost: one Python call and a
    few array stores per tick (0.4 us measured).

Needs ``/usr/bin/chromium`` and the ``playwright`` package (a dev
dependency); the launch flags and page helpers are those of the real-browser
test, ``tests/e2e/test_browser.py``.
"""

from __future__ import annotations

import gc
import json
import math
import os
import platform
import sys
import threading
import time

import numpy as np

from controller.errors import InvalidParameter, VdcError

#: The loop runs this long before the first window (numba caches, first allocations) [s].
WARMUP_S = 2.0
#: After the page is connected, before the browser window starts [s]
#: (SwiftShader compiles its shaders, the scene arrives).
SETTLE_S = 3.0
#: Slider moves per second while the mouse drags the slider.
SLIDER_MOVES_PER_S = 8.0
SLIDER_LABEL = "D_d y [N s/m]"
#: The drag sweeps this part of the slider's track (1..5000 N s/m): about
#: 200..800 N s/m, around the default 250, so the arm stays well damped.
SLIDER_SPAN = (0.04, 0.16)
#: The issue's targets (2 cores).  "Holds 1 kHz": no dropped ticks and the
#: rate within 0.5 % of 1 kHz; "no bursts": never two misses in a row.
TARGETS = {"rate_hz_min": 995.0, "tick_p99_us_max": 1000.0, "longest_miss_burst_max": 1,
           "dropped_ticks_max": 0}
#: The README screenshot's size (what a user sees); the e2e test renders less.
DEFAULT_VIEWPORT = {"width": 1400, "height": 900}

_RAF_COUNTER = """() => {
  window.__benchFrames = 0;
  const count = () => { window.__benchFrames++; requestAnimationFrame(count); };
  requestAnimationFrame(count);
}"""


class _GcClock:
    """Python garbage-collector pauses (any thread), by generation, while installed."""

    def __init__(self) -> None:
        self.pauses: list[tuple[int, float]] = []
        self._start = 0.0

    def __call__(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._start = time.perf_counter()
        else:
            self.pauses.append((info["generation"], time.perf_counter() - self._start))

    def figures(self) -> dict:
        out = {}
        for gen in range(3):
            ms = [d * 1e3 for g, d in self.pauses if g == gen]
            out[f"gen{gen}"] = {"count": len(ms), "max_ms": max(ms, default=0.0),
                                "total_ms": sum(ms)}
        return out


class _TickRecorder:
    """Stands in for ``loop._tick`` while installed: records every tick of a window.

    Per recorded tick: the loop's compute time [s] and end stamp
    [s, perf_counter] (its own ``_tick_times`` / ``_tick_stamps`` entries) and
    whether it missed its deadline.  Arrays are preallocated: no per-tick
    allocation.
    """

    def __init__(self, loop, capacity: int) -> None:
        self.loop = loop
        self.tick = loop._tick  # the original bound method
        self.compute = np.full(capacity, np.nan)
        self.stamp = np.full(capacity, np.nan)
        self.missed = np.zeros(capacity, dtype=bool)
        self.count = 0
        self.recording = False
        self.calls = 0
        self._prev = -1  # index of the tick recorded by the previous call
        self._missed_seen = loop.missed_deadlines

    def __call__(self) -> bool:
        loop = self.loop
        self.calls += 1
        missed = loop.missed_deadlines  # _run counted the previous tick by now
        if missed != self._missed_seen:
            self._missed_seen = missed
            if self._prev >= 0:
                self.missed[self._prev] = True
        self._prev = -1
        ticked = self.tick()
        if ticked and self.recording and self.count < self.compute.size:
            i = self.count
            self.compute[i] = loop._tick_times[-1]
            self.stamp[i] = loop._tick_stamps[-1]
            self._prev = i
            self.count = i + 1
        return ticked

    def install(self) -> None:
        self.loop._tick = self

    def uninstall(self) -> None:
        self.loop.__dict__.pop("_tick", None)

    def start(self) -> None:
        self.count = 0
        self.missed[:] = False
        self.recording = True

    def stop(self) -> None:
        self.recording = False


# --------------------------------------------------------------- CPU usage
_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _proc_stat(path: str) -> tuple[str, int, float] | None:
    """(command name, parent pid, user + system CPU seconds) from a /proc stat file."""
    try:
        with open(path) as fh:
            text = fh.read()
    except OSError:
        return None
    comm = text[text.index("(") + 1: text.rindex(")")]
    fields = text[text.rindex(")") + 2:].split()
    return comm, int(fields[1]), (int(fields[11]) + int(fields[12])) / _CLK_TCK


def _chromium_type(pid: int) -> str:
    """A chromium process's role: its --type (gpu-process, renderer, ...) or browser."""
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            args = fh.read().split(b"\0")
    except OSError:
        return "?"
    for arg in b" ".join(args).split():  # chromium rewrites its title: one string
        if arg.startswith(b"--type="):
            return arg[7:].decode(errors="replace")
    return "browser"


def _cpu_sample(loop_tid: int | None) -> dict:
    """CPU seconds so far: the machine, this process tree by command, the loop thread."""
    sample: dict = {"wall": time.perf_counter(), "tree": {}, "loop_thread": None,
                    "loop_nonvoluntary_switches": None}
    try:  # time the hypervisor gave our vCPUs to someone else
        with open("/proc/stat") as fh:
            sample["steal"] = int(fh.readline().split()[8]) / _CLK_TCK
    except (OSError, ValueError, IndexError):
        sample["steal"] = math.nan
    procs = {}
    for name in os.listdir("/proc") if os.path.isdir("/proc") else ():
        if name.isdigit():
            st = _proc_stat(f"/proc/{name}/stat")
            if st is not None:
                procs[int(name)] = st
    # The machine as the sum of every process's own accounting (/proc/stat
    # reported less than this process alone in this VM); processes that end
    # inside a window are missed.
    sample["all"] = {pid: cpu for pid, (_, _, cpu) in procs.items()}
    children: dict[int, list[int]] = {}
    for pid, (_, ppid, _) in procs.items():
        children.setdefault(ppid, []).append(pid)
    stack = [os.getpid()]
    while stack:
        pid = stack.pop()
        if pid in procs:
            comm, _, cpu = procs[pid]
            if pid == os.getpid():
                comm = "this process"
            elif comm.startswith("chrom"):
                comm = f"chromium {_chromium_type(pid)}"
            sample["tree"][pid] = (comm, cpu)
        stack.extend(children.get(pid, ()))
    # This process by thread: Python's name for its threads, "native" for
    # the others (BLAS pools and the like).
    names = {t.native_id: t.name for t in threading.enumerate()}
    sample["threads"] = {}
    for tid in os.listdir("/proc/self/task") if os.path.isdir("/proc/self/task") else ():
        st = _proc_stat(f"/proc/self/task/{tid}/stat")
        if st is not None:
            sample["threads"][int(tid)] = (names.get(int(tid), f"native ({st[0]})"), st[2])
    if loop_tid is not None:
        st = _proc_stat(f"/proc/self/task/{loop_tid}/stat")
        sample["loop_thread"] = st[2] if st else None
        try:
            with open(f"/proc/self/task/{loop_tid}/status") as fh:
                for line in fh:
                    if line.startswith("nonvoluntary_ctxt_switches"):
                        sample["loop_nonvoluntary_switches"] = int(line.split()[1])
        except OSError:
            pass
    return sample


def _thread_scheduling() -> dict:
    """Scheduling class of every thread of this process, by name (real-time
    companions must cover every Python thread: ``app.realtime``)."""
    from app.runtime.realtime import scheduler_of

    names = {t.native_id: t.name for t in threading.enumerate()}
    out = {}
    for tid in sorted(int(t) for t in os.listdir("/proc/self/task")):
        try:
            policy, priority = scheduler_of(tid)
        except OSError:
            continue  # ended meanwhile
        name = names.get(tid, f"native {tid}")
        out[name] = policy if policy == "normal" else f"{policy} {priority}"
    return out


def _cpu_usage(a: dict, b: dict) -> dict:
    """Cores used between two samples (CPU seconds / wall seconds)."""
    wall = b["wall"] - a["wall"]
    # Per pid, so that a process started inside the window counts from 0;
    # one that ended inside it is missed (chromium's stay for the window).
    by_comm: dict[str, float] = {}
    for pid, (comm, cpu) in b["tree"].items():
        used = cpu - a["tree"].get(pid, (comm, 0.0))[1]
        by_comm[comm] = by_comm.get(comm, 0.0) + used / wall
    ours = sum(by_comm.values())
    machine = sum(cpu - a["all"].get(pid, 0.0) for pid, cpu in b["all"].items()) / wall
    out = {
        "machine_cores": machine,
        "this_tree_cores": ours,
        "other_processes_cores": machine - ours,
        "by_command_cores": {k: round(v, 3) for k, v in sorted(by_comm.items())},
    }
    out["steal_cores"] = (b["steal"] - a["steal"]) / wall
    threads: dict[str, float] = {}
    for tid, (name, cpu) in b["threads"].items():
        used = cpu - a["threads"].get(tid, (name, 0.0))[1]
        threads[name] = threads.get(name, 0.0) + used / wall
    out["this_process_by_thread_cores"] = {k: round(v, 3) for k, v in sorted(threads.items())}
    if a["loop_thread"] is not None and b["loop_thread"] is not None:
        out["loop_thread_cores"] = (b["loop_thread"] - a["loop_thread"]) / wall
    if a["loop_nonvoluntary_switches"] is not None and b["loop_nonvoluntary_switches"] is not None:
        out["loop_thread_preemptions"] = b["loop_nonvoluntary_switches"] - a["loop_nonvoluntary_switches"]
    return out


# ------------------------------------------------------------------ windows
def _longest_run(flags: np.ndarray) -> int:
    """Most consecutive True values."""
    if not flags.any():
        return 0
    padded = np.concatenate(([0], flags.astype(np.int8), [0]))
    edges = np.flatnonzero(np.diff(padded))
    return int((edges[1::2] - edges[0::2]).max())


def _wake_figures(stamp: np.ndarray, compute: np.ndarray, missed: np.ndarray) -> dict | None:
    """Why ticks missed: late wake-up or long compute (a window without dropped ticks).

    Without drops ``_run``'s deadlines are ``D0 + k * TICK``; a tick missed
    iff it ended after its deadline, which pins ``D0`` between the ends of
    the hit and the missed ticks.  A tick that follows a hit started after
    the loop slept until the previous deadline; its wake-up delay (sleep
    overshoot, waiting for the GIL, commands) is its start minus that deadline.
    """
    from app.simulation import TICK

    n = len(stamp)
    if n < 10 or missed.all() or not missed.any():
        return None
    offset = stamp - np.arange(n) * TICK  # D0 + lateness
    # D0 separates the hits' offsets (below) from the misses' (above).  A
    # thread switch between the tick's end stamp and _run's clock can flag a
    # tick that ended just in time, so take the threshold that misclassifies
    # fewest ticks: the least late miss above it (many misses: close to D0).
    order = np.argsort(offset)
    m = missed[order]
    below_missed = np.concatenate(([0], np.cumsum(m)))
    below_hits = np.arange(n + 1) - below_missed
    errors = below_missed + (below_hits[-1] - below_hits)
    i = int(np.argmin(errors[:-1]))
    d0 = offset[order[i]]
    if errors[i] > max(2, 0.01 * missed.sum()):  # no single schedule: re-anchored
        return None
    start = stamp - compute
    after_hit = np.flatnonzero(~missed[:-1]) + 1
    wake = start[after_hit] - (d0 + (after_hit - 1) * TICK)
    first = after_hit[missed[after_hit]]  # misses that start a burst
    wake_first = start[first] - (d0 + (first - 1) * TICK)
    return {
        "wake_p50_us": float(np.percentile(wake, 50) * 1e6),
        "wake_p99_us": float(np.percentile(wake, 99) * 1e6),
        "wake_max_us": float(wake.max() * 1e6),
        "schedule_misfits": int(errors[i]),
        "burst_starts": len(first),
        "burst_starts_compute_dominated": int((compute[first] > wake_first).sum()),
        "burst_starts_compute_over_1ms": int((compute[first] > TICK).sum()),
    }


class _MachineNoise:
    """``cyclictest`` (Debian's rt-tests) beside the loop, for the whole run.

    One C thread per CPU at ``SCHED_FIFO`` 90 (above the loop's 80) sleeps to
    absolute 1 ms deadlines and logs how late each wake-up was: what this
    machine itself (hypervisor, kernel) takes from a real-time thread in the
    same window, with no Python, GIL or browser process of its own.  It
    preempts the loop for ~20 us per wake-up, so it is opt-in.  Wake-up ``k``
    of a thread is due at its start + ``(k + 1)`` ms; the start is known to a
    few ms (process start-up), enough to assign samples to windows.  Its
    verbose printer can fall behind and skip samples (seen: about half of a
    browser window's); ``wakeups`` counts the samples a window got.
    """

    PRIORITY = 90

    def __init__(self, path: str) -> None:
        import shutil
        import subprocess

        self.path = path
        self.process = None
        exe = shutil.which("cyclictest")
        if exe is None:
            self.reason = "cyclictest not installed (apt-get install rt-tests)"
            return
        cpus = os.cpu_count() or 1
        self._out = open(path, "w")
        self.t0 = time.perf_counter()
        self.process = subprocess.Popen(
            [exe, "-m", "-q", "-v", "-i", "1000", "-p", str(self.PRIORITY), "-t", str(cpus),
             "-a", f"0-{cpus - 1}"],
            stdout=self._out, stderr=subprocess.PIPE, text=True)
        self.reason = None

    def stop(self) -> None:
        if self.process is None:
            return
        self.process.terminate()
        try:
            err = self.process.communicate(timeout=10)[1]
        except Exception:  # pragma: no cover - it ignored SIGTERM
            self.process.kill()
            err = ""
        self._out.close()
        self._load(err)

    def _load(self, err: str) -> None:
        rows = []
        with open(self.path) as fh:
            for line in fh:
                parts = line.replace(":", " ").split()
                if len(parts) == 3 and all(p.isdigit() for p in parts):
                    rows.append((int(parts[0]), int(parts[1]), int(parts[2])))
        if not rows:
            self.reason = f"cyclictest printed no samples: {err.strip()[:200]}"
            self.process = None
            return
        data = np.array(rows, dtype=float)
        self.due = self.t0 + (data[:, 1] + 1) * 1e-3  # [s, perf_counter]
        self.late = data[:, 2] * 1e-6  # [s]

    def window(self, t_start: float, t_end: float) -> dict | None:
        """Wake-up lateness of cyclictest's samples due in [t_start, t_end)
        [s, perf_counter]."""
        if self.process is None:
            return None
        late = self.late[(self.due >= t_start) & (self.due < t_end)]
        if not late.size:
            return None
        return {
            "wakeups": int(late.size),
            "latency_p50_us": float(np.percentile(late, 50) * 1e6),
            "latency_p99_us": float(np.percentile(late, 99) * 1e6),
            "latency_max_us": float(late.max() * 1e6),
            "wakeups_over_500us": int((late >= 5e-4).sum()),
            "wakeups_over_1ms": int((late >= 1e-3).sum()),
        }


def _window_figures(rec: _TickRecorder, wall: float, sim_t: float, dropped: int) -> dict:
    n = rec.count
    us = rec.compute[:n] * 1e6
    interval = np.diff(rec.stamp[:n]) * 1e6
    missed = rec.missed[:n]

    def pct(x, q):
        return float(np.percentile(x, q)) if len(x) else math.nan

    return {
        "wall_s": wall,
        "ticks": n,
        "rate_hz": n / wall,
        "real_time_factor": sim_t / wall,
        "tick_p50_us": pct(us, 50),
        "tick_p99_us": pct(us, 99),
        "tick_max_us": float(us.max()) if n else math.nan,
        "interval_p50_us": pct(interval, 50),
        "interval_p99_us": pct(interval, 99),
        "interval_max_us": float(interval.max()) if len(interval) else math.nan,
        "missed_deadlines": int(missed.sum()),
        "longest_miss_burst": _longest_run(missed),
        "dropped_ticks": int(dropped),
        "miss_causes": None if dropped else _wake_figures(rec.stamp[:n], rec.compute[:n], missed),
    }


def _measure(loop, rec: _TickRecorder, seconds: float, during=None,
             noise: _MachineNoise | None = None) -> dict:
    """Record ``seconds`` of ticks; ``during(deadline)`` runs meanwhile (else sleep).

    With ``noise`` the window's span is kept (``"_span"``) for
    :meth:`_MachineNoise.window` once cyclictest has stopped."""
    tid = getattr(loop._thread, "native_id", None)
    dropped0 = loop.dropped_ticks
    t_sim0 = loop.snapshot().t
    cpu0 = _cpu_sample(tid)
    gc_clock = _GcClock()
    gc.callbacks.append(gc_clock)
    rec.start()
    t0 = time.perf_counter()
    try:
        extra = during(t0 + seconds) if during is not None else None
        remaining = t0 + seconds - time.perf_counter()
        if remaining > 0:
            time.sleep(remaining)
    finally:
        rec.stop()
        gc.callbacks.remove(gc_clock)
    wall = time.perf_counter() - t0
    cpu1 = _cpu_sample(tid)
    time.sleep(0.005)  # the recorder flags the last tick's miss on the next call
    snap = loop.snapshot()
    out = _window_figures(rec, wall, snap.t - t_sim0, loop.dropped_ticks - dropped0)
    out["cpu"] = _cpu_usage(cpu0, cpu1)
    out["gc"] = gc_clock.figures()
    out["fault"] = snap.fault
    out["thread_scheduling"] = _thread_scheduling()
    if noise is not None:
        out["_span"] = (t0, t0 + wall)
    if extra is not None:
        out.update(extra)
    return out


# ------------------------------------------------------------------ browser
def _browser_helpers():
    """The real-browser test's launch flags and page helpers."""
    from tests.e2e import test_browser

    return test_browser


def _browser_driver(conn, url: str, chromium: str, viewport: dict, scale: float,
                    label: str, moves_per_s: float) -> None:
    """The browser side, in a child process of its own (``multiprocessing``, spawn).

    A user's browser is another process: playwright's Python client, which
    decodes every websocket frame of the page, must not share the GIL with
    the 1 kHz thread.  Protocol over ``conn``: sends ``("ready", version)``;
    on ``("go", deadline)`` drags the slider until ``deadline``
    [s, perf_counter: CLOCK_MONOTONIC, the parent's clock] and sends
    ``("dragged", figures)``; on ``("check", value)`` waits up to 5 s for the
    page to show ``value`` and sends ``("checked", figures)``.  Any failure
    is sent as ``("error", text)``.
    """
    import traceback

    try:
        tb = _browser_helpers()
        from playwright.sync_api import sync_playwright

        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=tb.CHROMIUM_ARGS)
            try:
                page = tb.open_page(browser, url, viewport, scale)
                tb.dismiss_notifications(page)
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
                conn.send(("dragged", figures))
                _, value = conn.recv()
                conn.send(("checked", _page_slider_value(page, label, value)))
            finally:
                browser.close()
    except BaseException:
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


def _slider_row(page, label: str):
    return page.locator("label", has_text=label).first.locator(
        "xpath=ancestor::div[.//input[not(@type='hidden')]][1]")


def _slider_path(page, label: str) -> tuple[np.ndarray, float]:
    """Mouse x positions [px] of a triangle wave across ``SLIDER_SPAN`` of
    ``label``'s slider track, and the track's y [px]."""
    track = _slider_row(page, label).locator(".mantine-Slider-track").first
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
    taken it).  Returns the send time of every move and each call's length."""
    period = 1.0 / moves_per_s
    sent, call_s = [], []
    page.mouse.move(path[0], y)
    page.mouse.down()
    k = 1
    next_move = time.perf_counter()
    while time.perf_counter() < deadline:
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


def _page_slider_value(page, label: str, value: float) -> dict:
    """What the page shows for ``label`` once it equals ``value`` (or after 5 s)."""
    tb = _browser_helpers()
    thumb = _slider_row(page, label).locator("[role=slider]").first
    shown = math.nan
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        shown = float(thumb.get_attribute("aria-valuenow"))
        if shown == value:
            break
        time.sleep(0.05)
    return {"page_value": shown, "page_number_box": tb.slider_number_input(page, label).input_value()}


class _BrowserProcess:
    """The child process of ``_browser_driver`` and its pipe."""

    def __init__(self, url: str, chromium: str, viewport: dict, scale: float, moves_per_s: float):
        import multiprocessing

        # spawn: a fresh interpreter (no copy of the loop's threads); the
        # parent's real-time class is not inherited (SCHED_RESET_ON_FORK).
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=_browser_driver, name="vdc-bench-browser", daemon=True,
            args=(child, url, chromium, viewport, scale, SLIDER_LABEL, moves_per_s))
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


def _slider_window(proc: _BrowserProcess, loop):
    """``during(deadline)`` for :func:`_measure`: the child drags the slider
    while this process watches the controller's D_d y (every 5 ms).

    Figures: the mouse moves, the admittance changes seen at the controller
    and the latency of each move (to the first change before the next move).
    """

    def axis_value() -> float:
        return float(loop.snapshot().admittance.D_d[1])

    def during(deadline: float) -> dict:
        proc.conn.send(("go", deadline))
        changes, current = [], axis_value()
        while time.perf_counter() < deadline:
            value = axis_value()
            if value != current:
                current = value
                changes.append((time.perf_counter(), value))
            time.sleep(0.005)
        dragged = proc.expect("dragged", timeout=60.0)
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


def _final_slider_check(proc: _BrowserProcess, loop, slider: dict) -> None:
    """After the drag: the value the page shows is the controller's value."""
    proc.conn.send(("check", float(loop.snapshot().admittance.D_d[1])))
    slider.update(proc.expect("checked", timeout=30.0))
    slider["controller_value"] = float(loop.snapshot().admittance.D_d[1])
    slider["page_matches_controller"] = slider["page_value"] == slider["controller_value"]


# ------------------------------------------------------------------- report
def _environment(switch_interval: float, viewport: dict, scale: float, browser_version: str) -> dict:
    import numpy

    return {
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "switch_interval_s": sys.getswitchinterval(),
        "switch_interval_requested_s": switch_interval,
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
        "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
        "browser": f"headless chromium {browser_version} (playwright), WebGL by SwiftShader",
        "viewport": dict(viewport, device_scale_factor=scale),
    }


def _thread_count() -> int | None:
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return None


def _verdict(window: dict) -> dict:
    checks = {
        "rate": window["rate_hz"] >= TARGETS["rate_hz_min"],
        "tick_p99": window["tick_p99_us"] <= TARGETS["tick_p99_us_max"],
        "no_miss_bursts": window["longest_miss_burst"] <= TARGETS["longest_miss_burst_max"],
        "no_dropped_ticks": window["dropped_ticks"] <= TARGETS["dropped_ticks_max"],
        "no_fault": window["fault"] is None,
    }
    checks["all"] = all(checks.values())
    return checks


_ROWS = (
    ("control rate [Hz]", "rate_hz", "{:.1f}"),
    ("real-time factor", "real_time_factor", "{:.3f}"),
    ("tick compute p50 [us]", "tick_p50_us", "{:.0f}"),
    ("tick compute p99 [us]", "tick_p99_us", "{:.0f}"),
    ("tick compute max [us]", "tick_max_us", "{:.0f}"),
    ("tick interval p99 [us]", "interval_p99_us", "{:.0f}"),
    ("tick interval max [us]", "interval_max_us", "{:.0f}"),
    ("missed deadlines", "missed_deadlines", "{:d}"),
    ("longest miss burst", "longest_miss_burst", "{:d}"),
    ("dropped ticks", "dropped_ticks", "{:d}"),
)


#: Windows in run order: (key in the result, column title).
WINDOWS = (("loop_only", "loop alone"), ("no_browser", "no browser"), ("browser", "browser"))


def format_report(result: dict) -> str:
    """The printed table of a result (columns: the windows; ratio = browser / no browser)."""
    windows = [(title, result[key]) for key, title in WINDOWS if key in result]
    base, brow = result["no_browser"], result["browser"]
    lines = [f"{'':32s}" + "".join(f"{t:>12s}" for t, _ in windows) + f"{'ratio':>8s}"]
    for name, key, fmt in _ROWS:
        a, b = base[key], brow[key]
        ratio = f"{b / a:8.2f}" if isinstance(a, float) and a > 0 else ""
        lines.append(f"{name:32s}" + "".join(f"{fmt.format(w[key]):>12s}" for _, w in windows)
                     + ratio)

    def cores(w, key):
        cpu = w["cpu"]
        if key == "this process":
            return cpu["by_command_cores"].get("this process", math.nan)
        if key == "chromium":
            return sum(v for k, v in cpu["by_command_cores"].items() if k.startswith("chrom"))
        return cpu.get(key, math.nan)

    for name, key in (("loop thread [cores]", "loop_thread_cores"),
                      ("this process [cores]", "this process"),
                      ("chromium, all processes [cores]", "chromium"),
                      ("other processes [cores]", "other_processes_cores")):
        lines.append(f"{name:32s}" + "".join(f"{cores(w, key):12.2f}" for _, w in windows))
    lines.append(f"{'vCPU steal by the host [cores]':32s}"
                 + "".join(f"{w['cpu']['steal_cores']:12.3f}" for _, w in windows))
    lines.append(f"{'GC gen2 pauses, max [ms]':32s}" + "".join(
        f"{w['gc']['gen2']['count']:5d}, {w['gc']['gen2']['max_ms']:5.1f}" for _, w in windows))
    lines.append(f"{'GC gen0+1 pauses, max [ms]':32s}" + "".join(
        f"{w['gc']['gen0']['count'] + w['gc']['gen1']['count']:5d}, "
        f"{max(w['gc']['gen0']['max_ms'], w['gc']['gen1']['max_ms']):5.1f}" for _, w in windows))
    for title, w in windows:
        c = w.get("miss_causes")
        if c:
            lines.append(
                f"misses, {title}: wake-up after sleep p50 {c['wake_p50_us']:.0f} / p99 "
                f"{c['wake_p99_us']:.0f} / max {c['wake_max_us']:.0f} us; {c['burst_starts']} "
                f"bursts start with {c['burst_starts_compute_dominated']} compute-dominated "
                f"({c['burst_starts_compute_over_1ms']} over 1 ms), the rest late wake-ups")
    machine = [(title, w.get("machine")) for title, w in windows]
    if any(m for _, m in machine):
        lines.append("the machine itself (cyclictest, C, SCHED_FIFO 90, every CPU, 1 ms period):")
        for title, m in machine:
            if m:
                lines.append(
                    f"  {title}: wake-up late p50 {m['latency_p50_us']:.0f} / p99 "
                    f"{m['latency_p99_us']:.0f} / max {m['latency_max_us']:.0f} us; "
                    f"{m['wakeups_over_500us']} over 0.5 ms, {m['wakeups_over_1ms']} over 1 ms "
                    f"(of {m['wakeups']})")
    elif result.get("machine_noise", {}).get("unavailable") not in (None, "not asked"):
        lines.append(f"machine noise not measured: {result['machine_noise']['unavailable']}")
    pre = [w["cpu"].get("loop_thread_preemptions") for _, w in windows]
    if None not in pre:
        lines.append(f"{'loop thread preemptions':32s}" + "".join(f"{n:12d}" for n in pre))
    for title, w in windows:
        threads = w["cpu"].get("this_process_by_thread_cores", {})
        top = sorted(threads.items(), key=lambda kv: -kv[1])[:4]
        lines.append(f"this process by thread, {title} [cores]: "
                     + ", ".join(f"{k} {v:.2f}" for k, v in top))
    chrome = {k: v for k, v in brow["cpu"]["by_command_cores"].items() if k.startswith("chrom")}
    lines.append("chromium by process, browser [cores]: "
                 + ", ".join(f"{k[9:]} {v:.2f}" for k, v in sorted(chrome.items(), key=lambda kv: -kv[1])))
    s = brow["slider"]
    lines.append(
        f"slider {s['label']!r}: {s['mouse_moves']} mouse moves "
        f"({s['mouse_moves'] / brow['wall_s']:.1f}/s, each call p50 {s['mouse_move_call_p50_ms']:.0f} ms "
        f"/ max {s['mouse_move_call_max_ms']:.0f} ms), "
        f"{s['admittance_changes_at_controller']} admittance changes reached the controller "
        f"({s['distinct_values']} distinct values), latency p50 {s['latency_p50_ms']:.0f} ms / "
        f"max {s['latency_max_ms']:.0f} ms; page {s['page_value']:g} = controller "
        f"{s['controller_value']:g}: {s['page_matches_controller']}")
    lines.append(f"page frame rate: {brow['page_fps']:.1f} fps (requestAnimationFrame)")
    env = result["environment"]
    lines.append(
        f"setup: {env['cpu_count']} cores, {env['browser']}, viewport {env['viewport']['width']}x"
        f"{env['viewport']['height']} @{env['viewport']['device_scale_factor']:g}, "
        f"switch interval {env['switch_interval_s'] * 1e3:g} ms, OPENBLAS_NUM_THREADS="
        f"{env['OPENBLAS_NUM_THREADS']}, OMP_NUM_THREADS={env['OMP_NUM_THREADS']}, "
        f"{result['seconds']:g} s per window; load average at start "
        f"{result.get('load_average_1min_at_start') or math.nan:.2f}")
    rt = result.get("realtime")
    if rt is not None:
        lines.append("scheduling: " + (rt["summary"] if rt["requested"] else "normal (--no-realtime)"))
    lines.append("targets (rate >= 995 Hz, tick p99 <= 1000 us, no two misses in a row, "
                 "no dropped ticks, no fault):")
    for key, title in WINDOWS:
        v = result.get("verdict" if key == "browser" else f"verdict_{key}")
        if v is not None:
            failed = ", ".join(k for k, ok in v.items() if k != "all" and not ok)
            lines.append(f"  {title}: {'MET' if v['all'] else 'NOT MET (' + failed + ')'}")
    return "\n".join(lines)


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
        machine_noise: run ``cyclictest`` beside the loop (``_MachineNoise``;
            needs Debian's rt-tests).

    Raises:
        VdcError: bad arguments, or the slider is not on the page.
        SystemExit: chromium or playwright is missing.
    """
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise InvalidParameter(f"seconds must be positive and finite, got {seconds!r}")
    if not (math.isfinite(switch_interval) and 1e-5 <= switch_interval <= 0.1):
        raise InvalidParameter(f"switch_interval must be within [1e-5, 0.1] s, got {switch_interval!r}")
    if not (math.isfinite(moves_per_s) and 0 < moves_per_s <= 50):
        raise InvalidParameter(f"moves_per_s must be within (0, 50], got {moves_per_s!r}")
    try:
        tb = _browser_helpers()
        import playwright.sync_api  # noqa: F401  (used by the browser process)
    except ImportError as exc:
        raise SystemExit(f"bench --browser needs the playwright package (dev dependency): {exc}")
    chromium = tb.chromium_path()
    if chromium is None:
        raise SystemExit("Chromium not found: apt-get install chromium")
    viewport = dict(viewport or DEFAULT_VIEWPORT)

    from app.dashboard import Dashboard, dashboard_loop_config
    from app.runtime.loop import ControlLoop

    old_interval = sys.getswitchinterval()
    sys.setswitchinterval(switch_interval)
    loop = ControlLoop(dashboard_loop_config(realtime))
    rec = _TickRecorder(loop, int(seconds * 1000 * 1.2) + 2000)
    rec.install()
    loop.start()
    dash = Dashboard(loop, host="127.0.0.1", port=port, switch_interval=switch_interval)
    result: dict = {"seconds": float(seconds)}
    noise = None
    if machine_noise:
        import tempfile

        with tempfile.NamedTemporaryFile(prefix="vdc-cyclictest-", suffix=".txt", delete=False) as fh:
            noise = _MachineNoise(fh.name)
    try:
        time.sleep(WARMUP_S)
        result["load_average_1min_at_start"] = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
        result["threads_in_process_at_start"] = _thread_count()
        result["loop_only"] = _measure(loop, rec, seconds, noise=noise)
        dash.start()
        time.sleep(WARMUP_S)
        result["no_browser"] = _measure(loop, rec, seconds, noise=noise)
        status = loop.realtime_status
        result["realtime"] = {"requested": realtime, "control": status.control,
                              "companions": status.companions,
                              "cpu_latency_us": status.cpu_latency_us,
                              "reasons": list(status.reasons), "summary": status.summary()}
        proc = _BrowserProcess(dash.url, chromium, viewport, scale, moves_per_s)
        try:
            version = proc.expect("ready")
            window = _measure(loop, rec, seconds, _slider_window(proc, loop), noise=noise)
            _final_slider_check(proc, loop, window["slider"])
            result["browser"] = window
            result["environment"] = _environment(switch_interval, viewport, scale, version)
        finally:
            proc.close()
    finally:
        dash.stop()
        loop.stop()
        rec.uninstall()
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
        raise RuntimeError("no tick went through the recorder: ControlLoop._run no longer "
                           "calls self._tick(); update app.bench_browser._TickRecorder")
    result["verdict"] = _verdict(result["browser"])
    result["verdict_no_browser"] = _verdict(result["no_browser"])
    result["verdict_loop_only"] = _verdict(result["loop_only"])
    print(format_report(result))
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(result, fh, indent=2)
    return result


__all__ = ["TARGETS", "WINDOWS", "format_report", "run_browser_bench"]
