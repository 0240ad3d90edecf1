"""``vdc-lab soak``: the app's control loop, headless, under random use.

Drives a :class:`app.runtime.loop.ControlLoop` for N minutes of simulated time with
randomized human drags, valid and invalid slider changes, scenario and force
source switches and obstacle contacts, one random event per 100 ms, all seeded
(the same seed gives the same run). It reports:

* NaNs: every 100 ms the snapshot and the last 100 ms of the 100 Hz history
  are checked (``nan_checks_failed`` counts the checks that saw one);
* exceptions: raised to the soak by the loop's API, or swallowed by the loop
  (logged at ERROR level by ``app.*`` loggers: a failed command or tick);
* faults the loop's monitor raised (each is resumed, and counted; ``divergences``
  and ``joint_limit_holds`` count the two kinds that valid input must never cause,
  ``saturation_holds`` the torque saturations; each entry of ``faults`` ends with
  what the loop was doing: scenario, force source, drag and its force, contact,
  the z admittance);
* random admittances the controller refuses as outside its envelope
  (``envelope_refusals``: refused, not accepted, so not errors); their x and
  y always lie inside the measured x/y envelope (``app.soak_admittance``);
* invalid inputs: each must raise ``VdcError`` (the one error type) and
  change nothing; ``invalid_accepted`` lists those that did not;
* deadline misses: the run is headless (``run_ticks``, as fast as possible,
  deterministic), so a miss is a tick whose computation took longer than the
  1 ms period (in the real-time thread it would have been late); tick time
  percentiles come from a 1 us histogram of every tick;
* memory growth: resident set size at the end minus after the warm-up (the
  loop's rings are allocated and touched at construction, and every kernel of
  the tick is compiled or loaded before the loop is built:
  ``app.runtime.kernel_warmup``);
* the adapted parameters against their bounds, checked every 100 ms, and the
  range of ``k_f_hat / k_f_initial``;
* ``k_f_hat`` against the plant's true ``k_f``, every tick and per joint: the
  lowest and highest ratio, the ratio at the end, the worst ratio (whichever
  of the lowest and highest lies farther from 1), whether a joint's estimate
  touched a bound of its projection, and ``kf_hat_near_truth``: every joint
  within ``KF_TOLERANCE`` (``app.soak_report``) of its true value throughout, no bound touched.
* the stability watch (``app.runtime.stability``): ``stability_firings``
  counts how often it fired, ``stability_moves`` and ``stability_holds`` what
  the loop did then, ``stability_events`` each event's message with its time
  (valid use should fire it never);
* the soft joint stops (``controller.joint_limits``), every 100 ms: per joint
  the closest approach to a stop (``soft_stop_min_rad``), the time within
  ``AT_STOP_RAD`` of one (``at_soft_stop_s``) and the part of it while the
  hand dragged (``at_soft_stop_dragging_s``); each stability event's context
  names the joints then at a stop.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import replace
from types import MappingProxyType

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import RefusedCommand, VdcError
from controller.hierarchical import VdcGains
from controller.joint_limits import JointLimitParameters
from controller.validation import choice, positive_number

from app.choices import DEFAULT_KF_LAW
from app.choices import KF_LAWS as KF_LAW_NAMES
from app.plant import CONTROL_PERIOD
from app.runtime import ControlLoop, LoopConfig
from app.runtime.kernel_warmup import compile_tick_kernels
from app.soak_admittance import random_admittance
from app.soak_report import KF_TOLERANCE, SoakReport

log = logging.getLogger(__name__)

_CHUNK = 100  # ticks between random events (100 ms)
_HIST_US = 20_000  # tick-time histogram: 1 us bins up to 20 ms, then one overflow bin
#: With ``--json``, the report so far is written every this long of simulated time [s].
PROGRESS_EVERY_S = 30.0
#: A joint this close to its soft stop [rad] counts as at it (``at_soft_stop_s``).
AT_STOP_RAD = 0.02
#: The adaptation settings of each of ``app.choices.KF_LAWS`` (changes to the
#: default gains; ``eq40``: the law before the dead zone, lambda = 5 1/s).
KF_LAWS = MappingProxyType({
    "dead_zone": MappingProxyType({}),
    "eq40": MappingProxyType({"kf_velocity_weight": 1.0, "kf_dead_zone": 0.0,
                              "kf_position_weight": 5.0}),
})


def kf_law_gains(name: str, robot: str = "gen3") -> VdcGains | None:
    """The gains that run stiffness adaptation ``name`` on ``robot`` (None: the default gains)."""
    choice(name, "kf_law", KF_LAW_NAMES)
    if name == DEFAULT_KF_LAW:
        return None
    gains = VdcGains.for_robot(robot)
    return gains.replace(adaptation=gains.adaptation.replace(**KF_LAWS[name]))


def _bad_admittance(**bad) -> AdmittanceParameters:
    values = dict(M_d=np.ones(3), D_d=np.ones(3), K_d=np.zeros(3))
    values.update(bad)
    return AdmittanceParameters(**values)


#: (name, call): each must raise VdcError and change nothing.
_INVALID_INPUTS = (
    ("admittance M_d NaN", lambda lp: lp.set_admittance(_bad_admittance(M_d=np.full(3, np.nan)))),
    ("admittance D_d < 0", lambda lp: lp.set_admittance(_bad_admittance(D_d=-np.ones(3)))),
    ("admittance D_d = 0", lambda lp: lp.set_admittance(_bad_admittance(D_d=np.zeros(3)))),
    ("admittance K_d inf", lambda lp: lp.set_admittance(_bad_admittance(K_d=np.full(3, np.inf)))),
    ("admittance a dict", lambda lp: lp.set_admittance({"M_d": 1})),
    ("force source", lambda lp: lp.set_force_source("telepathy")),
    ("scenario", lambda lp: lp.set_scenario("moon")),
    ("obstacle height inf", lambda lp: lp.set_obstacle(True, float("inf"))),
    ("obstacle height 99 m", lambda lp: lp.set_obstacle(True, 99.0)),
    ("obstacle height text", lambda lp: lp.set_obstacle(True, "low")),
    ("drag target NaN", lambda lp: lp.set_drag_target(np.array([np.nan, 0.0, 0.0]))),
    ("drag target text", lambda lp: lp.set_drag_target("north")),
    ("drag target 2-vector", lambda lp: lp.set_drag_target([0.1, 0.2])),
    ("drag target 10 m away", lambda lp: lp.set_drag_target(np.array([10.0, 0.0, 0.0]))),
    ("drag stiffness < 0", lambda lp: lp.set_drag_stiffness(-5.0)),
    ("drag stiffness NaN", lambda lp: lp.set_drag_stiffness(float("nan"))),
    ("single step 0", lambda lp: lp.single_step(0)),
    ("single step 1.5", lambda lp: lp.single_step(1.5)),
    ("fault kind", lambda lp: lp.inject_fault("gremlins")),
)


def _rss_mb() -> float:
    """Resident memory of this process [MB] (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
    except OSError:
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


class _ErrorLog(logging.Handler):
    """Collects ERROR records of the app's loggers (exceptions the loop swallowed)."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        exc = record.exc_info[1] if record.exc_info else None
        detail = f": {type(exc).__name__}: {exc}" if exc is not None else ""
        self.messages.append(f"{record.name}: {record.getMessage()}{detail}")


def _finite(*arrays) -> bool:
    return all(np.isfinite(np.asarray(a, dtype=float)).all() for a in arrays)


def run_soak(minutes: float, seed: int = 0, json_path: str | None = None,
             config: LoopConfig | None = None) -> SoakReport:
    """Run the loop headless for ``minutes`` of simulated time (module docstring).

    With ``json_path`` the report so far is also written there every
    ``PROGRESS_EVERY_S`` of simulated time (``complete`` false), so that a long
    soak stopped early leaves what it saw; the final report replaces it."""
    minutes = positive_number(minutes, "minutes")
    rng = np.random.default_rng(seed)
    errors = _ErrorLog()
    app_log = logging.getLogger("app")
    app_log.addHandler(errors)
    try:
        # Kernels compiled or loaded during the run would count as memory growth.
        compile_tick_kernels()
        loop = ControlLoop(config)
        run = SoakRun(loop, rng, int(round(minutes * 60.0 / CONTROL_PERIOD)))
        every = int(round(PROGRESS_EVERY_S / CONTROL_PERIOD))
        while not run.done:
            run.chunk()
            if json_path and run.tick % every == 0 and not run.done:
                partial = run.finish()
                _write(json_path, replace(partial, complete=False,
                                          exceptions=partial.exceptions + errors.messages))
        report = run.finish()
    finally:
        app_log.removeHandler(errors)
    report.exceptions.extend(errors.messages)
    text = report.summary()
    print(text)
    if json_path:
        _write(json_path, report)
    return report


def _write(path: str, report: SoakReport) -> None:
    tmp = f"{path}.part"
    with open(tmp, "w") as fh:
        fh.write(report.summary())
    os.replace(tmp, path)


class SoakRun:
    """One soak in progress, a chunk at a time (``run_soak`` drives it to the end; a study
    may stop between chunks, copy the loop and go on from there).

    Attributes:
        loop: the loop driven.
        rng: the random user's generator.
        report: what was seen so far.
        tick: ticks run so far.
    """

    def __init__(self, loop: ControlLoop, rng: np.random.Generator, ticks_total: int) -> None:
        self.loop, self.rng, self.ticks_total = loop, rng, ticks_total
        self.report = SoakReport(robot=loop.sim.robot.name,
                                 observer_recipe=loop.sim.config.observer_recipe)
        self.kf_initial = np.array(loop.sim.controller.kf_hat, dtype=float)
        self.kf_live = loop.sim.controller.joints.kf_hat  # the estimate itself, read between ticks
        self.kf_low, self.kf_high = self.kf_live.copy(), self.kf_live.copy()
        self.warm_up = min(5_000, ticks_total // 10)  # first chunk boundary at or after this
        self.hist = np.zeros(_HIST_US + 1, dtype=np.int64)
        self.drag_until = -1
        self.tick = 0
        self.seen_event = None
        self.wall0 = time.perf_counter()
        ctrl = loop.sim.controller
        limits = getattr(ctrl, "joint_limits", None) or JointLimitParameters()
        self.stops = limits.stops(loop.sim.arm.model)
        n_q = self.stops.shape[1]
        self.report.soft_stop_min_rad = [float("inf")] * n_q
        self.report.at_soft_stop_s = [0.0] * n_q
        self.report.at_soft_stop_dragging_s = [0.0] * n_q

    @property
    def done(self) -> bool:
        return self.tick >= self.ticks_total

    def chunk(self) -> None:
        """One random user action, then up to 100 ms of ticks, then the checks."""
        loop, rng, report = self.loop, self.rng, self.report
        tick = self.tick
        if tick >= self.warm_up and not report.memory_start_mb:
            report.memory_start_mb = _rss_mb()
        before = loop.snapshot()
        invalid = None
        try:
            invalid = _random_event(loop, rng, report, tick, before)
            if invalid == "drag":
                self.drag_until = tick + int(rng.integers(500, 3000))
                invalid = None
            elif tick >= self.drag_until and loop.snapshot().dragging:
                loop.set_drag_target(None)
            elif loop.snapshot().dragging:
                # The hand wanders: a new target near the tool every 100 ms.
                loop.set_drag_target(loop.snapshot().tool_position + rng.normal(0, 0.02, 3))
        except Exception as exc:  # the soak counts, it does not stop
            report.exceptions.append(f"t={before.t:.1f}s {type(exc).__name__}: {exc}")
            log.exception("soak event failed")
        n = min(_CHUNK, self.ticks_total - tick)
        self._ticks(n)
        self.tick = tick + n
        snap = loop.snapshot()
        if invalid is not None:
            _check_unchanged(before, snap, invalid, report)
        self._check(snap, n)

    def _ticks(self, n: int) -> None:
        loop, hist, clock = self.loop, self.hist, time.perf_counter
        kf_low, kf_high, kf_live = self.kf_low, self.kf_high, self.kf_live
        t_start = loop.sim.meas.t
        try:
            for _ in range(n):
                t0 = clock()
                loop.run_ticks(1)
                hist[min(int((clock() - t0) * 1e6), _HIST_US)] += 1
                np.minimum(kf_low, kf_live, out=kf_low)
                np.maximum(kf_high, kf_live, out=kf_high)
                self.report.contact_ticks += loop.sim.meas.in_contact
        except Exception as exc:
            self.report.exceptions.append(
                f"t={t_start:.1f}s run_ticks: {type(exc).__name__}: {exc}")
            log.exception("soak ticks failed")

    def _check(self, snap, n: int) -> None:
        loop, report = self.loop, self.report
        history = loop.history(n * CONTROL_PERIOD)
        if not (_finite(snap.q, snap.tool_position, snap.f_est, snap.f_true, snap.kf_hat,
                        loop.sim.tau)
                and all(_finite(v) for v in history.values())):
            report.nan_checks_failed += 1
        distance = np.minimum(np.asarray(snap.q) - self.stops[0], self.stops[1] - np.asarray(snap.q))
        at_stop = distance < AT_STOP_RAD
        for j in range(distance.size):
            report.soft_stop_min_rad[j] = min(report.soft_stop_min_rad[j], float(distance[j]))
            report.at_soft_stop_s[j] += at_stop[j] * n * CONTROL_PERIOD
            report.at_soft_stop_dragging_s[j] += at_stop[j] * snap.dragging * n * CONTROL_PERIOD
        event = snap.stability.last if snap.stability is not None else None
        if event is not None and event is not self.seen_event:
            self.seen_event = event
            report.stability_firings += 1
            report.stability_moves += event.action == "moved"
            report.stability_holds += event.action == "held"
            stops = ", ".join(f"joint {j + 1} {distance[j]:.3f} rad from its soft stop"
                              for j in np.flatnonzero(at_stop)) or "no joint at a soft stop"
            report.stability_events.append(
                f"t={event.t:.1f}s {event.message} [{fault_context(snap)}; {stops}]")
        if snap.fault:
            report.faults.append(f"t={snap.t:.1f}s {snap.fault} [{fault_context(snap)}]")
            report.divergences += "divergence" in snap.fault
            report.joint_limit_holds += "joint-limit" in snap.fault
            report.saturation_holds += "torque saturation" in snap.fault
            loop.resume()
        if not loop.sim.controller.parameters_within_bounds():
            if report.adapted_within_bounds:
                report.exceptions.append(f"t={snap.t:.1f}s adapted parameters left their bounds")
            report.adapted_within_bounds = False
        kf = np.asarray(snap.kf_hat, dtype=float) / self.kf_initial
        report.kf_hat_min_ratio = float(min(report.kf_hat_min_ratio, kf.min()))
        report.kf_hat_max_ratio = float(max(report.kf_hat_max_ratio, kf.max()))

    def finish(self) -> SoakReport:
        """The report of the chunks run (k_f against the truth, memory, tick times)."""
        report, hist = self.report, self.hist
        _kf_against_truth(report, self.loop, self.kf_low, self.kf_high)
        report.memory_end_mb = _rss_mb()
        report.memory_growth_mb = report.memory_end_mb - report.memory_start_mb
        report.ticks = int(hist.sum())
        report.simulated_s = report.ticks * CONTROL_PERIOD
        report.wall_s = time.perf_counter() - self.wall0
        cumulative = np.cumsum(hist)
        report.tick_p50_us = float(np.searchsorted(cumulative, 0.50 * cumulative[-1]))
        report.tick_p99_us = float(np.searchsorted(cumulative, 0.99 * cumulative[-1]))
        report.tick_max_us = float(np.flatnonzero(hist)[-1]) if cumulative[-1] else 0.0
        report.slow_ticks = int(hist[int(CONTROL_PERIOD * 1e6):].sum())
        return report


def _drive(loop: ControlLoop, rng: np.random.Generator, ticks_total: int) -> SoakReport:
    run = SoakRun(loop, rng, ticks_total)
    while not run.done:
        run.chunk()
    return run.finish()


def _kf_against_truth(report: SoakReport, loop: ControlLoop, kf_low: np.ndarray,
                      kf_high: np.ndarray) -> None:
    """The per-joint range of ``k_f_hat / k_f`` and the bounds it touched."""
    joints = loop.sim.controller.joints
    truth = np.asarray(loop.sim.plant.joint_stiffness, dtype=float)
    bounds = joints.kf_bounds
    nominal = np.asarray(loop.sim.plant.params.joints.joint_stiffness, dtype=float)
    report.kf_true_over_nominal = [float(v) for v in truth / nominal]
    report.kf_hat_true_min = [float(v) for v in kf_low / truth]
    report.kf_hat_true_max = [float(v) for v in kf_high / truth]
    report.kf_hat_true_end = [float(v) for v in joints.kf_hat / truth]
    # Touched: within a relative 1e-9 of the bound (the projection stops exactly there).
    touched = (kf_low <= bounds.lower * (1 + 1e-9)) | (kf_high >= bounds.upper * (1 - 1e-9))
    report.kf_bound_touched = [bool(v) for v in touched]
    # Per joint, whichever of its lowest and highest ratio lies farther from 1.
    low, high = kf_low / truth, kf_high / truth
    report.kf_hat_true_worst = [float(v) for v in np.where(1.0 - low >= high - 1.0, low, high)]
    report.kf_hat_worst_error = float(max(np.max(1.0 - kf_low / truth),
                                          np.max(kf_high / truth - 1.0), 0.0))
    report.kf_hat_near_truth = bool(report.kf_hat_worst_error <= KF_TOLERANCE and not touched.any())


def fault_context(snap) -> str:
    """What the loop was doing when a fault hit (for the report's ``faults``)."""
    adm = snap.admittance
    drag = (f"dragging {np.linalg.norm(snap.f_human[:3]):.0f} N" if snap.dragging
            else "no drag")
    return (f"{snap.scenario}, {snap.force_source}, {drag}, "
            f"{'in contact' if snap.in_contact else 'free'}, z M/D/K = "
            f"{adm.M_d[2]:.3g}/{adm.D_d[2]:.3g}/{adm.K_d[2]:.3g}")


def _random_event(loop: ControlLoop, rng: np.random.Generator, report: SoakReport,
                  tick: int, snap) -> str | None:
    """One random user action; returns "drag" for a new drag, the name of a
    refused invalid input, or None."""
    event = rng.random()
    if event < 0.05:
        if snap.dragging:
            return None
        report.drags += 1
        loop.set_drag_target(snap.tool_position + rng.uniform(-0.12, 0.12, 3))
        return "drag"
    if event < 0.08:
        try:
            loop.set_admittance(random_admittance(rng))
        except RefusedCommand:  # well-formed, outside the measured envelope
            report.envelope_refusals += 1
        else:
            report.accepted_inputs += 1
    elif event < 0.10:
        report.scenario_switches += 1
        loop.set_scenario(str(rng.choice(["free_drag", "trajectory"])))
        try:
            loop.set_force_source(str(rng.choice(["observer", "sensor", "truth"])))
        except RefusedCommand:  # the compensated rendering keeps the sensor apart
            report.source_refusals += 1
    elif event < 0.12:
        report.obstacle_changes += 1
        z = snap.tool_position[2] - rng.uniform(0.0, 0.06)
        loop.set_obstacle(bool(rng.random() < 0.8), float(z))
    elif event < 0.16:
        name, call = _INVALID_INPUTS[int(rng.integers(len(_INVALID_INPUTS)))]
        try:
            call(loop)
        except VdcError:
            report.refused_inputs += 1
            return name
        except Exception as exc:
            report.invalid_accepted.append(
                f"t={snap.t:.1f}s {name}: raised {type(exc).__name__} instead of VdcError: {exc}")
        else:
            report.invalid_accepted.append(f"t={snap.t:.1f}s {name}: accepted")
    return None


def _check_unchanged(before, after, name: str, report: SoakReport) -> None:
    """A refused input left the loop's settings alone."""
    if before.fault is not None or after.fault is not None:
        return  # resuming from a fault may switch the scenario on its own
    if after.stability.firings != before.stability.firings:
        return  # the stability watch moved the admittance meanwhile
    same = (after.admittance is before.admittance
            and after.force_source == before.force_source
            and after.scenario == before.scenario
            and after.obstacle_enabled == before.obstacle_enabled
            and after.obstacle_height == before.obstacle_height
            and after.paused == before.paused)
    if not same:
        report.invalid_accepted.append(f"t={before.t:.1f}s {name}: refused but changed the loop")
