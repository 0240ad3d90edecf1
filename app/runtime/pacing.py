"""Pacing of the 1 kHz thread: absolute deadlines, missed-deadline accounting,
tick statistics and the "between ticks" window for UI threads.

Contract
    :meth:`Pacer.run` calls ``tick()`` against absolute deadlines
    ``t0 + (k + 1) * period`` of wall-clock time until ``stop`` is set. A tick
    that ends after its deadline is a missed deadline; the following ticks run
    back to back to catch up. More than ``max_catch_up`` periods behind, the
    backlog is dropped (counted in ``dropped_ticks``) and the schedule
    re-anchored: simulated time then lags wall-clock time, it never jumps.
    After each tick that advanced, every tick observer gets a :class:`TickInfo`.

    :meth:`Pacer.wait_between_ticks` lets a UI thread start a piece of work
    only while the control thread sleeps (see its docstring).
"""

from __future__ import annotations

import collections
import threading
import time
from typing import Callable, NamedTuple

import numpy as np


class TickInfo(NamedTuple):
    """What a tick observer learns about one tick (read-only).

    Attributes:
        compute_s: the tick's compute time [s].
        end: when it ended [s, ``time.perf_counter``].
        missed: it ended after its deadline (always False for ticks run by
            ``ControlLoop.run_ticks``, which have no deadline).
    """

    compute_s: float
    end: float
    missed: bool


class Pacer:
    """Deadline bookkeeping of one control thread (see the module docstring).

    Attributes:
        period: the control period [s].
        max_catch_up: periods the thread may run late before dropping them.
        missed_deadlines: ticks that ended after their deadline.
        longest_miss_burst: most consecutive missed deadlines.
        dropped_ticks: ticks skipped when too far behind.
        between_ticks, next_tick_at, last_tick_s: read by UI threads without a
            lock (``wait_between_ticks``): a stale value costs one wrong
            guess of the gap, never a wrong result.
    """

    def __init__(self, period: float, max_catch_up: int,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.period = float(period)
        self.max_catch_up = int(max_catch_up)
        self._clock, self._sleep = clock, sleep
        self.missed_deadlines = 0
        self.longest_miss_burst = 0
        self.dropped_ticks = 0
        self.between_ticks = False
        self.next_tick_at = 0.0
        self.last_tick_s = 0.0
        self.observers: list[Callable[[TickInfo], None]] = []
        self.tick_times: collections.deque[float] = collections.deque(maxlen=1000)
        self.tick_stamps: collections.deque[float] = collections.deque(maxlen=1000)

    def timed(self, tick: Callable[[], bool]) -> bool:
        """Run ``tick()``; when it advanced, log its compute time and end."""
        start = self._clock()
        ticked = tick()
        if ticked:
            end = self._clock()
            self.last_tick_s = end - start
            self.tick_times.append(self.last_tick_s)
            self.tick_stamps.append(end)
        return ticked

    def notify(self, missed: bool) -> None:
        """Tell the observers about the last tick."""
        if self.observers:
            info = TickInfo(self.last_tick_s, self.tick_stamps[-1], missed)
            for fn in self.observers:
                fn(info)

    def run(self, tick: Callable[[], bool], stop: threading.Event) -> None:
        """Tick against absolute deadlines until ``stop`` is set (module docstring)."""
        period, clock = self.period, self._clock
        deadline = clock()
        burst = 0
        while not stop.is_set():
            ticked = self.timed(tick)
            deadline += period
            now = clock()
            late = now - deadline
            missed = late > 0.0
            if missed:
                self.missed_deadlines += 1
                burst += 1
                self.longest_miss_burst = max(self.longest_miss_burst, burst)
            else:
                burst = 0
            if ticked:
                self.notify(missed)
            if late > self.max_catch_up * period:
                self.dropped_ticks += int(late / period)
                deadline = now
            elif late < 0:
                self.next_tick_at = deadline
                self.between_ticks = True
                self._sleep(-late)
                self.between_ticks = False

    def wait_between_ticks(self, running: Callable[[], bool], budget: float = 3e-4,
                           timeout: float = 0.05) -> None:
        """Block until the control thread sleeps with at least ``budget`` [s]
        before its next tick (at most ``timeout`` [s]; at once while
        ``running()`` is False).

        For UI threads, before each piece of their work (keep pieces shorter
        than ``budget``): a thread that holds the GIL while a tick computes
        stretches the tick by a switch interval each time the tick hands the
        GIL over (every MuJoCo call does).
        """
        clock = self._clock
        give_up = clock() + timeout
        while running():
            now = clock()
            if now >= give_up:
                return
            if self.between_ticks and self.next_tick_at - now >= budget:
                return
            # Sleep past the end of the next tick (its start plus the last
            # tick's length), then look again.
            wake = max(self.next_tick_at, now) + self.last_tick_s + 2e-5
            self._sleep(min(max(wake - now, 5e-5), give_up - now))

    def tick_statistics(self) -> tuple[float, float, float]:
        """(p50 [s], p99 [s], rate [Hz]) over the last 1000 ticks.

        p50 and p99 as ``np.percentile`` (linear interpolation) from one
        partition: ``np.percentile`` costs ~30 us per call on 1000 samples.
        """
        times = np.fromiter(self.tick_times, float) if self.tick_times else np.zeros(1)
        last = times.size - 1
        ranks = (0.50 * last, 0.99 * last)
        lows = [int(r) for r in ranks]
        highs = [min(lo + 1, last) for lo in lows]
        part = np.partition(times, sorted({*lows, *highs}))
        p50, p99 = (part[lo] + (r - lo) * (part[hi] - part[lo])
                    for r, lo, hi in zip(ranks, lows, highs))
        stamps = self.tick_stamps
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 10 else 0.0
        return float(p50), float(p99), float(rate)


__all__ = ["Pacer", "TickInfo"]
