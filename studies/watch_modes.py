"""What oscillates when the stability watch fires in the soak: the joints, the mode, its growth.

``vdc-lab soak`` is seeded and deterministic. This runs it (``app.soak.SoakRun``, the
watch acting as in the soak, so every firing falls where the soak's report puts it),
records every tick's joint positions and velocities, the required joint velocity
``dq_r`` of (35) and the tool velocity over the last ``RECORD_S``, and copies the whole
loop every ``CHECKPOINT_TICKS`` (``studies.loop_checkpoint``). At each firing it reports:

* **the joints against their soft limits** (``controller.joint_limits``): each joint's
  distance to its stop position at the firing and its least over the last second, and
  the share of that second in which the velocity damper held ``dq_r`` at its bound;
* **the mode**: the peak frequencies of the tool velocity over the last 2 s before the
  firing (Welch, 1 Hz bins, per axis, in 2-15 Hz and in 15-100 Hz); over the last
  second its RMS in 2-10 Hz (the soft limit's hunting
  was about 4 Hz) and in the watch's 20-80 Hz band (zero-phase), and per joint the
  20-80 Hz RMS of its velocity, its share of the joints' band energy and its peak
  frequency (15-100 Hz);
* **growth before the firing**: the tool's 20-80 Hz RMS in 0.25 s windows over the
  ``LEAD_S`` before it;
* **what it does when left alone**: from the last copy taken while the band was quiet
  (at least 1 s before the firing) the soak's own user (its generator copied) runs on
  with the watch *observing only* to ``AFTER_S`` past the firing, once as recorded and
  once with the soft joint limits taken away (``limits_off``: stops at +-inf, no
  barrier, no damper); per 0.5 s window the tool's 20-80 Hz RMS, and whether it
  *sustains* (the last second above the classifier's 10 mm/s).

Run: ``uv run vdc-lab study watch_modes --out static/report/watch --seed S``
(``watch_modes_seedS.json``).
"""

from __future__ import annotations

import collections
import copy
import os

import numpy as np
from scipy import signal

from controller.oscillation import LIMIT_CYCLE_VELOCITY

from .watch_band import WATCH_BAND as _BAND
from .watch_patch import patch_watch

STUDIES = {"soak": "the soak's firings: joints against their soft limits, the mode, its growth"}
#: Soak length scanned [min]; the scan stops after the soak report's last firing.
MINUTES = 10.0
#: Ticks kept in the record [s], a copy of the loop every this many ticks, the last KEEP kept.
RECORD_S = 3.0
CHECKPOINT_TICKS = 500
KEEP = 8
#: The copy run from lies at least this long before the firing [s]; branches end AFTER_S past it.
LEAD_S = 2.0
AFTER_S = 3.0
DT = 1e-3
_LOW = signal.butter(4, (2.0, 10.0), "bandpass", fs=1000.0, output="sos")
_STATE = {"only": False, "rec": None}


class _Record:
    """A ring of the last ``RECORD_S`` of ticks: t, q, dq, dq_r, clamped, tool v, fired."""

    def __init__(self, n_joints: int, ticks: int) -> None:
        self.n, self.rows, self.i = n_joints, np.zeros((ticks, 2 + 4 * n_joints + 3)), 0

    def add(self, meas, ctrl, fired: bool) -> None:
        n, stops, rate = self.n, ctrl._lim_stops, ctrl._lim_params[0]
        q, dq_r = meas.q[:n], ctrl._dq_r
        high, low = rate * (stops[1] - q), -rate * (q - stops[0])
        row = self.rows[self.i % len(self.rows)]
        row[0], row[1] = meas.t, fired
        row[2:2 + n], row[2 + n:2 + 2 * n], row[2 + 2 * n:2 + 3 * n] = q, meas.dq[:n], dq_r
        row[2 + 3 * n:2 + 4 * n] = (np.abs(dq_r - high) < 1e-12) | (np.abs(dq_r - low) < 1e-12)
        row[2 + 4 * n:] = meas.tool_velocity[:3]
        self.i += 1

    def ordered(self) -> np.ndarray:
        k = min(self.i, len(self.rows))
        return np.roll(self.rows, -self.i % len(self.rows), axis=0)[-k:] if self.i else self.rows[:0]


def _record(guard, meas, fired) -> None:
    if _STATE["rec"] is not None:
        _STATE["rec"].add(meas, _STATE["ctrl"], fired)


def _patch_watch():
    return patch_watch(_record, lambda: _STATE["only"])


def _rms(x) -> float:
    return round(float(np.sqrt(np.mean(np.square(x)))) * 1e3, 1) if len(x) else None


def _peak_hz(x: np.ndarray, low: float, high: float) -> float:
    f, p = signal.welch(x, fs=1.0 / DT, nperseg=min(len(x), 1024), detrend="linear")
    keep = (f >= low) & (f <= high)
    return round(float(f[keep][np.argmax(p[keep])]), 1)


def _windows(t, band, start, stop, width) -> list:
    edges = np.arange(start, stop - 1e-9, width)
    return [_rms(band[(t > a) & (t <= a + width)]) for a in edges]


def _mode(rows: np.ndarray, n: int, stops: np.ndarray, t_fired: float) -> dict:
    """The joints, the mode and the growth over the record ending at the firing."""
    t, q, dq = rows[:, 0], rows[:, 2:2 + n], rows[:, 2 + n:2 + 2 * n]
    clamped, v = rows[:, 2 + 3 * n:2 + 4 * n], rows[:, 2 + 4 * n:]
    last, two = t > t_fired - 1.0, t > t_fired - 2.0
    band_v = np.linalg.norm(signal.sosfiltfilt(_BAND, v, axis=0), axis=1)
    low_v = np.linalg.norm(signal.sosfiltfilt(_LOW, v, axis=0), axis=1)
    band_q = signal.sosfiltfilt(_BAND, dq, axis=0)[last]
    energy = np.mean(band_q ** 2, axis=0)
    distance = np.minimum(q - stops[0], stops[1] - q)
    finite = np.isfinite(distance[-1])
    return {
        "stop_distance_rad": [round(float(d), 3) if f else None for d, f in zip(distance[-1], finite)],
        "least_stop_distance_1s_rad": [round(float(d), 3) if f else None
                                       for d, f in zip(distance[last].min(axis=0), finite)],
        "damper_bound_share_1s": [round(float(c), 2) for c in clamped[last].mean(axis=0)],
        "tool_peak_hz_2_15_xyz": [_peak_hz(v[two, i], 2.0, 15.0) for i in range(3)],
        "tool_peak_hz_15_100_xyz": [_peak_hz(v[two, i], 15.0, 100.0) for i in range(3)],
        "tool_2_10hz_rms_mm_s": _rms(low_v[last]), "tool_band_rms_mm_s": _rms(band_v[last]),
        "joint_band_rms_mrad_s": [round(float(np.sqrt(e)) * 1e3, 1) for e in energy],
        "joint_band_share": [round(float(e / energy.sum()), 2) for e in energy],
        "joint_peak_hz_2_15": [_peak_hz(dq[two, c], 2.0, 15.0) for c in range(n)],
        "joint_peak_hz_15_100": [_peak_hz(dq[two, c], 15.0, 100.0) for c in range(n)],
        "band_rms_before_mm_s": _windows(t, band_v, t_fired - LEAD_S, t_fired, 0.25),
    }


def _without_limits(loop) -> None:
    stops = loop.sim.controller._lim_stops
    stops[0], stops[1] = -np.inf, np.inf


def _branch(point, t_fired: float, limits_off: bool) -> dict:
    from app.soak import SoakRun
    from studies.loop_checkpoint import clone

    loop = clone(point["loop"])
    run = SoakRun(loop, copy.deepcopy(point["rng"]), point["ticks_total"])
    run.tick, run.drag_until = point["tick"], point["drag_until"]
    run.seen_event = loop.snapshot().stability.last
    if limits_off:
        _without_limits(loop)
    rec = _Record(loop.sim.controller.n_joints, int((t_fired + AFTER_S - point["t"]) / DT) + 200)
    _STATE.update(only=True, rec=rec, ctrl=loop.sim.controller)
    try:
        while loop.sim.meas.t < t_fired + AFTER_S and not loop.snapshot().fault:
            run.chunk()
    finally:
        _STATE.update(only=False, rec=None)
    rows = rec.ordered()
    t, v = rows[:, 0], rows[:, -3:]
    band = np.linalg.norm(signal.sosfiltfilt(_BAND, v, axis=0), axis=1)
    last = _rms(band[t > t_fired + AFTER_S - 1.0])
    return {"limits_off": limits_off, "watch_fired_s": [round(float(x), 2) for x in t[rows[:, 1] > 0]],
            "band_rms_0.5s_from_fired_minus_1s_mm_s": _windows(t, band, t_fired - 1.0, t_fired + AFTER_S, 0.5),
            "band_rms_last_s_mm_s": last, "fault": loop.snapshot().fault,
            "sustains": bool((last or 0.0) > LIMIT_CYCLE_VELOCITY * 1e3)}


def _last_firing_s(seed: int) -> float | None:
    """The soak report's last firing for ``seed`` (static/report/soak_kf), None if unknown."""
    import json
    import re

    path = os.path.join("static", "report", "soak_kf", f"seed{seed}_10min.json")
    try:
        with open(path) as fh:
            events = json.load(fh)["stability_events"]
    except (OSError, ValueError, KeyError):
        return None
    times = [float(re.match(r"t=([\d.]+)s", e).group(1)) for e in events]
    return max(times) if times else None


def _progress(path: str | None, result: dict) -> None:
    if path:
        import json

        with open(path, "w") as fh:
            json.dump({**result, "complete": False}, fh, indent=1)


def probe_soak(seed: int = 0, minutes: float = MINUTES, progress: str | None = None) -> dict:
    """The soak (seed ``seed``) to its last firing, each firing measured (module docstring)."""
    from app.plant import CONTROL_PERIOD
    from app.runtime import ControlLoop
    from app.soak import SoakRun, fault_context
    from studies.loop_checkpoint import clone

    restore = _patch_watch()
    try:
        loop = ControlLoop()
        ctrl = loop.sim.controller
        n = ctrl.n_joints
        stops = ctrl._lim_stops.copy()
        rng = np.random.default_rng(seed)
        ticks_total = int(round(minutes * 60.0 / CONTROL_PERIOD))
        run = SoakRun(loop, rng, ticks_total)
        end = _last_firing_s(seed)
        stop_s = minutes * 60.0 if end is None else min(minutes * 60.0, end + 1.0)
        rec = _Record(n, int(RECORD_S / DT))
        _STATE.update(rec=rec, ctrl=ctrl, only=False)
        points, firings = collections.deque(maxlen=KEEP), []
        while not run.done and loop.sim.meas.t < stop_s:
            if run.tick % CHECKPOINT_TICKS == 0:
                _STATE["rec"] = None
                points.append({"loop": clone(loop), "rng": copy.deepcopy(rng), "tick": run.tick,
                               "drag_until": run.drag_until, "ticks_total": ticks_total,
                               "t": float(loop.sim.meas.t), "rms": float(loop._stability.watch.rms)})
                _STATE.update(rec=rec, ctrl=ctrl)
            before = run.report.stability_firings
            run.chunk()
            if run.report.stability_firings == before:
                continue
            snap = loop.snapshot()
            t_fired = float(snap.stability.last.t)
            rows = rec.ordered()
            rows = rows[rows[:, 0] <= t_fired]
            quiet = [p for p in points if p["t"] <= t_fired - 1.0 and p["rms"] < 0.5 * LIMIT_CYCLE_VELOCITY]
            point = quiet[-1] if quiet else points[0]
            entry = {"t": round(t_fired, 2), "event": run.report.stability_events[-1],
                     "context": fault_context(snap), **_mode(rows, n, stops, t_fired),
                     "from_s": round(point["t"], 2),
                     "runs": [_branch(point, t_fired, off) for off in (False, True)]}
            _STATE.update(rec=rec, ctrl=ctrl, only=False)
            print(entry, flush=True)
            firings.append(entry)
            _progress(progress, {"seed": seed, "scanned_s": round(t_fired, 1), "firings": firings})
    finally:
        _STATE.update(rec=None, only=False)
        restore()
    return {"seed": seed, "scanned_s": round(float(loop.sim.meas.t), 1), "complete": True,
            "stops_rad": [[round(float(s), 3) for s in row] for row in stops], "firings": firings}


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .study_runner import run_named_studies

    seed = 0 if seed is None else int(seed)
    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study watch_modes --out {out} --seed {seed}", "seed": seed}
    return run_named_studies(out, only, tuple(STUDIES), lambda name: probe_soak(
        seed, progress=os.path.join(out, f"watch_modes_seed{seed}.partial.json")),
                             f"watch_modes_seed{seed}.json", header)


__all__ = ["STUDIES", "probe_soak", "run_study"]
