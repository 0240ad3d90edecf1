"""Why the stability watch fires inside the measured map in the soak: one factor at a time.

``vdc-lab soak`` is seeded and deterministic. This runs it (``app.soak.SoakRun``,
the watch acting as in the soak) and copies the whole loop every
``CHECKPOINT_TICKS`` (``studies.loop_checkpoint``). At each of the first
``MAX_FIRINGS`` firings it goes back to the last copy taken while the tool
velocity was quiet (the watch's band RMS below half its threshold, at least
``LEAD_S`` before the firing) and runs from there to ``AFTER_S`` past the
firing, with the soak's own random user (its generator copied) and the
watch *observing only* (it is counted but neither moves nor holds), once as
recorded and once per variant of ``VARIANTS``, each removing one factor in
which the soak's use differs from the z map's runs, at the copy and at every
later user action that would bring it back:

* ``xy_map``: x and y at section 5.3's values, those of every z map run
  (``app.sweep.scenario.build_simulation``); ``xy_as_z``: x and y equal to z;
* ``rotation_damped``: the rotation's D_rot times 4 (the map's rotation is the soak's);
* ``observer``: the force source the map was measured with;
* ``no_drag``, ``no_contact``: the drag released and refused, the obstacle off;
* ``no_blend``: admittance changes at once (no 80 ms blend);
* ``no_switch``: the scenario kept; ``free_drag``: the section 5.3 path left for free drag;
* ``no_input``: no user action at all after the copy.

Each run is judged like the envelope's runs: the 20-80 Hz band RMS of the tool
velocity (zero-phase, vector norm) over the last second, against the
classifier's 10 mm/s; and whether the watch fired. The summary also gives the
firing's context: the admittance of every axis, the scenario, the force
source, the drag, the contact and the time since the last admittance change
and scenario switch.

Run: ``uv run vdc-lab study watch_factors --out static/report/watch [--seed S] [--only
soak|xy_in_sweep|path]`` (``watch_factors_seedS.json``); ``xy_in_sweep`` and ``path``
are the two checks of ``studies.watch_xy_coupling`` and ``studies.watch_path``.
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

STUDIES = {"soak": "the soak's first firings, each run again one factor removed at a time",
           "xy_in_sweep": "z map nodes in the map's own run with the soak's soft x/y "
                          "(studies.watch_xy_coupling)",
           "path": "the first firing's admittance and map nodes on the section 5.3 path from "
                   "home (studies.watch_path)"}
FILENAME = "watch_factors.json"
#: Soak length scanned for firings [min] and the firings probed.
MINUTES = 10.0
MAX_FIRINGS = 3
#: A copy of the loop every this many ticks, the last ``KEEP`` kept.
CHECKPOINT_TICKS = 500
KEEP = 12
#: The copy run from lies at least this long before the firing [s]; the runs end this long after it [s].
LEAD_S = 1.0
AFTER_S = 2.0
_OBSERVE = {"only": False, "rows": None}


def _record(guard, meas, fired) -> None:
    if _OBSERVE["rows"] is not None:
        _OBSERVE["rows"].append((meas.t, *meas.tool_velocity[:3], meas.in_contact,
                                 guard.watch.rms, fired))


def _patch_watch():
    """The watch records every tick into ``_OBSERVE['rows']``; observes only when asked."""
    return patch_watch(_record, lambda: _OBSERVE["only"])


def _axes(p, i: int) -> list[float]:
    return [round(float(p.M_d[i]), 2), round(float(p.D_d[i]), 1), round(float(p.K_d[i]), 0)]


def _with_xy(p, source):
    M, D, K = (np.array(v, dtype=float) for v in (p.M_d, p.D_d, p.K_d))
    for i in (0, 1):
        M[i], D[i], K[i] = source(i)
    return p.replace(M_d=M, D_d=D, K_d=K)


def _xy_map(p):
    from app.simulation import section53_admittance

    s = section53_admittance()
    return _with_xy(p, lambda i: (s.M_d[i], s.D_d[i], s.K_d[i]))


def _xy_as_z(p):
    return _with_xy(p, lambda i: (p.M_d[2], p.D_d[2], p.K_d[2]))


def _rotation_damped(p):
    return p.replace(D_rot=np.asarray(p.D_rot, dtype=float) * 4.0)


def _admittance_variant(change):
    def apply(loop):
        set_admittance = loop.set_admittance
        loop.set_admittance = lambda p: set_admittance(change(p))
        set_admittance(change(loop.sim.admittance))
    return apply


def _observer(loop):
    set_source = loop.set_force_source
    loop.set_force_source = lambda name: set_source("observer")
    set_source("observer")


def _no_drag(loop):
    set_target = loop.set_drag_target
    loop.set_drag_target = lambda target: set_target(None)
    set_target(None)


def _no_contact(loop):
    set_obstacle = loop.set_obstacle
    loop.set_obstacle = lambda enabled, height=None: set_obstacle(False, height)
    set_obstacle(False, float(loop.sim.plant.obstacle_height))


def _no_blend(loop):
    loop.sim.controller.admittance.blend_time = 0.0


def _no_switch(loop):
    loop.set_scenario = lambda name: None


def _free_drag(loop):
    loop.set_scenario("free_drag")
    _no_switch(loop)


VARIANTS = collections.OrderedDict([
    ("as_recorded", None), ("no_input", None),
    ("xy_map", _admittance_variant(_xy_map)), ("xy_as_z", _admittance_variant(_xy_as_z)),
    ("rotation_damped", _admittance_variant(_rotation_damped)), ("observer", _observer),
    ("no_drag", _no_drag), ("no_contact", _no_contact), ("no_blend", _no_blend),
    ("no_switch", _no_switch), ("free_drag", _free_drag)])


def _judge(rows: list, t_fired: float) -> dict:
    d = np.array(rows, dtype=float)
    t, v = d[:, 0], d[:, 1:4]
    band = np.linalg.norm(signal.sosfiltfilt(_BAND, v, axis=0), axis=1)
    last = t > t_fired + AFTER_S - 1.0
    around = (t > t_fired - 0.4) & (t <= t_fired + 0.4)
    def rms_mm_s(m):  # None: the run ended (a fault) before the window
        return round(float(np.sqrt(np.mean(band[m] ** 2))) * 1e3, 1) if m.any() else None

    rms_last = rms_mm_s(last)
    fired = [round(float(x), 2) for x in t[d[:, 6] > 0]]
    return {"band_rms_around_mm_s": rms_mm_s(around), "band_rms_last_s_mm_s": rms_last,
            "watch_fired_s": fired, "contact_share": round(float(d[:, 4].mean()), 2),
            "oscillates": bool((rms_last or 0.0) > LIMIT_CYCLE_VELOCITY * 1e3 or fired)}


def _branch(point, name: str, t_fired: float) -> dict:
    from studies.loop_checkpoint import clone

    from app.soak import SoakRun

    loop = clone(point["loop"])
    run = SoakRun(loop, copy.deepcopy(point["rng"]), point["ticks_total"])
    run.tick, run.drag_until = point["tick"], point["drag_until"]
    run.seen_event = loop.snapshot().stability.last
    apply = VARIANTS[name]
    if apply is not None:
        apply(loop)
    rows: list = []
    _OBSERVE["only"], _OBSERVE["rows"] = True, rows
    try:
        while loop.sim.meas.t < t_fired + AFTER_S and not loop.snapshot().fault:
            if name == "no_input":
                run._ticks(100)
                run.tick += 100
            else:
                run.chunk()
    finally:
        _OBSERVE["only"], _OBSERVE["rows"] = False, None
    return {"variant": name, **_judge(rows, t_fired), "fault": loop.snapshot().fault}


def _context(loop, snap, changes: dict) -> dict:
    a = snap.admittance
    return {"t": round(float(snap.t), 2), "scenario": snap.scenario, "force_source": snap.force_source,
            "dragging": bool(snap.dragging), "in_contact": bool(snap.in_contact),
            "x": _axes(a, 0), "y": _axes(a, 1), "z": _axes(a, 2),
            "rotation_M_D_K": [float(a.M_rot[0]), float(a.D_rot[0]), float(a.K_rot[0])],
            "since_admittance_s": round(float(snap.t - changes["admittance"]), 2),
            "since_scenario_s": round(float(snap.t - changes["scenario"]), 2)}


def probe_soak(seed: int = 0, minutes: float = MINUTES, max_firings: int = MAX_FIRINGS) -> dict:
    """The soak (seed ``seed``) to its ``max_firings``-th firing, each probed (module docstring)."""
    from app.runtime import ControlLoop
    from app.soak import SoakRun
    from app.plant import CONTROL_PERIOD
    from studies.loop_checkpoint import clone

    restore = _patch_watch()
    try:
        loop = ControlLoop()
        rng = np.random.default_rng(seed)
        ticks_total = int(round(minutes * 60.0 / CONTROL_PERIOD))
        run = SoakRun(loop, rng, ticks_total)
        changes = {"admittance": 0.0, "scenario": 0.0}
        set_admittance, set_scenario = loop.set_admittance, loop.set_scenario

        def admittance(p):
            set_admittance(p)
            changes["admittance"] = float(loop.sim.meas.t)

        def scenario(name):
            set_scenario(name)
            changes["scenario"] = float(loop.sim.meas.t)

        loop.set_admittance, loop.set_scenario = admittance, scenario
        points, firings = collections.deque(maxlen=KEEP), []
        _OBSERVE["rows"] = None
        while not run.done and len(firings) < max_firings:
            if run.tick % CHECKPOINT_TICKS == 0:
                saved = clone(loop)
                del saved.set_admittance, saved.set_scenario  # the copy's own setters
                points.append({"loop": saved, "rng": copy.deepcopy(rng), "tick": run.tick,
                               "drag_until": run.drag_until, "ticks_total": ticks_total,
                               "t": float(loop.sim.meas.t), "rms": float(loop._stability.watch.rms)})
            before = run.report.stability_firings
            run.chunk()
            if run.report.stability_firings == before:
                continue
            snap = loop.snapshot()
            t_fired = float(snap.stability.last.t)
            quiet = [p for p in points if p["t"] <= t_fired - LEAD_S
                     and p["rms"] < 0.5 * LIMIT_CYCLE_VELOCITY]
            point = quiet[-1] if quiet else points[0]
            entry = {"event": run.report.stability_events[-1], **_context(loop, snap, changes),
                     "from_s": round(point["t"], 2),
                     "runs": [_branch(point, name, t_fired) for name in VARIANTS]}
            print(entry, flush=True)
            firings.append(entry)
    finally:
        restore()
    return {"seed": seed, "scanned_s": round(float(loop.sim.meas.t), 1), "firings": firings}


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .study_runner import run_named_studies

    seed = 0 if seed is None else int(seed)
    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study watch_factors --out {out} --seed {seed}",
              "seed": seed, "max_firings": MAX_FIRINGS, "variants": list(VARIANTS)}
    def run_one(name: str):
        if name == "xy_in_sweep":
            from .watch_xy_coupling import coupling_study

            return coupling_study(seed=seed)
        if name == "path":
            from .watch_path import path_study

            return path_study()
        return probe_soak(seed)

    return run_named_studies(out, only, tuple(STUDIES), run_one,
                             FILENAME.replace(".json", f"_seed{seed}.json"), header)


__all__ = ["MAX_FIRINGS", "STUDIES", "VARIANTS", "probe_soak", "run_study"]
