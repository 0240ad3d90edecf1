"""The 1 kHz control loop: plant, observer and controller; commands in, snapshots out.

Contract
    UI threads call the setters (``set_admittance``, ``set_drag_target``, ...):
    each validates its input in the caller's thread (bad input raises
    :class:`~controller.errors.VdcError` and changes nothing) and posts a
    command; the control thread applies commands between ticks, never during
    one. Every 10th tick it publishes a read-only :class:`Snapshot`; the
    records are the ``record`` and ``history`` rings (``app.runtime.record``).
    Tick observers (``add_tick_observer``) learn each tick's timing.

One tick (1 ms of simulated time)::

    commands are applied
    human wrench from the drag spring (or its release ramp), plus a scripted push
    plant.step(tau_motor, human_wrench)       -> sensors
    fault monitor check                       (app.runtime.faults)
    observer, f_e source, controller          -> tau_motor   (eqs. 11-41)
    the tick is recorded; every 10th tick a Snapshot is published

Faults: on a fault the loop enters a safe damped hold (the plant's gravity
through the springs plus motor damping; human and scripted inputs are
ignored), the snapshot's ``fault`` gives the reason, and ``resume()``
re-anchors observer and controller at the current state and re-arms the
monitor once the arm has come to rest in the hold (a bumpless switch). Any
exception inside a tick becomes a fault; nothing stops the thread. After a
simulation divergence the state is garbage, so the simulation is reset to its
start pose at rest, exactly like ``reset()`` (simulated time and the logs
restart at 0), and then held in the fault.

Pacing and real time: ``app.runtime.pacing`` (absolute deadlines, missed and
dropped ticks, ``wait_between_ticks`` for UI threads) and
``app.runtime.realtime`` (``SCHED_FIFO``, CPU latency, companion threads).
"""

from __future__ import annotations

import collections
import logging
import queue
import threading
from typing import Callable

import numpy as np

from controller.errors import InvalidParameter

from app.plant import CONTROL_PERIOD
from app.simulation import Simulation
from app.tare import TareAverage

from .config import LoopConfig
from .drag import HumanDrag
from .faults import FaultInjector, FaultMonitor, fault_limits_for
from .hold import SafeHold
from .pacing import Pacer, TickInfo
from .push import ScriptedPush
from .realtime import RealtimeSession, RealtimeStatus
from .record import HISTORY_FIELDS, RECORD_FIELDS, TickRing
from .snapshot import LinkPoses, Snapshot
from .stability import StabilityGuard
from ._loop_commands import LoopCommands
from ._loop_outputs import _HISTORY_EVERY, RECENT_SNAPSHOTS, LoopOutputs
from ._loop_tick import LoopTick

log = logging.getLogger(__name__)


class ControlLoop(LoopCommands, LoopTick, LoopOutputs):
    """Plant + observer + controller at 1 kHz; thread-safe commands and snapshots.

    Its parts: the setters (``_loop_commands``), the tick and its faults
    (``_loop_tick``), the record and the snapshots (``_loop_outputs``); here
    its state, the command queue, the tick timing and the thread."""

    def __init__(self, config: LoopConfig | None = None) -> None:
        self.config = config or LoopConfig()
        if not isinstance(self.config, LoopConfig):
            raise InvalidParameter(f"config must be LoopConfig, got {type(self.config).__name__}")
        self._commands: queue.SimpleQueue[Callable[[], None]] = queue.SimpleQueue()
        self._snapshot_lock = threading.Lock()
        self._recent: collections.deque[Snapshot] = collections.deque(maxlen=RECENT_SNAPSHOTS)
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._pacer = Pacer(CONTROL_PERIOD, self.config.max_catch_up)
        self._realtime = RealtimeSession(self.config.realtime)
        self.sim = Simulation(self.config.simulation)
        n = self.sim.arm.nv
        self._history = TickRing(HISTORY_FIELDS, self.config.history_seconds * 1000 / _HISTORY_EVERY, n)
        self._record = TickRing(RECORD_FIELDS, self.config.record_seconds * 1000, n)
        self._link_poses = LinkPoses(self.sim)
        self._publish_count = 0
        self._tick_stats = (0.0, 0.0, 0.0)  # p50 [s], p99 [s], rate [Hz]
        self._paused = False
        self._pending_steps = 0
        cfg = self.config
        self._drag = HumanDrag(cfg.drag_stiffness, cfg.drag_damping, cfg.max_human_force,
                               cfg.release_ramp)
        self._hold = SafeHold()
        self._push = ScriptedPush()
        self._warnings: collections.deque[str] = collections.deque(maxlen=5)
        self._injector = FaultInjector()
        self._monitor = FaultMonitor(self.config.faults or fault_limits_for(self.sim))
        self._monitor_warning: str | None = None
        self._traj_cache = (None, np.zeros((0, 3)))
        self._stability = StabilityGuard(torque_limit=self.sim.plant.params.joints.torque_limit)
        self._tare: TareAverage | None = None
        self._reset_state()

    def _reset_state(self) -> None:
        sim = self.sim
        # Look at the start pose before the reset's torque zeroing runs: an
        # obstacle whose surface is above the tool there (set while the tool
        # was dragged up) would throw the arm out at once, a divergence on
        # every reset. Start clean without it.
        start = sim.plant.reset(np.asarray(sim.config.q0))
        if start.in_contact:
            height = sim.plant.obstacle_height
            sim.plant.set_obstacle(enabled=False)
            self._warnings.append(f"obstacle at {height:.3f} m disabled: it cuts through the "
                                  f"tool's start position at {start.tool_position[2]:.3f} m")
        sim.reset()
        self._history.clear()
        self._record.clear()
        self._drag.clear()
        self._hold.clear()
        self._push.abort("the simulation was reset")
        self._monitor.rearm(self.sim.meas)
        self._stability.reset()
        self._tare = None
        self._publish()

    # --------------------------------------------------------------- commands
    def _post(self, fn: Callable[[], None]) -> None:
        self._commands.put(fn)
        if not self.running and self._apply_commands():
            self._publish()

    def _apply_commands(self) -> int:
        applied = 0
        while True:
            try:
                fn = self._commands.get_nowait()
            except queue.Empty:
                return applied
            applied += 1
            try:
                fn()
            except Exception as exc:  # a command must never kill the loop
                log.exception("command failed")
                self._warnings.append(f"command failed: {exc}")

    # --------------------------------------------------------- tick timing
    def add_tick_observer(self, fn: Callable[[TickInfo], None]) -> None:
        """Call ``fn(TickInfo)`` after every tick that advanced (in the
        control thread: keep it to a few microseconds, never block)."""
        if not callable(fn):
            raise InvalidParameter(f"a tick observer must be callable, got {fn!r}")
        self._pacer.observers = self._pacer.observers + [fn]

    def remove_tick_observer(self, fn: Callable[[TickInfo], None]) -> None:
        self._pacer.observers = [f for f in self._pacer.observers if f != fn]

    @property
    def missed_deadlines(self) -> int:
        """Ticks of the thread that ended after their deadline."""
        return self._pacer.missed_deadlines

    @property
    def longest_miss_burst(self) -> int:
        """Most consecutive missed deadlines."""
        return self._pacer.longest_miss_burst

    @property
    def dropped_ticks(self) -> int:
        """Ticks skipped because the thread was too far behind."""
        return self._pacer.dropped_ticks

    @property
    def envelope(self):
        """The measured admittance envelope the controller refuses values by (None: none)."""
        return self.sim.controller.gains.limits.envelope

    # ----------------------------------------------------------------- thread
    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def thread_id(self) -> int | None:
        """Native id of the running control thread (None when stopped)."""
        return self._thread.native_id if self.running else None

    def run_ticks(self, n: int) -> None:
        """Run ``n`` ticks synchronously, as fast as possible (headless use)."""
        if self.running:
            raise InvalidParameter("run_ticks is for a stopped loop; the thread is running")
        pacer = self._pacer
        for _ in range(int(n)):
            if pacer.timed(self._tick):
                pacer.notify(False)

    def start(self) -> None:
        if self.running:
            return
        self._stop.clear()
        self._realtime.open()
        started = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(started,),
                                        name="vdc-control-1kHz", daemon=True)
        self._thread.start()
        started.wait(2.0)  # the status is complete once the thread has asked
        if self.config.realtime is not None:
            self.raise_companion_threads()
            log.info("real time: %s", self._realtime.status.summary())

    def _run(self, started: threading.Event) -> None:
        self._realtime.claim()
        started.set()
        self._pacer.run(self._tick, self._stop)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._thread = None
        self._realtime.close()

    @property
    def realtime_status(self) -> RealtimeStatus:
        """What the running thread got of ``LoopConfig.realtime``."""
        return self._realtime.status

    def raise_companion_threads(self) -> int:
        """Put the process's Python threads not yet raised (viser's, the
        dashboard's, the main thread) at ``companion_priority``.

        Call after starting threads; cheap when there is nothing new (one
        ``threading.enumerate``). Returns how many threads were raised now.
        """
        tid = self.thread_id
        return 0 if tid is None else self._realtime.raise_companions(tid)

    def wait_between_ticks(self, budget: float = 3e-4, timeout: float = 0.05) -> None:
        """Block until the control thread sleeps with at least ``budget`` [s]
        before its next tick (at most ``timeout`` [s]; at once if the thread
        is not running): ``Pacer.wait_between_ticks``."""
        self._pacer.wait_between_ticks(lambda: self.running, budget, timeout)


__all__ = ["ControlLoop"]
