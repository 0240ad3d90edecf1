"""What the stability watch fires on outside the envelope's runs: real oscillation or false alarm.

Two measurements, each with the watch *observing only* (it fires, is counted
and re-armed, but the loop never moves the admittance or holds), so that what
follows a firing is what the loop does by itself:

* ``soft_limit``: the drag of ``tests/test_joint_limits.py`` (Table 1, the
  tool pulled by the full drag force toward joint 4's lower limit), on the
  default plant, on the plant without the per-robot friction spread, the
  gear ripple and the load-dependent friction, and with the soft limit's
  velocity-damper rate at 1 and 16 1/s instead of 4, each with the soft limit
  as before its re-solution for the held joint (``resolve_held`` off), and on
  the default plant with it: the tool velocity's spectrum over the last 3 s of
  pulling and the joints' motion there;
* ``soak``: ``vdc-lab soak`` (seed 0), each firing summarised from a 1 kHz
  record of the 2 s before and 3 s after it: what the loop was doing, the
  tool velocity's RMS per axis in the watch's 20-80 Hz band and in 8-30 Hz,
  the strongest frequency in each, and the band RMS second by second after it.

* ``preset``: the Section 5.3 preset against the 5 kN/m surface, seed 1, in the
  sweep's scenario (``vdc-lab study watch`` saw the watch fire there), window by window.

* ``soft_limit_inertia``: the ``soft_limit`` drag on the default plant with Table 1's
  ``M_d`` times 1, 0 and 2 (``Lambda_b`` = 0.1, 0 and 0.2 s), the soft limit as
  before its re-solution: the inertia shaping's share in the hunting.

Run: ``uv run python -m studies.watch_causes soft_limit|soft_limit_inertia|soak [MINUTES]|preset``; the
summaries go to ``static/report/watch/causes_<name>.json``.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy import signal

from .watch_band import WATCH_BAND

OUT = "static/report/watch/causes_{}.json"
LOW_BAND = signal.butter(4, (8.0, 30.0), "bandpass", fs=1000.0, output="sos")


def _rms(v: np.ndarray) -> list[float]:
    """Per-axis RMS [mm/s] of (n, 3) velocities [m/s]."""
    return [round(float(x) * 1e3, 1) for x in np.sqrt((v ** 2).mean(axis=0))]


def _peak_hz(v: np.ndarray, lo: float = 1.0, hi: float = 150.0) -> float:
    """The strongest frequency [Hz] of (n, 3) velocities in [lo, hi] (Welch, summed over axes)."""
    fr, p = signal.welch(v - v.mean(axis=0), fs=1000.0, nperseg=min(2048, len(v)), axis=0)
    m = (fr >= lo) & (fr <= hi)
    return round(float(fr[m][np.argmax(p.sum(axis=1)[m])]), 2)


def _observing(record):
    """Patch ``StabilityGuard.update`` to observe only; ``record(guard, meas, fired)`` each tick."""
    from app.runtime import stability

    original = stability.StabilityGuard.update

    def update(self, meas, tau=None):
        fired = original(self, meas, tau)
        if fired:
            self.watch.rearm()
        record(self, meas, fired)
        return False

    stability.StabilityGuard.update = update
    return lambda: setattr(stability.StabilityGuard, "update", original)


def _plant(variant: str):
    from app.plant import load_default_plant_parameters

    p = load_default_plant_parameters()
    if variant == "no spread, ripple or load friction":
        p = p.replace(friction=p.friction.replace(link_ripple=0.0, motor_ripple=0.0,
                                                  link_load_friction=0.0, motor_load_friction=0.0),
                      model_error=p.model_error.replace(friction_spread=0.0))
    return p


#: Table 1's M_d times these in ``soft_limit_inertia`` (Lambda_b 0.1 s times them).
INERTIA_SCALES = (1.0, 0.0, 2.0)
SOFT_LIMIT_VARIANTS = {"default": (None, 4.0), "no spread, ripple or load friction": (None, 4.0),
                       "damper rate 1 1/s": (None, 1.0), "damper rate 16 1/s": (None, 16.0)}


def soft_limit(variant: str, joint: int = 4, offset=(-0.35, 0.0, -0.15), seconds: float = 6.0,
               m_scale: float = 1.0, resolve_held: bool = True) -> dict:
    """The drag into ``joint``'s lower soft limit (module docstring), watch observing;
    Table 1's ``M_d`` times ``m_scale`` (``Lambda_b`` = 0.1 s times it); ``resolve_held``
    False: the soft limit as before its re-solution for the held joint
    (``JointLimitParameters.resolve_held``)."""
    from app.runtime import ControlLoop, LoopConfig
    from app.simulation import SimulationConfig, table1_admittance
    from controller.joint_limits import JointLimitParameters

    rows, fired = [], []
    restore = _observing(lambda g, m, f: (rows.append(np.r_[m.t, m.tool_velocity[:3], m.q]),
                                          f and fired.append(float(m.t))))
    try:
        loop = ControlLoop(LoopConfig(simulation=SimulationConfig(plant=_plant(variant))))
        rate = SOFT_LIMIT_VARIANTS[variant][1]
        # The controller takes its soft limits at construction only; a study may swap them,
        # in place: the tick's kernel reads the array bound at construction.
        ctrl = loop.sim.controller
        ctrl.joint_limits = JointLimitParameters(rate=rate, resolve_held=resolve_held)
        ctrl._lim_params[:] = ctrl.joint_limits.kernel_parameters()
        loop.reset()
        loop.resume()
        table1 = table1_admittance()
        loop.set_admittance(table1.replace(M_d=np.asarray(table1.M_d) * m_scale))
        loop.run_ticks(300)
        t0 = loop.snapshot().t
        loop.set_drag_target(loop.snapshot().tool_position + np.asarray(offset))
        loop.run_ticks(int(seconds * 1000))
        snap = loop.snapshot()
        lower = loop.sim.arm.model.lowerPositionLimit[joint - 1]
        stop = loop.sim.controller.joint_limits.stop_margin
        loop.stop()
    finally:
        restore()
    d = np.array(rows)
    t, v, q = d[:, 0] - t0, d[:, 1:4], d[:, 4:]
    last = t > seconds - 3.0
    if not last.any():  # the fault monitor held the arm before the last 3 s
        return {"variant": variant, "m_scale": m_scale, "damper_rate": rate,
                "resolve_held": resolve_held, "fault": snap.fault,
                "watch_fired_s": [round(x - t0, 3) for x in fired]}
    return {"variant": variant, "m_scale": m_scale, "damper_rate": rate,
            "resolve_held": resolve_held, "drag_force_n": round(float(np.linalg.norm(snap.f_human)), 1),
            "fault": snap.fault, "watch_fired_s": [round(x - t0, 3) for x in fired],
            "distance_to_limit_rad": round(float(q[-1, joint - 1] - lower), 4), "stop_margin_rad": stop,
            "tool_velocity_std_mm_s": _rms(v[last] - v[last].mean(axis=0)),
            "peak_hz": _peak_hz(v[last]), "watch_band_rms_mm_s": _rms(signal.sosfiltfilt(WATCH_BAND, v, axis=0)[last]),
            "watch_band_peak_hz": _peak_hz(v[last], 20.0, 80.0),
            "joint_range_mrad": [round(float(x) * 1e3, 2) for x in np.ptp(q[last], axis=0)]}


def firing_summary(t_fired: float, ctx: dict, rec: np.ndarray) -> dict:
    """One firing from its 1 kHz record ``rec`` (n, 5: t [s], tool velocity (3) [m/s], in contact)."""
    t, v = rec[:, 0] - t_fired, rec[:, 1:4]
    at = (t > -0.4) & (t <= 0.4)
    wide = signal.sosfiltfilt(LOW_BAND, v, axis=0)
    band = signal.sosfiltfilt(WATCH_BAND, v, axis=0)
    seconds = [_rms(band[(t > a) & (t <= a + 1.0)]) for a in (0.0, 1.0, 2.0)]
    return {"t": round(t_fired, 3), **ctx, "band_rms_mm_s": _rms(band[at]),
            "band_peak_hz": _peak_hz(v[at], 20.0, 80.0), "low_rms_mm_s": _rms(wide[at]),
            "peak_hz": _peak_hz(v[at]), "band_rms_after_mm_s": seconds,
            "contact_share_after": round(float(rec[t > 0, 4].mean()), 2)}


def soak(minutes: float, before: int = 2000, after: int = 3000) -> dict:
    """``vdc-lab soak`` (seed 0) with the watch observing; one summary per firing (module docstring)."""
    from app import soak as soak_module

    n = before + after
    ring = np.zeros((n, 5))  # t, v (3), in contact
    state = {"k": 0, "pending": [], "loop": None}
    firings = []

    def record(guard, meas, fired):
        k = state["k"] % n
        ring[k, 0], ring[k, 1:4], ring[k, 4] = meas.t, meas.tool_velocity[:3], meas.in_contact
        state["k"] += 1
        if fired:
            sim = state["loop"].sim
            a = sim.admittance
            ctx = {"scenario": sim.scenario, "force_source": sim.force_source,
                   "contact": bool(meas.in_contact), "driven_n": round(float(guard.watch.input_rms), 2),
                   "M_d": [round(float(x), 2) for x in a.M_d], "D_d": [round(float(x), 1) for x in a.D_d],
                   "K_d": [float(x) for x in a.K_d]}
            state["pending"].append((state["k"] + after, float(meas.t), ctx))
        for item in [p for p in state["pending"] if state["k"] >= p[0]]:
            state["pending"].remove(item)
            rec = ring[np.arange(state["k"] - n, state["k"]) % n]
            firings.append(firing_summary(item[1], item[2], rec))
            print(json.dumps(firings[-1]), flush=True)

    restore = _observing(record)
    init = soak_module.ControlLoop.__init__

    def keep(self, *a, **kw):
        init(self, *a, **kw)
        state["loop"] = self

    soak_module.ControlLoop.__init__ = keep
    try:
        report = soak_module.run_soak(minutes, seed=0)
    finally:
        restore()
        soak_module.ControlLoop.__init__ = init
    return {"minutes": minutes, "seed": 0, "faults": report.faults, "firings": firings}


def preset_run(name: str = "Section 5.3", stiffness: float = 5000.0, seed: int = 1,
               step_s: float = 0.25) -> dict:
    """A preset's z values in the sweep's scenario (``app.sweep.scenario``), the watch riding
    along: per ``step_s`` window the 20-80 Hz RMS per axis (zero-phase) and the watch's
    causal RMS at most [mm/s], the share of ticks in contact, the applied force at most [N]."""
    from app.dashboard.presets import load_presets
    from app.sweep.scenario import RunSpec, run_scenario
    from controller.oscillation import OscillationWatch

    p = next(x for x in load_presets() if x.name.startswith(name)).params
    watch, rows = OscillationWatch(), []

    def observe(sim, meas):
        fired = watch.update(meas.tool_velocity[:3], meas.human_wrench[:3])
        rows.append(np.r_[meas.tool_velocity[:3], watch.rms, meas.in_contact,
                          np.linalg.norm(meas.human_wrench[:3]), fired])

    run_scenario(RunSpec("z", float(p.D_d[2]), float(p.Lambda_b[2]), float(p.Lambda_a[2]),
                         stiffness, seed), observe=observe)
    d = np.array(rows)
    t = np.arange(len(d)) * 1e-3
    band = signal.sosfiltfilt(WATCH_BAND, d[:, :3], axis=0)
    windows = []
    for a in np.arange(0.0, t[-1], step_s):
        m = (t >= a) & (t < a + step_s)
        windows.append({"from_s": round(float(a), 2), "band_rms_mm_s": _rms(band[m]),
                        "watch_rms_max_mm_s": round(float(d[m, 3].max()) * 1e3, 1),
                        "contact_share": round(float(d[m, 4].mean()), 2),
                        "applied_force_max_n": round(float(d[m, 5].max()), 1)})
    return {"preset": name, "stiffness": stiffness, "seed": seed,
            "watch_fired_s": [round(float(x), 3) for x in t[d[:, 6] > 0]], "windows": windows}


def main(argv: list[str]) -> None:
    name = argv[0] if argv else ""
    if name == "soft_limit":
        result = {"command": "uv run python -m studies.watch_causes soft_limit",
                  "runs": [soft_limit(v, resolve_held=False) for v in SOFT_LIMIT_VARIANTS]
                  + [soft_limit("default")]}
    elif name == "soft_limit_inertia":  # which loop hunts: the inertia shaping's share
        result = {"command": "uv run python -m studies.watch_causes soft_limit_inertia",
                  "runs": [soft_limit("default", m_scale=s, resolve_held=False)
                           for s in INERTIA_SCALES]}
    elif name == "soak":
        minutes = float(argv[1]) if len(argv) > 1 else 10.0
        result = {"command": f"uv run python -m studies.watch_causes soak {minutes:g}", **soak(minutes)}
    elif name == "preset":
        result = {"command": "uv run python -m studies.watch_causes preset", **preset_run()}
    else:
        raise SystemExit("usage: python -m studies.watch_causes soft_limit|soft_limit_inertia|soak [MINUTES]|preset")
    with open(OUT.format(name), "w") as fh:
        json.dump(result, fh, indent=1)


if __name__ == "__main__":
    main(sys.argv[1:])
