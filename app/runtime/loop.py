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
import io
import logging
import queue
import threading
from typing import Callable

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter, RefusedCommand, SimulationDiverged
from controller.posture import check_posture_gains
from controller.validation import choice, finite_number, finite_vector, whole_number

from app.plant import CONTROL_PERIOD
from app.push import PushProfile
from app.simulation import SCENARIOS, Simulation
from app.tare import DEFAULT_TARE_S, TareAverage, apply_tare, motion_refusal, refuse_tare

from .config import LoopConfig
from .drag import HumanDrag
from .faults import FaultInjector, FaultMonitor, InjectedFault, fault_limits_for
from .hold import SafeHold, reanchor
from .pacing import Pacer, TickInfo
from .push import ScriptedPush
from .realtime import RealtimeSession, RealtimeStatus
from .record import HISTORY_FIELDS, RECORD_FIELDS, TickRing
from .snapshot import LinkPoses, Snapshot
from .stability import StabilityGuard

log = logging.getLogger(__name__)

_SNAPSHOT_EVERY = 10  # ticks between published snapshots (100 Hz)
_HISTORY_EVERY = 10  # ticks between history samples (100 Hz)
#: Snapshots kept for ``recent_snapshots`` (0.64 s at 100 Hz).
RECENT_SNAPSHOTS = 64


class ControlLoop:
    """Plant + observer + controller at 1 kHz; thread-safe commands and snapshots."""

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
        self._stability = StabilityGuard()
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

    def set_admittance(self, params: AdmittanceParameters) -> None:
        """Switch M_d, D_d, K_d (bumpless, see the controller)."""
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
        # Refuse here, in the caller's thread, so the UI can show why.
        self.sim.check_admittance(params)
        self._post(lambda: self.sim.set_admittance(params))

    def set_force_source(self, source: str) -> None:
        self.sim.check_force_source(source)  # refused in the caller's thread, like set_admittance
        self._post(lambda: self.sim.set_force_source(source))

    def set_controller(self, name: str) -> None:
        """Run the control law ``name`` (``app.choices.CONTROLLER_NAMES``) from
        the current state on (``Simulation.set_controller``).

        The law is built here, in the caller's thread (tens of ms, far more
        than a tick), and refused here (``InvalidParameter``, ``RefusedCommand``)
        with the running law untouched; the control thread only starts it
        between two ticks. An admittance posted in between is rendered by a
        law built again for it.
        """
        sim = self.sim
        admittance = sim.admittance
        law = sim.build_controller(name, admittance)

        def apply() -> None:
            fresh = law if sim.admittance is admittance else sim.build_controller(name)
            sim.set_controller(name, fresh)

        self._post(apply)

    def set_scenario(self, scenario: str) -> None:
        choice(scenario, "scenario", SCENARIOS)
        self._post(lambda: self.sim.set_scenario(scenario))

    def set_obstacle(self, enabled: bool, height: float) -> None:
        """Obstacle on or off, its top at ``height`` [m] in [-0.5, 1.5]."""
        height = finite_number(height, "obstacle height [m]", -0.5, 1.5)
        self._post(lambda: self.sim.plant.set_obstacle(enabled=bool(enabled), height=height))

    def set_drag_target(self, position: np.ndarray | None) -> None:
        """Gizmo position [m] in world (within 2 m of the home pose), or None when released."""
        if position is None:
            self._post(self._release_drag)
            return
        p = finite_vector(position, "drag target [m]", 3)
        if np.linalg.norm(p - self.sim.x_home) > 2.0:
            raise InvalidParameter("drag target is more than 2 m from the robot")
        self._post(lambda: setattr(self._drag, "target", p))

    def _release_drag(self) -> None:
        self._drag.release(self.sim.meas.t, self.sim.human)

    def start_push(self, profile) -> None:
        """Apply the scripted push ``profile`` (``app.push.PushProfile``) from
        the next tick on, added to the drag's human wrench; ``push_trace()``
        records it. Refused (``RefusedCommand``, with the reason) while a push
        runs or the loop holds in a fault."""
        if not isinstance(profile, PushProfile):
            raise InvalidParameter(f"expected a PushProfile, got {type(profile).__name__}")
        self._refuse_push()

        def apply() -> None:
            self._refuse_push()  # a second start posted before the first was applied
            self._push.start(profile, self.sim)

        self._post(apply)

    def _refuse_push(self) -> None:
        if self._push.running:
            raise RefusedCommand(f"a push is already running ({self._push.profile.describe()}); "
                                 "wait for it to end or stop it")
        if self._hold.reason is not None:
            raise RefusedCommand(f"the loop holds in a fault ({self._hold.reason}); resume first")

    def stop_push(self) -> None:
        """Stop the running push (its trace keeps the rows so far)."""
        self._post(lambda: self._push.abort("stopped by the user"))

    def push_trace(self):
        """The last push as recorded so far (``app.push.PushTrace``, copies), or None."""
        return self._push.trace()

    def set_drag_stiffness(self, stiffness: float) -> None:
        """Spring between gizmo and tool [N/m], in (0, 5000]."""
        k = finite_number(stiffness, "drag stiffness [N/m]", 0.0, 5000.0, low_open=True)
        self._post(lambda: setattr(self._drag, "stiffness", k))

    def tare(self, kind: str, seconds: float = DEFAULT_TARE_S) -> None:
        """Zero the F/T sensor (``"ft"``) or the joint torque sensors
        (``"torque"``) at the current pose (``app.tare``), averaged over
        ``seconds`` [s] of ticks by the control thread. Refused
        (``RefusedCommand``, with the reason) here while the arm moves, is
        pushed, paused or held, and by the control thread if that starts before
        or during the window (a warning then says so)."""
        average = TareAverage(kind, seconds, n_joints=self.sim.arm.nv)
        if self._paused:
            raise RefusedCommand("not zeroed: the loop is paused; resume it first")
        if self._hold.reason is not None:
            raise RefusedCommand("not zeroed: the arm is in the fault hold; resume it first")
        refuse_tare(self.sim, average.kind)
        self._post(lambda: self._start_tare(average))

    def _start_tare(self, average: TareAverage) -> None:
        reason = motion_refusal(self.sim, self.sim.meas, average.kind)
        if reason is not None:
            self._warnings.append(reason)
            return
        self._tare = average

    def _tare_tick(self, meas) -> None:
        average = self._tare
        reason = average.add(self.sim, meas)
        if reason is not None:
            self._tare = None
            self._warnings.append(reason)
        elif average.done:
            self._tare = None
            message = apply_tare(self.sim, average)
            log.info(message)

    def set_posture_gains(self, stiffness: float, damping: float) -> None:
        """Null-space posture stiffness k_p [1/s] and damping k_v [-] (eq. 35,
        ``controller.posture``), blended bumplessly; ``InvalidParameter`` outside
        their ranges."""
        kp, kv = check_posture_gains(stiffness, damping)
        if not hasattr(self.sim.controller, "set_posture_gains"):
            raise RefusedCommand("this controller has no null-space posture term")
        self._post(lambda: self.sim.controller.set_posture_gains(kp, kv))

    def pause(self) -> None:
        self._post(lambda: setattr(self, "_paused", True))

    def resume(self) -> None:
        """Unpause; after a fault, leave the hold once the arm is at rest
        (``app.runtime.hold``)."""
        def apply() -> None:
            self._paused = False
            self._hold.request_resume(self.sim.meas.t)

        self._post(apply)

    def inject_fault(self, kind: str, **kw) -> None:
        """Inject a fault (:class:`~app.runtime.faults.InjectedFault`: kind and options).

        Validated here (VdcError); applied between ticks. Injections survive
        ``reset`` and ``resume`` (they are broken hardware) until ``clear_faults``.
        """
        spec = InjectedFault(kind, **kw)
        self._post(lambda: self._injector.inject(spec))

    def clear_faults(self) -> None:
        """Stop every injected fault (a latched fault still needs ``resume``)."""
        self._post(self._injector.clear)

    def single_step(self, n: int = 1) -> None:
        """Pause and advance exactly ``n`` ticks (1..10000)."""
        n = whole_number(n, "single_step ticks", 1, 10000)

        def apply() -> None:
            self._paused = True
            self._pending_steps += n

        self._post(apply)

    def reset(self) -> None:
        self._post(self._reset_state)

    # ------------------------------------------------------------------- tick
    def _tick(self) -> bool:
        """One control tick; False when paused (nothing advanced)."""
        if self._apply_commands() and self._paused:
            self._publish()  # a paused loop still shows what the user changed
        if self._paused:
            if self._pending_steps == 0:
                return False
            self._pending_steps -= 1
        try:
            if self._hold.reason is not None:
                self._hold_tick()
            else:
                self._control_tick()
        except SimulationDiverged:
            self._recover_from_divergence(
                f"simulation divergence: the physics became non-finite at t={self.sim.plant.time:.3f} s")
        except Exception as exc:  # nothing kills the control thread
            if self._hold.reason is None:
                log.exception("control tick failed")
                self._enter_fault(f"control error: {type(exc).__name__}: {exc}")
            else:  # the hold itself failed: start over from a sane state
                log.exception("safe hold failed")
                self._recover_from_divergence(f"safe hold failed: {type(exc).__name__}: {exc}")
        return True

    def _control_tick(self) -> None:
        """``Simulation.step`` with the fault injector and monitor between
        the plant and ``Simulation.control``."""
        sim, inj = self.sim, self._injector
        human = sim.human = inj.wrench(self._drag.wrench(sim.meas) + self._push.wrench())
        tau = inj.command(sim.tau)
        meas = sim.meas = inj.measurement(sim.plant.step(tau, human))
        inj.tick()
        self._push.observe(meas, human, sim.admittance)
        monitor = self._monitor
        reason = monitor.check(meas, tau, sim.force_source)
        if monitor.warning != self._monitor_warning:
            self._monitor_warning = monitor.warning
            if monitor.warning is not None:
                self._warnings.append(monitor.warning)
        if reason is not None:
            self._log_tick(meas)
            if monitor.kind == "divergence":
                self._recover_from_divergence(reason)
            else:
                self._enter_fault(reason, monitor.kind)
            return
        sim.control(meas)
        if self._stability.update(meas):
            self._on_oscillation()
        if self._tare is not None:
            self._tare_tick(meas)
        self._log_tick(meas)
        if not np.isfinite(sim.tau).all():
            sim.tau = sim.plant.gravity_torque()
            self._enter_fault("control error: the controller produced a non-finite torque")

    def _on_oscillation(self) -> None:
        """The stability watch fired: move the admittance or hold (``app.runtime.stability``)."""
        event = self._stability.respond(self.sim)
        log.warning(event.message)
        if event.action == "held":
            self._enter_fault(event.message, "stability")
        else:
            self._warnings.append(event.message)

    def _hold_tick(self) -> None:
        meas, ready = self._hold.step(self.sim, self._injector)
        self._stability.observe(meas)
        self._log_tick(meas)
        if ready:
            self._hold.clear()
            self._rearm()

    def _enter_fault(self, reason: str, kind: str = "control") -> None:
        self._hold.enter(reason, kind)
        self._push.abort(f"fault: {reason}")
        self._warnings.append(reason)
        log.warning("fault: %s; holding (resume to continue)", reason)
        self._publish()

    def _recover_from_divergence(self, reason: str) -> None:
        """Reset to the start pose at rest (the state is garbage), then hold."""
        log.warning("%s: resetting the simulation", reason)
        try:
            self._reset_state()
        except Exception:  # pragma: no cover - a fresh plant must not fail
            log.exception("reset after divergence failed")
        self._enter_fault(f"{reason} (the simulation was reset to its start pose)", "divergence")

    def _rearm(self) -> None:
        """Leave the hold bumplessly (``hold.reanchor``) and re-arm the monitor."""
        meas = self.sim.meas
        warning = reanchor(self.sim, meas, self._hold.kind)
        if warning is not None:
            self._warnings.append(warning)
        self._drag.clear()  # a stale gizmo target would yank the arm
        self._monitor.rearm(meas)
        self._stability.rearm()
        self._monitor_warning = None

    def _log_tick(self, meas) -> None:
        sim = self.sim
        sim.meas = meas
        self._record.write(meas, sim)
        count = self._record.count
        if count % _HISTORY_EVERY == 0:
            self._history.write(meas, sim)
        if count % _SNAPSHOT_EVERY == 0:
            self._publish()

    # ---------------------------------------------------------------- outputs
    def _publish(self) -> None:
        sim = self.sim
        meas = sim.meas
        # Inside every 10th tick: the statistics (~25 us) only every 100th,
        # which is still faster than the status line shows them.
        if self._publish_count % 10 == 0:
            self._tick_stats = self._pacer.tick_statistics()
        self._publish_count += 1
        tick_p50, tick_p99, rate = self._tick_stats
        pacer = self._pacer
        snap = Snapshot(
            t=meas.t,
            q=meas.q.copy(),
            link_poses=self._link_poses(),
            tool_position=meas.tool_position.copy(),
            tool_rotation=meas.tool_rotation.copy(),
            x_d=np.array(sim.x_d, dtype=float),
            trajectory_points=self._trajectory_points(),
            f_est=sim.f_est.copy(),
            f_true=meas.f_ext_true.copy(),
            f_sensor=meas.ft_wrench.copy(),
            f_human=sim.human.copy(),
            contact_force=meas.contact_wrench[:3].copy(),
            in_contact=bool(meas.in_contact),
            kf_hat=np.array(sim.controller.kf_hat, dtype=float),
            power_flows=dict(sim.controller.power_flows),
            admittance=sim.admittance,
            force_source=sim.force_source,
            rendering=sim.rendering.name,
            controller=sim.controller_name,
            scenario=sim.scenario,
            obstacle_enabled=bool(sim.plant.obstacle_enabled),
            obstacle_height=float(sim.plant.obstacle_height),
            dragging=self._drag.dragging,
            paused=self._paused,
            rate_hz=rate,
            tick_p50_us=tick_p50 * 1e6,
            tick_p99_us=tick_p99 * 1e6,
            real_time_factor=rate * CONTROL_PERIOD,
            missed_deadlines=pacer.missed_deadlines,
            longest_miss_burst=pacer.longest_miss_burst,
            dropped_ticks=pacer.dropped_ticks,
            warnings=tuple(self._warnings),
            fault=self._hold.reason,
            injected_faults=tuple(f.kind for f in self._injector.active),
            dq=meas.dq.copy(),
            phi=meas.phi.copy(),
            tau_t=meas.tau_t.copy(),
            tau_motor=np.array(sim.tau, dtype=float),
            stability=self._stability.state(),
            tared_at=(sim.tared_at["ft"], sim.tared_at["torque"]),
            taring=None if self._tare is None else self._tare.kind,
            posture=_posture_gains(sim.controller),
        )
        with self._snapshot_lock:
            self._snapshot = snap
            self._recent.append(snap)

    def _trajectory_points(self) -> np.ndarray:
        if self.sim.scenario != "trajectory":
            return np.zeros((0, 3))
        if self._traj_cache[0] is not self.sim.trajectory:
            self._traj_cache = (self.sim.trajectory, self.sim.trajectory.points())
        return self._traj_cache[1]

    def snapshot(self) -> Snapshot:
        with self._snapshot_lock:
            return self._snapshot

    def recent_snapshots(self) -> tuple[Snapshot, ...]:
        """The last ``RECENT_SNAPSHOTS`` published snapshots, oldest first
        (a reader that polls less often than 100 Hz still sees each one)."""
        with self._snapshot_lock:
            return tuple(self._recent)

    def history(self, seconds: float) -> dict[str, np.ndarray]:
        """Recent 100 Hz samples for plots (a copy; ``record.HISTORY_FIELDS``)."""
        seconds = finite_number(seconds, "history seconds", 0.0)
        return self._history.latest(int(seconds * 1000 / _HISTORY_EVERY))

    def record(self, seconds: float) -> bytes:
        """The last ``seconds`` of full-rate data as an .npz file (bytes;
        ``record.RECORD_FIELDS``)."""
        seconds = finite_number(seconds, "record length [s]", 0.0, self.config.record_seconds,
                                low_open=True)
        buf = io.BytesIO()
        np.savez_compressed(buf, robot=self.sim.robot.name,
                            **self._record.latest(int(seconds * 1000)))
        return buf.getvalue()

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


def _posture_gains(controller) -> tuple[float, float] | None:
    """(k_p [1/s], k_v [-]) the controller's posture term is going to, None without one."""
    posture = getattr(controller, "posture", None)
    return None if posture is None else posture.target


__all__ = ["ControlLoop"]
