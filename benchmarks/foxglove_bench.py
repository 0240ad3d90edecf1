"""``vdc-lab bench --foxglove``: what streaming to Foxglove costs the 1 kHz loop.

A benchmark, not a test. One run measures three windows of equal length on
the real :class:`app.runtime.ControlLoop` thread with the settings of
``vdc-lab`` (``dashboard_loop_config``: real-time scheduling unless
``--no-realtime``), in this order:

``loop alone``
    the loop thread only.
``no subscriber``
    the loop and :class:`app.foxglove_live.FoxgloveStream` (server and
    stream thread), no client.
``subscriber``
    a websocket client in a child process (as the Foxglove app is) subscribed
    to every topic, counting the messages and bytes it receives.

Per window, from the loop itself (``browser_bench.measure_window``): rate,
tick compute p50/p99/max, misses and their longest run, dropped ticks, CPU
by thread. The subscriber window adds, per topic, the messages received and
their rate in simulated time (from the messages' log times).
"""

from __future__ import annotations

import asyncio
import json
import multiprocessing
import os
import struct
import sys
import time

from controller.validation import finite_number

from benchmarks.browser_bench import TickRecorder, measure_window

#: The loop runs this long before each window (numba caches, first allocations) [s].
WARMUP_S = 2.0
#: Bound on a failure only: how long the client may take to subscribe [s].
READY_TIMEOUT_S = 120.0
SUBPROTOCOL = "foxglove.sdk.v1"
WINDOWS = (("loop_only", "loop alone"), ("no_subscriber", "no subscriber"),
           ("subscriber", "subscriber"))


def _subscriber(url: str, topics: int, conn) -> None:
    """Child process: subscribe to every topic; count between "go" and "stop"."""

    async def run() -> None:
        import websockets

        async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
            advertised: dict[str, int] = {}
            while len(advertised) < topics:
                message = json.loads(await ws.recv())
                if message["op"] == "advertise":
                    advertised.update({c["topic"]: c["id"] for c in message["channels"]})
            by_sub = dict(enumerate(sorted(advertised)))
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": i, "channelId": advertised[t]} for i, t in by_sub.items()]}))
            await ws.recv()  # streaming has begun
            conn.send(("ready", None))
            counts = {t: [0, 0, None, None] for t in advertised}  # messages, bytes, first, last
            counting = False
            while True:
                if conn.poll():
                    command = conn.recv()
                    if command == "stop":
                        break
                    counting = True
                try:
                    data = await asyncio.wait_for(ws.recv(), 0.05)
                except asyncio.TimeoutError:
                    continue
                if counting and isinstance(data, bytes) and data[0] == 1:
                    sub, log_time = struct.unpack_from("<IQ", data, 1)
                    c = counts[by_sub[sub]]
                    c[0] += 1
                    c[1] += len(data)
                    c[2] = log_time if c[2] is None else c[2]
                    c[3] = log_time
            conn.send(("counts", counts))

    asyncio.run(run())


def _subscribed_window(conn):
    """``during`` for ``measure_window``: the client counts for the window."""

    def during(deadline: float, end_window) -> dict:
        conn.send("go")
        time.sleep(max(0.0, deadline - time.perf_counter()))
        end_window()
        conn.send("stop")
        if not conn.poll(60.0):
            raise RuntimeError("the subscriber sent no counts")
        _, counts = conn.recv()
        topics = {}
        for topic, (n, size, first, last) in sorted(counts.items()):
            span = (last - first) * 1e-9 if n > 1 else float("nan")
            topics[topic] = {"messages": n, "bytes": size,
                             "rate_hz_simulated": (n - 1) / span if n > 1 and span > 0 else 0.0}
        return {"client": {"topics": topics,
                           "messages": sum(t["messages"] for t in topics.values()),
                           "bytes": sum(t["bytes"] for t in topics.values())}}

    return during


def run_foxglove_bench(seconds: float = 20.0, json_path: str | None = None, *,
                       realtime: bool = True, port: int = 0) -> dict:
    """Measure the loop alone, streaming with no subscriber and with one; print, write JSON."""
    seconds = finite_number(seconds, "seconds", 0.0, low_open=True)
    from dataclasses import asdict

    from app.dashboard import dashboard_loop_config
    from app.foxglove_live import FoxgloveStream
    from app.runtime import ControlLoop

    loop = ControlLoop(dashboard_loop_config(realtime))
    rec = TickRecorder(int(seconds * 1000 * 1.2) + 2000, clock=lambda: loop.sim.meas.t)
    loop.add_tick_observer(rec)
    stream = FoxgloveStream(loop, port=port)
    result: dict = {"seconds": float(seconds), "rates": asdict(stream.rates),
                    "load_average_1min_at_start": os.getloadavg()[0]}
    child = None
    loop.start()
    try:
        time.sleep(WARMUP_S)
        result["loop_only"] = measure_window(loop, rec, seconds)
        stream.start()
        time.sleep(WARMUP_S)
        result["no_subscriber"] = measure_window(loop, rec, seconds)
        result["streamed_without_subscriber"] = dict(stream.sent)
        ctx = multiprocessing.get_context("spawn")
        conn, child_conn = ctx.Pipe()
        child = ctx.Process(target=_subscriber, args=(stream.url, len(stream.topics), child_conn),
                            name="vdc-foxglove-subscriber", daemon=True)
        child.start()
        if not conn.poll(READY_TIMEOUT_S):
            raise RuntimeError("the subscriber did not subscribe")
        conn.recv()
        loop.raise_companion_threads()
        time.sleep(WARMUP_S)
        result["subscriber"] = measure_window(loop, rec, seconds, _subscribed_window(conn))
        status = loop.realtime_status
        result["realtime"] = {"requested": realtime, "summary": status.summary()}
    finally:
        if child is not None:
            child.join(timeout=10.0)
            if child.is_alive():
                child.terminate()
        stream.stop()
        loop.stop()
        loop.remove_tick_observer(rec)
    result["load_average_1min_at_end"] = os.getloadavg()[0]
    result["environment"] = {"cpu_count": os.cpu_count(), "python": sys.version.split()[0],
                             "switch_interval_s": sys.getswitchinterval()}
    print(format_report(result))
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(result, fh, indent=2)
    return result


_ROWS = (("control rate [Hz]", "rate_hz", "{:.1f}"),
         ("tick compute p50 [us]", "tick_p50_us", "{:.0f}"),
         ("tick compute p99 [us]", "tick_p99_us", "{:.0f}"),
         ("tick compute max [us]", "tick_max_us", "{:.0f}"),
         ("missed deadlines", "missed_deadlines", "{:d}"),
         ("longest miss burst", "longest_miss_burst", "{:d}"),
         ("dropped ticks", "dropped_ticks", "{:d}"))


def format_report(result: dict) -> str:
    """The printed table: one column per window, then the subscriber's topics."""
    windows = [(title, result[key]) for key, title in WINDOWS]
    lines = [f"{'':26s}" + "".join(f"{t:>15s}" for t, _ in windows)]
    for name, key, fmt in _ROWS:
        lines.append(f"{name:26s}" + "".join(f"{fmt.format(w[key]):>15s}" for _, w in windows))
    lines.append(f"{'loop thread [cores]':26s}"
                 + "".join(f"{w['cpu']['loop_thread_cores']:15.2f}" for _, w in windows))
    threads = result["subscriber"]["cpu"].get("this_process_by_thread_cores", {})
    lines.append("this process by thread, subscriber [cores]: " + ", ".join(
        f"{k} {v:.2f}" for k, v in sorted(threads.items(), key=lambda kv: -kv[1])[:4]))
    client = result["subscriber"]["client"]
    lines.append(f"subscriber received {client['messages']} messages, "
                 f"{client['bytes'] / 1e6:.1f} MB in {result['seconds']:g} s; per topic "
                 "(messages, rate in simulated time):")
    for topic, t in client["topics"].items():
        lines.append(f"  {topic:18s}{t['messages']:7d}{t['rate_hz_simulated']:9.1f} Hz")
    lines.append(f"stated rates [Hz]: {result['rates']}; {result['seconds']:g} s per window; "
                 f"load average {result['load_average_1min_at_start']:.2f} at start, "
                 f"{result['load_average_1min_at_end']:.2f} at end")
    lines.append("scheduling: " + (result["realtime"]["summary"] if result["realtime"]["requested"]
                                   else "normal (--no-realtime)"))
    return "\n".join(lines)


__all__ = ["WINDOWS", "format_report", "run_foxglove_bench"]
