"""One envelope-sweep run with the stability watch and the fault monitor riding along.

``watched_run(spec)`` runs the sweep's scenario (``app.sweep.scenario``:
approach, contact, push, release, with the rendering's own limits off, as the
sweep runs it) and records, tick by tick and without changing anything:

* when the stability watch (``controller.oscillation``) first fires;
* when the loop's fault monitor (``app.runtime.faults``, the thresholds the
  dashboard's loop would use) would first have faulted, and why;
* the sweep classifier's verdict of the whole run (``app.sweep.classifier``);
* optionally, when other settings of the watch, riding along on the same
  signal, would have fired (``alternatives``): what the settings' stated
  reasons on ``docs/dashboard.md`` are measured with.

The tests and ``vdc-lab study watch`` use it to show that the watch catches
the admittances the envelope calls unstable before any fault does.
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass, field

import numpy as np

from controller.oscillation import SATURATION_LEVEL, OscillationWatch, OscillationWatchParameters

from .classifier import Thresholds, classify, sustained_from
from .scenario import WINDOW, RunSignals, RunSpec, run_scenario


@dataclass(frozen=True)
class WatchedRun:
    """What one watched run saw (times from the run's start [s], None: never).

    Attributes:
        verdict: the sweep classifier's verdict of the run.
        fired_at: when the watch fired.
        fired_by: its cause (``OscillationWatch.cause``), or None.
        fault_at: when the fault monitor would have faulted first.
        fault_kind: that fault's kind (``FaultMonitor.kind``), or None.
        peak_ratio: the largest band RMS over the watch's threshold [-].
        ran_s: how long the run ran (shorter when it diverged) [s].
        cycle_from: when the oscillation that lasts began: the time from which
            the tool velocity's band RMS, over the watch's own averaging window,
            stays above the classifier's threshold to the run's end
            (``classifier.sustained_from``); None if, over the classifier's
            window, it ended below (what the classifier saw has ended). The
            classifier's window (0.4 s) would merge a ring that has died out
            into a cycle that follows it within the window's length.
        alternatives: when each of the alternative settings fired, by name.
    """

    verdict: str
    fired_at: float | None
    fault_at: float | None
    fault_kind: str | None
    peak_ratio: float
    ran_s: float
    cycle_from: float | None = None
    fired_by: str | None = None
    alternatives: dict[str, float | None] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def the_sweeps_part(signals: RunSignals, duration: float) -> RunSignals:
    """``signals`` cut to the sweep's own run of ``duration`` [s] (what the
    sweep's classifier saw: a divergence after it did not happen there)."""
    n = min(len(signals.tau), int(round(duration / signals.dt)))
    late = signals.diverged_at is not None and signals.diverged_at >= duration
    return dataclasses.replace(
        signals, contact_force=signals.contact_force[:n], tool_velocity=signals.tool_velocity[:n],
        tau=signals.tau[:n], diverged=None if late else signals.diverged,
        diverged_at=None if late else signals.diverged_at)


def watched_run(spec: RunSpec, params: OscillationWatchParameters | None = None,
                alternatives: dict[str, OscillationWatchParameters] | None = None,
                extra_rest: float = 0.0) -> WatchedRun:
    """Run ``spec`` with the watch and the fault monitor observing (module docstring).

    ``extra_rest`` [s]: the run goes on that long in free rest after the sweep's
    run (``run_scenario``), for a cycle that starts too late in it for the
    watch's window to fill; ``verdict`` is still the classifier's verdict of
    the sweep's part alone.
    """
    from app.runtime.faults import FaultMonitor, fault_limits_for

    watch = OscillationWatch(params)
    others = {name: OscillationWatch(p) for name, p in (alternatives or {}).items()}
    other_fired: dict[str, float | None] = dict.fromkeys(others)
    seen = {"monitor": None, "t0": None, "tau": None, "fired": None, "fault": None, "kind": None,
            "level": None}

    def observe(sim, meas) -> None:
        if seen["monitor"] is None:
            seen["monitor"] = FaultMonitor(fault_limits_for(sim))
            seen["monitor"].rearm(meas)
            seen["t0"] = meas.t - 1e-3
            seen["tau"] = sim.plant.gravity_torque()
            seen["level"] = SATURATION_LEVEL * np.asarray(sim.plant.params.joints.torque_limit)
        t = meas.t - seen["t0"]
        v, f = meas.tool_velocity[:3], meas.human_wrench[:3]
        # The command applied in this tick at the actuators' limit, as the loop's guard sees it.
        saturated = bool((np.abs(seen["tau"]) >= seen["level"]).any())
        if watch.update(v, f, saturated) and seen["fired"] is None:
            seen["fired"] = t
            seen["cause"] = watch.cause
        for name, other in others.items():
            if other.update(v, f, saturated) and other_fired[name] is None:
                other_fired[name] = t
        if seen["fault"] is None:
            monitor = seen["monitor"]
            if monitor.check(meas, seen["tau"], sim.force_source) is not None:
                seen["fault"], seen["kind"] = t, monitor.kind
        seen["tau"] = np.array(sim.tau)

    signals = run_scenario(spec, observe=observe, extra_rest=extra_rest)
    th = Thresholds()
    v = signals.tool_velocity

    def lasting(window: float) -> float | None:
        return sustained_from(v, signals.dt, th.band_hz, window, th.velocity_threshold)

    cycle_from = lasting(WINDOW * spec.time_scale)
    if cycle_from is not None:  # a dip in the last short window: the long window's start
        cycle_from = lasting(watch.params.window_s) or cycle_from
    return WatchedRun(verdict=classify(the_sweeps_part(signals, spec.duration)).verdict,
                      cycle_from=cycle_from, fired_at=seen["fired"], fired_by=seen.get("cause"),
                      fault_at=seen["fault"], fault_kind=seen["kind"],
                      peak_ratio=float(watch.peak_ratio), ran_s=len(signals.tau) * signals.dt,
                      alternatives=other_fired)


__all__ = ["WatchedRun", "watched_run"]
