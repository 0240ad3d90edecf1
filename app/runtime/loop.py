"""The 1 kHz control loop: plant, observer and controller, commands in, snapshots out.

One tick (1 ms of simulated time)::

    commands posted by the UI are applied (between ticks, never during one)
    human wrench from the drag spring (or its release ramp)
    plant.step(tau_motor, human_wrench)       -> sensors
    observer.update(q, dq, tau_t)             -> F_e_hat at {E}   (eqs. 11-17)
    f_e from the chosen source (observer, F/T sensor or ground truth)
    controller.update(...)                    -> tau_motor         (eqs. 18-41)
    every 10th tick: a read-only Snapshot is published

Faults (``app.faults``): a ``FaultInjector`` sits between the plant's
measurement and the rest of the tick, and a ``FaultMonitor`` checks every
measurement before the observer and the controller see it.  On a fault the
loop enters a safe damped hold (``_hold_tick``: the plant's gravity through
the springs plus motor damping; human and scripted inputs are ignored), the
snapshot's ``fault`` gives the reason, and ``resume()`` re-anchors observer
and controller at the current state and re-arms the monitor, as soon as the
arm has come to rest in the hold (so that the switch is bumpless).  Any
exception inside a tick becomes a fault; nothing stops the thread.  After a
simulation divergence (the plant raises ``SimulationDiverged``, or the state
is non-finite or impossibly fast) the last state is garbage, so the
simulation is reset to its start pose at rest, exactly like ``reset()``
(simulated time and the logs restart at 0), and then held in the fault.

Pacing: the background thread runs ticks against absolute deadlines
``t0 + k * 1 ms`` of wall-clock time.  If it falls behind (the machine was
busy) it runs the late ticks back to back; if it is more than
``LoopConfig.max_catch_up`` behind, it drops the backlog, counts the ticks as
missed deadlines and re-anchors the schedule.  Simulated time always advances
by exactly one tick per step: it never jumps.

Real time (``LoopConfig.realtime``, ``app.realtime``): the thread asks for
``SCHED_FIFO`` and holds a PM QoS CPU latency request while it runs;
``raise_companion_threads`` puts the process's other Python threads, which
share the GIL with it, in the real-time class just below it.  UI threads call
``wait_between_ticks`` before each piece of work, so that they hold the GIL
while the control thread sleeps, not while it computes.
"""

from __future__ import annotations

import collections
import io
import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pinocchio as pin

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter, VdcError
from controller.model import LINK_NAMES

from .faults import FaultInjector, FaultLimits, FaultMonitor, InjectedFault
from app.plant import SimulationDiverged
from .realtime import (CpuLatencyRequest, RealtimeConfig, RealtimeStatus, raise_companions, restore,
                       set_fifo)
from app.simulation import FORCE_SOURCES, SCENARIOS, TICK, Simulation, SimulationConfig

log = logging.getLogger(__name__)

_SNAPSHOT_EVERY = 10  # ticks between published snapshots (100 Hz)
_HISTORY_EVERY = 10  # ticks between history samples (100 Hz)
#: ``resume()`` after a fault keeps holding until every link and motor joint
#: is slower than this [rad/s] (at most ``_RESUME_TIMEOUT`` [s]): the
#: controller would otherwise brake the residual motion with a torque jump
#: (measured: 11 N m on joint 1 when resuming with the motor at 0.16 rad/s).
_REST_SPEED = 0.01
_RESUME_TIMEOUT = 3.0


@dataclass(frozen=True)
class LoopConfig:
    """Settings of the control loop.

    Attributes:
        simulation: plant, observer, controller, force source and scenario.
        drag_stiffness: spring between the drag gizmo and {E} [N/m].
        drag_damping: damper on the tool velocity while dragging [N s/m].
        max_human_force: the drag force is clipped to this norm [N].
        release_ramp: time for the human force to ramp to zero on release [s].
        history_seconds: length of the 100 Hz history for plots [s].
        record_seconds: length of the full-rate log that can be downloaded [s].
        max_catch_up: ticks the thread may run late before dropping them [-].
        faults: fault-monitor thresholds; None derives them from the
            controller's gains and the arm's joint limits (``fault_limits_for``).
        realtime: scheduling requests of the thread (``app.realtime``); None
            runs it as a normal thread (the library default; the dashboard
            asks for real time).
    """

    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    drag_stiffness: float = 400.0
    drag_damping: float = 10.0
    max_human_force: float = 80.0
    release_ramp: float = 0.3
    history_seconds: float = 30.0
    record_seconds: float = 30.0
    max_catch_up: int = 20
    faults: FaultLimits | None = None
    realtime: RealtimeConfig | None = None

    def __post_init__(self) -> None:
        for name in ("drag_stiffness", "max_human_force", "release_ramp",
                     "history_seconds", "record_seconds"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidParameter(f"{name} must be positive and finite, got {value}")
        if not (np.isfinite(self.drag_damping) and self.drag_damping >= 0):
            raise InvalidParameter(f"drag_damping must be >= 0, got {self.drag_damping}")
        if int(self.max_catch_up) != self.max_catch_up or self.max_catch_up < 1:
            raise InvalidParameter(f"max_catch_up must be a positive integer, got {self.max_catch_up}")
        if self.faults is not None and not isinstance(self.faults, FaultLimits):
            raise InvalidParameter(f"faults must be FaultLimits, got {type(self.faults).__name__}")
        if self.realtime is not None and not isinstance(self.realtime, RealtimeConfig):
            raise InvalidParameter(f"realtime must be RealtimeConfig or None, got {type(self.realtime).__name__}")


@dataclass(frozen=True)
class Snapshot:
    """A read-only picture of the loop, published every 10 ticks (see module doc).

    Wrenches are at {E} in world axes [N, N m]; positions in world [m].
    ``link_poses`` are the simulated arm's link frames (4x4, world), i.e.
    where the robot is, even while a sensor fault corrupts ``q``.
    """

    t: float
    q: np.ndarray
    link_poses: tuple[np.ndarray, ...]
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    x_d: np.ndarray
    trajectory_points: np.ndarray
    f_est: np.ndarray
    f_true: np.ndarray
    f_sensor: np.ndarray
    f_human: np.ndarray
    contact_force: np.ndarray
    in_contact: bool
    kf_hat: np.ndarray
    power_flows: dict
    admittance: AdmittanceParameters
    force_source: str
    scenario: str
    obstacle_enabled: bool
    obstacle_height: float
    dragging: bool
    paused: bool
    rate_hz: float
    tick_p50_us: float
    tick_p99_us: float
    real_time_factor: float
    missed_deadlines: int
    warnings: tuple[str, ...]
    fault: str | None
    injected_faults: tuple[str, ...] = ()
    longest_miss_burst: int = 0
    dropped_ticks: int = 0


_HISTORY_FIELDS = {
    "t": (), "f_est": (6,), "f_true": (6,), "f_sensor": (6,), "x": (3,), "x_d": (3,),
    "contact_force": (3,), "kf_hat": (7,),
}
_RECORD_FIELDS = {
    "t": (), "q": (7,), "dq": (7,), "phi": (7,), "tau_t": (7,), "tau_motor": (7,),
    "f_true": (6,), "f_sensor": (6,), "f_est": (6,), "f_human": (6,), "x": (3,), "x_d": (3,),
    "contact": (),
}


class _Ring:
    """Fixed-size ring buffers of named arrays, written one row at a time."""

    def __init__(self, fields: dict[str, tuple], length: int) -> None:
        self.length = int(length)
        # np.full touches every page now: np.zeros would commit them lazily,
        # i.e. page faults inside the 1 kHz tick and a resident size that
        # grows until the ring is full (the soak would see it as a leak).
        self.data = {k: np.full((self.length, *shape), 0.0) for k, shape in fields.items()}
        self.count = 0

    def row(self) -> int:
        i = self.count % self.length
        self.count += 1
        return i

    def latest(self, n: int) -> dict[str, np.ndarray]:
        n = int(min(n, self.count, self.length))
        end = self.count % self.length
        idx = (np.arange(end - n, end)) % self.length
        return {k: v[idx].copy() for k, v in self.data.items()}


class ControlLoop:
    """Plant + observer + controller at 1 kHz; thread-safe commands and snapshots."""

    def __init__(self, config: LoopConfig | None = None) -> None:
        self.config = config or LoopConfig()
        self._commands: queue.SimpleQueue[Callable[[], None]] = queue.SimpleQueue()
        self._snapshot_lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._tick_times = collections.deque(maxlen=1000)
        self._tick_stamps = collections.deque(maxlen=1000)
        self.missed_deadlines = 0  # ticks that finished after their deadline
        self.longest_miss_burst = 0  # most consecutive missed deadlines
        self.dropped_ticks = 0  # ticks skipped when too far behind
        self._history = _Ring(_HISTORY_FIELDS, self.config.history_seconds * 1000 / _HISTORY_EVERY)
        self._record = _Ring(_RECORD_FIELDS, self.config.record_seconds * 1000)
        # Read by UI threads without a lock (wait_between_ticks): a stale
        # value costs one wrong guess of the gap, never a wrong result.
        self._between_ticks = False
        self._next_tick_at = 0.0
        self._last_tick_s = 0.0
        self._cpu_latency: CpuLatencyRequest | None = None
        self._realtime_status = RealtimeStatus()
        self._companions: set[int] = set()  # native ids already looked at
        self._raised: dict[int, tuple] = {}  # their scheduling before, for stop()
        self._build(self.config)

    # ------------------------------------------------------------------ setup
    def _build(self, config: LoopConfig) -> None:
        self.sim = Simulation(config.simulation)
        self._arm = self.sim.arm
        self._link_body_ids, self._base_pose = _link_bodies(self.sim)
        self._publish_count = 0
        self._tick_stats = (0.0, 0.0, 0.0)  # p50 [s], p99 [s], rate [Hz]
        self._paused = False
        self._pending_steps = 0
        self._drag_target: np.ndarray | None = None
        self._drag_stiffness = config.drag_stiffness
        self._release_force = np.zeros(6)
        self._release_t = -np.inf
        self._fault: str | None = None
        self._fault_kind: str | None = None
        self._warnings: collections.deque[str] = collections.deque(maxlen=5)
        self._injector = FaultInjector()
        self._monitor = FaultMonitor(config.faults or fault_limits_for(self.sim))
        self._monitor_warning: str | None = None
        self._resume_at: float | None = None  # simulated time of a pending resume
        self._reset_state()

    def _reset_state(self) -> None:
        self.sim.reset()
        # Time restarts at 0: old samples would make the logs run backwards.
        self._history.count = 0
        self._record.count = 0
        self._drag_target = None
        self._release_t = -np.inf
        self._fault = None
        self._resume_at = None
        self._monitor.rearm(self.sim.meas)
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
        self.sim.controller.check_admittance(params)
        self._post(lambda: self.sim.set_admittance(params))

    def set_force_source(self, source: str) -> None:
        if source not in FORCE_SOURCES:
            raise InvalidParameter(f"force source must be one of {FORCE_SOURCES}, got {source!r}")
        self._post(lambda: self.sim.set_force_source(source))

    def set_scenario(self, scenario: str) -> None:
        if scenario not in SCENARIOS:
            raise InvalidParameter(f"scenario must be one of {SCENARIOS}, got {scenario!r}")

        self._post(lambda: self.sim.set_scenario(scenario))

    def set_obstacle(self, enabled: bool, height: float) -> None:
        height = _finite_float(height, "obstacle height")
        if not -0.5 <= height <= 1.5:
            raise InvalidParameter(f"obstacle height must be within [-0.5, 1.5] m, got {height}")
        self._post(lambda: self.sim.plant.set_obstacle(enabled=bool(enabled), height=height))

    def set_drag_target(self, position: np.ndarray | None) -> None:
        """Gizmo position [m] in world, or None when released."""
        if position is None:
            self._post(self._release_drag)
            return
        try:
            p = np.asarray(position, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameter(f"drag target must be a finite 3-vector, got {position!r}") from None
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidParameter(f"drag target must be a finite 3-vector, got {position!r}")
        if np.linalg.norm(p - self.sim.x_home) > 2.0:
            raise InvalidParameter("drag target is more than 2 m from the robot")
        self._post(lambda: setattr(self, "_drag_target", p.copy()))

    def _release_drag(self) -> None:
        if self._drag_target is not None:
            self._release_force = self.sim.human.copy()
            self._release_t = self.sim.meas.t
        self._drag_target = None

    def set_drag_stiffness(self, stiffness: float) -> None:
        k = _finite_float(stiffness, "drag stiffness")
        if not 0 < k <= 5000:
            raise InvalidParameter(f"drag stiffness must be in (0, 5000] N/m, got {k}")
        self._post(lambda: setattr(self, "_drag_stiffness", k))

    def pause(self) -> None:
        self._post(lambda: setattr(self, "_paused", True))

    def resume(self) -> None:
        """Unpause; after a fault, leave the hold once the arm is at rest
        (within ``_RESUME_TIMEOUT``; see ``_rearm``)."""
        def apply() -> None:
            self._paused = False
            if self._fault is not None and self._resume_at is None:
                self._resume_at = self.sim.meas.t

        self._post(apply)

    def inject_fault(self, kind: str, **kw) -> None:
        """Inject a fault (``app.runtime.faults.InjectedFault``: kind and its options).

        Validated here (VdcError); applied between ticks. Injections survive
        ``reset`` and ``resume`` (they are broken hardware) until
        ``clear_faults``.
        """
        spec = InjectedFault(kind, **kw)
        self._post(lambda: self._injector.inject(spec))

    def clear_faults(self) -> None:
        """Stop every injected fault (a latched fault still needs ``resume``)."""
        self._post(self._injector.clear)

    def single_step(self, n: int = 1) -> None:
        if int(n) != n or not 1 <= n <= 10000:
            raise InvalidParameter(f"single_step takes 1..10000 ticks, got {n}")

        def apply() -> None:
            self._paused = True
            self._pending_steps += int(n)

        self._post(apply)

    def reset(self) -> None:
        self._post(self._reset_state)

    # ------------------------------------------------------------------- tick
    def _human_wrench(self) -> np.ndarray:
        meas = self.sim.meas
        if self._drag_target is not None:
            f = self._drag_stiffness * (self._drag_target - meas.tool_position)
            f -= self.config.drag_damping * meas.tool_velocity[:3]
            norm = np.linalg.norm(f)
            if norm > self.config.max_human_force:
                f *= self.config.max_human_force / norm
            wrench = np.zeros(6)
            wrench[:3] = f
            return wrench
        s = (meas.t - self._release_t) / self.config.release_ramp
        if s >= 1.0:
            return np.zeros(6)
        return self._release_force * (1.0 - s)

    def _tick(self) -> bool:
        """One control tick; False when paused (nothing advanced)."""
        if self._apply_commands() and self._paused:
            self._publish()  # a paused loop still shows what the user changed
        if self._paused:
            if self._pending_steps == 0:
                return False
            self._pending_steps -= 1
        start = time.perf_counter()
        try:
            if self._fault is not None:
                self._hold_tick()
            else:
                self._control_tick()
        except SimulationDiverged:
            self._recover_from_divergence(
                f"simulation divergence: the physics became non-finite at t={self.sim.plant.time:.3f} s"
            )
        except Exception as exc:  # nothing kills the control thread
            if self._fault is None:
                log.exception("control tick failed")
                self._enter_fault(f"control error: {type(exc).__name__}: {exc}")
            else:  # the hold itself failed: start over from a sane state
                log.exception("safe hold failed")
                self._recover_from_divergence(f"safe hold failed: {type(exc).__name__}: {exc}")
        end = time.perf_counter()
        self._last_tick_s = end - start
        self._tick_times.append(self._last_tick_s)
        self._tick_stamps.append(end)
        return True

    def _control_tick(self) -> None:
        """``Simulation.step`` with the fault injector and monitor between
        the plant and ``Simulation.control``."""
        sim, inj = self.sim, self._injector
        human = sim.human = inj.wrench(self._human_wrench())
        tau = inj.command(sim.tau)
        meas = sim.meas = inj.measurement(sim.plant.step(tau, human))
        inj.tick()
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
        self._log_tick(meas)
        if not np.isfinite(sim.tau).all():
            sim.tau = sim.plant.gravity_torque()
            self._enter_fault("control error: the controller produced a non-finite torque")

    def _hold_tick(self) -> None:
        """Safe damped hold: gravity through the springs plus motor damping.

        Human and scripted inputs are ignored; injected sensor faults stay.
        """
        sim, inj = self.sim, self._injector
        dphi = sim.meas.dphi
        if not np.isfinite(dphi).all():  # a corrupted encoder must not poison the hold
            dphi = np.nan_to_num(dphi, nan=0.0, posinf=0.0, neginf=0.0)
        sim.tau = sim.plant.gravity_torque() - 2.0 * dphi
        sim.human = np.zeros(6)
        meas = inj.measurement(sim.plant.step(sim.tau, sim.human))
        inj.tick()
        self._log_tick(meas)
        if self._resume_at is not None and (
            max(np.abs(meas.dq).max(), np.abs(meas.dphi).max()) < _REST_SPEED
            or meas.t - self._resume_at >= _RESUME_TIMEOUT
        ):
            self._fault = None
            self._resume_at = None
            self._rearm()

    def _enter_fault(self, reason: str, kind: str = "control") -> None:
        self._fault = reason
        self._fault_kind = kind
        self._resume_at = None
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
        """Leave the hold bumplessly: re-anchor observer and controller at
        the measured state and re-arm the monitor.

        The trajectory scenario cannot continue from wherever the hold left
        the tool, so the loop resumes in free drag at the current pose.
        """
        sim = self.sim
        meas = sim.meas
        if sim.scenario != "free_drag":
            sim.set_scenario("free_drag")
            self._warnings.append("resumed in free drag; select the trajectory again to restart it")
        sim.x_d = meas.tool_position.copy()
        # A sensor fault is caught before the controller sees the reading, so
        # its estimates are sound. Saturation and joint limits wind the
        # adaptation up (measured after a 50 ms saturation: k_f_hat of joint 2
        # at its bound, friction estimates at their maxima, 4-7 N m torque
        # steps on resuming with them against 0.6 N m with the initial ones).
        keep = self._fault_kind in ("torque_sensor", "ft_sensor") and bool(
            sim.controller.parameters_within_bounds())
        sim.controller.reset(meas.q, meas.dq, meas.phi, meas.dphi, x_d=sim.x_d,
                             keep_estimates=keep)
        tau_t = meas.tau_t if np.isfinite(meas.tau_t).all() else None
        sim.observer.reset(meas.q, meas.dq, tau_t)
        sim.f_est = np.zeros(6)
        sim.f_e = np.zeros(6)
        self._drag_target = None  # a stale gizmo target would yank the arm
        self._release_t = -np.inf
        self._monitor.rearm(meas)
        self._monitor_warning = None

    def _log_tick(self, meas) -> None:
        sim = self.sim
        sim.meas = meas
        r = self._record
        i = r.row()
        d = r.data
        d["t"][i] = meas.t
        d["q"][i] = meas.q
        d["dq"][i] = meas.dq
        d["phi"][i] = meas.phi
        d["tau_t"][i] = meas.tau_t
        d["tau_motor"][i] = sim.tau
        d["f_true"][i] = meas.f_ext_true
        d["f_sensor"][i] = meas.ft_wrench
        d["f_est"][i] = sim.f_est
        d["f_human"][i] = sim.human
        d["x"][i] = meas.tool_position
        d["x_d"][i] = sim.x_d
        d["contact"][i] = meas.in_contact
        if r.count % _HISTORY_EVERY == 0:
            h = self._history
            j = h.row()
            hd = h.data
            hd["t"][j] = meas.t
            hd["f_est"][j] = sim.f_est
            hd["f_true"][j] = meas.f_ext_true
            hd["f_sensor"][j] = meas.ft_wrench
            hd["x"][j] = meas.tool_position
            hd["x_d"][j] = sim.x_d
            hd["contact_force"][j] = meas.contact_wrench[:3]
            hd["kf_hat"][j] = sim.controller.kf_hat
        if r.count % _SNAPSHOT_EVERY == 0:
            self._publish()

    # ---------------------------------------------------------------- outputs
    def _link_poses(self) -> tuple[np.ndarray, ...]:
        """World poses of ``base_link`` and the seven links [m], from the
        plant's body poses, which its last step has just computed (the same
        frames as the URDF's, ``tests/test_loop.py``): no kinematics here."""
        d = self.sim.plant.data
        ids = self._link_body_ids
        poses = np.zeros((len(ids) + 1, 4, 4))
        poses[0] = self._base_pose
        poses[1:, :3, :3] = d.xmat[ids].reshape(-1, 3, 3)
        poses[1:, :3, 3] = d.xpos[ids]
        poses[1:, 3, 3] = 1.0
        return tuple(poses)

    def _update_tick_stats(self) -> None:
        """Tick p50/p99 and the control rate over the last 1000 ticks."""
        times = np.fromiter(self._tick_times, float) if self._tick_times else np.zeros(1)
        # p50 and p99 as np.percentile (linear interpolation) from one
        # partition: np.percentile costs ~30 us per call on 1000 samples.
        last = times.size - 1
        ranks = (0.50 * last, 0.99 * last)
        lows = [int(r) for r in ranks]
        highs = [min(lo + 1, last) for lo in lows]
        part = np.partition(times, sorted({*lows, *highs}))
        tick_p50, tick_p99 = (part[lo] + (r - lo) * (part[hi] - part[lo])
                              for r, lo, hi in zip(ranks, lows, highs))
        stamps = self._tick_stamps
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 10 else 0.0
        self._tick_stats = (tick_p50, tick_p99, rate)

    def _publish(self) -> None:
        sim = self.sim
        meas = sim.meas
        # Inside every 10th tick: the statistics (~25 us) only every 100th,
        # which is still faster than the status line shows them.
        if self._publish_count % 10 == 0:
            self._update_tick_stats()
        self._publish_count += 1
        tick_p50, tick_p99, rate = self._tick_stats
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
            scenario=sim.scenario,
            obstacle_enabled=bool(sim.plant.obstacle_enabled),
            obstacle_height=float(sim.plant.obstacle_height),
            dragging=self._drag_target is not None,
            paused=self._paused,
            rate_hz=float(rate),
            tick_p50_us=float(tick_p50 * 1e6),
            tick_p99_us=float(tick_p99 * 1e6),
            real_time_factor=float(rate * TICK),
            missed_deadlines=self.missed_deadlines,
            longest_miss_burst=self.longest_miss_burst,
            dropped_ticks=self.dropped_ticks,
            warnings=tuple(self._warnings),
            fault=self._fault,
            injected_faults=tuple(f.kind for f in self._injector.active),
        )
        with self._snapshot_lock:
            self._snapshot = snap

    def _trajectory_points(self) -> np.ndarray:
        if self.sim.scenario != "trajectory":
            return np.zeros((0, 3))
        if getattr(self, "_traj_cache", (None,))[0] is not self.sim.trajectory:
            self._traj_cache = (self.sim.trajectory, self.sim.trajectory.points())
        return self._traj_cache[1]

    def snapshot(self) -> Snapshot:
        with self._snapshot_lock:
            return self._snapshot

    def history(self, seconds: float) -> dict[str, np.ndarray]:
        """Recent 100 Hz samples for plots (a copy)."""
        seconds = _finite_float(seconds, "history seconds")
        return self._history.latest(int(seconds * 1000 / _HISTORY_EVERY))

    def record(self, seconds: float) -> bytes:
        """The last ``seconds`` of full-rate data as an .npz file (bytes)."""
        seconds = _finite_float(seconds, "record seconds")
        if not 0 < seconds <= self.config.record_seconds:
            raise InvalidParameter(f"record length must be in (0, {self.config.record_seconds}] s, got {seconds}")
        data = self._record.latest(int(seconds * 1000))
        data["contact"] = data["contact"].astype(bool)
        buf = io.BytesIO()
        np.savez_compressed(buf, **data)
        return buf.getvalue()

    # ----------------------------------------------------------------- thread
    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def run_ticks(self, n: int) -> None:
        """Run ``n`` ticks synchronously, as fast as possible (headless use)."""
        if self.running:
            raise InvalidParameter("run_ticks is for a stopped loop; the thread is running")
        for _ in range(int(n)):
            self._tick()

    def start(self) -> None:
        if self.running:
            return
        self._stop.clear()
        rt = self.config.realtime
        self._companions = set()
        self._realtime_status = RealtimeStatus()
        if rt is not None and rt.cpu_latency_us is not None:
            self._cpu_latency = CpuLatencyRequest(rt.cpu_latency_us)
        started = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(started,),
                                        name="vdc-control-1kHz", daemon=True)
        self._thread.start()
        started.wait(2.0)  # the status is complete once the thread has asked
        if rt is not None:
            self.raise_companion_threads()
            log.info("real time: %s", self._realtime_status.summary())

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._thread = None
        if self._cpu_latency is not None:
            self._cpu_latency.close()
            self._cpu_latency = None
        raised, self._raised = self._raised, {}
        restore(raised)  # the process's threads are not ours to keep raised

    @property
    def realtime_status(self) -> RealtimeStatus:
        """What the running thread got of ``LoopConfig.realtime``."""
        return self._realtime_status

    def raise_companion_threads(self) -> int:
        """Put the process's Python threads not yet raised (viser's, the
        dashboard's, the main thread) at ``companion_priority``.

        Call after starting threads; cheap when there is nothing new (one
        ``threading.enumerate``).  Returns how many threads were raised now.
        """
        rt = self.config.realtime
        if rt is None or rt.companion_priority is None or not self.running:
            return 0
        status = self._realtime_status
        if not status.realtime:
            return 0  # companions above a normal control thread would starve it
        exclude = self._companions | {self._thread.native_id}
        raised, reason = raise_companions(rt.companion_priority, exclude)
        self._raised.update(raised)
        self._companions |= {t.native_id for t in threading.enumerate()} - {self._thread.native_id}
        if raised or reason:
            reasons = status.reasons + ((reason,) if reason and reason not in status.reasons else ())
            self._realtime_status = RealtimeStatus(
                control=status.control, companions=status.companions + len(raised),
                cpu_latency_us=status.cpu_latency_us, reasons=reasons)
        return len(raised)

    def wait_between_ticks(self, budget: float = 3e-4, timeout: float = 0.05) -> None:
        """Block until the control thread sleeps with at least ``budget`` [s]
        before its next tick (at most ``timeout`` [s]; at once if the thread
        is not running).

        For UI threads, before each piece of their work (keep pieces shorter
        than ``budget``): a thread that holds the GIL while a tick computes
        stretches the tick by a switch interval each time the tick hands the
        GIL over (every MuJoCo call does).
        """
        perf = time.perf_counter
        give_up = perf() + timeout
        while self.running:
            now = perf()
            if now >= give_up:
                return
            if self._between_ticks and self._next_tick_at - now >= budget:
                return
            # Sleep past the end of the next tick (its start plus the last
            # tick's length), then look again.
            wake = max(self._next_tick_at, now) + self._last_tick_s + 2e-5
            time.sleep(min(max(wake - now, 5e-5), give_up - now))

    def _run(self, started: threading.Event | None = None) -> None:
        # Tick k is due to finish by t0 + (k + 1) ms of wall-clock time.  A tick
        # that finishes later has missed its deadline; the following ones run
        # back to back to catch up.  Beyond max_catch_up the backlog is dropped
        # (counted in dropped_ticks) and the schedule re-anchored: simulated
        # time then lags wall-clock time, it never jumps.
        self._claim_realtime()
        if started is not None:
            started.set()
        deadline = time.perf_counter()
        burst = 0
        while not self._stop.is_set():
            self._tick()
            deadline += TICK
            now = time.perf_counter()
            late = now - deadline
            if late > 0.0:
                self.missed_deadlines += 1
                burst += 1
                self.longest_miss_burst = max(self.longest_miss_burst, burst)
            else:
                burst = 0
            if late > self.config.max_catch_up * TICK:
                self.dropped_ticks += int(late / TICK)
                deadline = now
            elif late < 0:
                self._next_tick_at = deadline
                self._between_ticks = True
                time.sleep(-late)
                self._between_ticks = False

    def _claim_realtime(self) -> None:
        """Ask for what ``LoopConfig.realtime`` requests (in the thread itself)."""
        rt = self.config.realtime
        if rt is None:
            return
        reasons = []
        why = set_fifo(0, rt.control_priority)
        if why is not None:
            reasons.append(why)
        latency = self._cpu_latency
        if latency is not None and not latency.held:
            reasons.append(latency.reason)
        self._realtime_status = RealtimeStatus(
            control="normal" if why else f"SCHED_FIFO {rt.control_priority}",
            cpu_latency_us=latency.latency_us if latency is not None and latency.held else None,
            reasons=tuple(reasons))


def _link_bodies(sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo body ids of the seven links, and the base's fixed world pose
    (the base is MuJoCo's world body: pinocchio gives its frame)."""
    import mujoco

    model = sim.plant.model
    ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in LINK_NAMES])
    if (ids < 0).any():
        missing = [n for n, i in zip(LINK_NAMES, ids) if i < 0]
        raise InvalidParameter(f"the plant has no bodies named {missing}")
    arm = sim.arm
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, pin.neutral(arm.model))
    base = data.oMf[arm.model.getFrameId("base_link")].homogeneous.copy()
    return ids, base


def fault_limits_for(sim: Simulation) -> FaultLimits:
    """Monitor thresholds for ``sim``: the controller's nominal stiffness and
    torque limits, the arm's joint limits; frozen-reading checks only for
    sensors that have noise (a noiseless simulated sensor may repeat)."""
    gains = sim.controller.gains
    model = sim.arm.model
    plant = sim.config.plant
    return FaultLimits(
        kf_nominal=gains.kf_nominal,
        torque_limit=gains.torque_limit,
        joint_lower=model.lowerPositionLimit,
        joint_upper=model.upperPositionLimit,
        torque_frozen_ticks=20 if plant.torque_sensor_noise > 0 else 0,
        ft_frozen_ticks=20 if plant.ft_force_noise > 0 or plant.ft_torque_noise > 0 else 0,
    )


def _finite_float(value, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x):
        raise InvalidParameter(f"{name} must be finite, got {value!r}")
    return x


__all__ = ["ControlLoop", "LoopConfig", "Snapshot", "fault_limits_for"]
