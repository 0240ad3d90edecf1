"""Seed 1's two soak firings on the section 5.3 path: real ringing, or the watch's false alarm?

* ``seed1_38s``, ``seed1_207s``: the soak itself around each firing
  (``studies.stop_window.soak_window``: the soak as it runs, its watch observing only from
  the window's start, per 0.5 s the tool's 20-80 Hz band RMS against the watch's 10 mm/s, its
  peak frequency, the contact share and the Jacobian's smallest singular value);
* ``seed1_38s_V``, ``seed1_207s_V``: the same windows with one change ``V`` from their
  start (``studies.stop_window``'s variants: the damper's settings, the pseudo-inverse's
  damping, the joint speed limit, the gain probes);
* ``from_home_38s``, ``from_home_207s``: each firing's admittance (x, y and z as the soak
  had them just before the watch moved z) on the path from home for ``PATH_S``, with the
  firing's force source (and for the first, in contact, an obstacle ``OBSTACLE_BELOW_M``
  below the tool), the watch observing only; per second the band RMS, its peak
  frequency (Welch, 15-100 Hz) and the contact share.

Run: ``uv run vdc-lab study soak_path_firings --out static/report/watch/stop``
(``soak_path_firings.json``).
"""

from __future__ import annotations

import os

import numpy as np
from scipy import signal

from .stop_window import WINDOW_CHANGES, WINDOW_VARIANTS
from .watch_band import WATCH_BAND as _BAND

#: The firings' admittances (x, y, z M_d/D_d/K_d) and force sources, from the soak's report
#: and ``static/report/watch/watch_corner_soak_seed1.json``.
FIRINGS = {
    "from_home_38s": dict(x=(39.36, 414.3, 200.0), y=(47.97, 554.7, 200.0),
                          z=(33.35, 172.2, 200.0), source="observer", contact=True),
    "from_home_207s": dict(x=(16.86, 283.2, 0.0), y=(56.81, 375.9, 0.0), z=(96.79, 510.5, 0.0),
                           source="truth", contact=False),
}
#: Soak windows of seed 1 (from, to [s]) around its two firings.
WINDOWS = {"seed1_38s": (37.0, 40.0), "seed1_207s": (205.5, 208.5)}
#: Each soak window again with a change from its start (``studies.stop_window``'s
#: ``WINDOW_VARIANTS`` and ``WINDOW_CHANGES``): name -> (window, variant).
WINDOW_RUNS = {f"{w}_{v}": (w, v) for w in WINDOWS for v in (*WINDOW_VARIANTS, *WINDOW_CHANGES)}
STUDIES = {"seed1_38s": "the soak of seed 1 from 37 to 40 s",
           "seed1_207s": "the soak of seed 1 from 205.5 to 208.5 s",
           **{k: f"the admittance of seed 1's firing at {k[10:-1]} s on the path from home"
              for k in FIRINGS},
           **{k: f"the soak of seed 1 from {WINDOWS[w][0]:g} to {WINDOWS[w][1]:g} s, {v}"
              for k, (w, v) in WINDOW_RUNS.items()}}
PATH_S = 10
OBSTACLE_BELOW_M = 0.03


def path_from_home(name: str) -> dict:
    """One firing's admittance on the path from home (module docstring)."""
    from app.runtime import ControlLoop, LoopConfig
    from app.simulation import SimulationConfig
    from controller.admittance import AdmittanceParameters

    from .watch_patch import patch_watch

    c = FIRINGS[name]
    rows, fired = [], []
    restore = patch_watch(lambda g, m, f: (rows.append(np.r_[m.t, m.tool_velocity[:3], m.in_contact]),
                                           f and fired.append(float(m.t))), lambda: True)
    try:
        loop = ControlLoop(LoopConfig(simulation=SimulationConfig(force_source=c["source"])))
        loop.reset()
        loop.resume()
        loop.run_ticks(300)
        if c["contact"]:
            loop.set_obstacle(True, float(loop.snapshot().tool_position[2] - OBSTACLE_BELOW_M))
        t0 = loop.snapshot().t
        loop.set_scenario("trajectory")
        loop.set_admittance(AdmittanceParameters(*(np.array([c[a][i] for a in "xyz"]) for i in range(3))))
        loop.run_ticks(PATH_S * 1000)
        fault = loop.snapshot().fault
        loop.stop()
    finally:
        restore()
    d = np.array(rows)
    t = d[:, 0] - t0
    band = signal.sosfiltfilt(_BAND, d[:, 1:4], axis=0)
    per_s = []
    for a in range(PATH_S):
        s = (t > a) & (t <= a + 1)
        f, p = signal.welch(d[s, 1:4] - d[s, 1:4].mean(axis=0), fs=1000.0, nperseg=int(s.sum()), axis=0)
        per_s.append({"t": a, "band_rms_mm_s": round(float(np.sqrt(np.mean(np.sum(band[s] ** 2, axis=1)))) * 1e3, 1),
                      "peak_hz": round(float(f[np.argmax(p.sum(axis=1) * ((f > 15) & (f < 100)))]), 1),
                      "contact_share": round(float(d[s, 4].mean()), 2)})
    return {**c, "fault": fault, "watch_fired_s": [round(x - t0, 2) for x in fired], "per_s": per_s}


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .stop_window import soak_window
    from .study_runner import run_named_studies

    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study soak_path_firings --out {out}", "path_s": PATH_S}

    def run_one(name: str) -> dict:
        if name in WINDOW_RUNS:
            window, variant = WINDOW_RUNS[name]
            return soak_window(1, *WINDOWS[window], variant=variant)
        return soak_window(1, *WINDOWS[name]) if name in WINDOWS else path_from_home(name)

    return run_named_studies(out, only, tuple(STUDIES), run_one, "soak_path_firings.json", header)


__all__ = ["FIRINGS", "STUDIES", "WINDOWS", "WINDOW_RUNS", "path_from_home", "run_study"]
