"""The soak's firings at z M_d/D_d ~0.19 s run again with z's (or y's) M_d/D_d capped.

``vdc-lab study watch_factors``'s machinery (``studies.watch_factors.probe_soak``:
the soak as recorded, a copy of the loop every 0.5 s, each firing run again
from the last quiet copy at least 1 s before, the watch observing only), with
its variants replaced by ``VARIANTS``: as recorded, and with z's ``M_d / D_d``
capped at 0.175 or 0.15 s, or y's at 0.1 s (``D_d`` and ``K_d`` kept), at the
copy and at every later admittance the user sets.

``joint6_rest``: the soak's other firings came at joint 6's soft stop with no
hand on the arm. A ``ControlLoop`` with Table 1's D_d and M_d/D_d ``REST_LAMBDA_B``
on every axis is pulled by the full drag force up and forward from home
(``JOINT_6_PULL``, the direction that turns joint 6 toward its lower stop with
the orientation held) for 4 s, released there, and left 4 s in free drag; the
watch observes; the band RMS per second after the release and joint 6's
distance from its stop.

Run: ``uv run vdc-lab study watch_corner_soak --out static/report/watch --seed S``
(``watch_corner_soak_seedS.json``).
"""

from __future__ import annotations

import collections
import os

import numpy as np

STUDIES = {"soak": "the soak's first firings, run again with z's or y's M_d/D_d capped",
           "joint6_rest": "pulled into joint 6's soft stop, released, left at rest"}
#: Up and forward from home [m] (tests/test_joint_limits.py pulls the same way).
JOINT_6_PULL = (0.1, 0.0, 0.3)
#: M_d/D_d [s] of the ``joint6_rest`` runs, on every axis.
REST_LAMBDA_B = (0.1, 0.148, 0.19)
MAX_FIRINGS = 2
#: (name, axis index, cap on M_d/D_d [s]); None: as recorded.
CAPS = (("as_recorded", None, None), ("z_cap_0.175", 2, 0.175), ("z_cap_0.15", 2, 0.15),
        ("y_cap_0.1", 1, 0.1))


def _capped(axis: int, cap: float):
    def change(p):
        M, D = np.array(p.M_d, dtype=float), np.array(p.D_d, dtype=float)
        M[axis] = min(M[axis], cap * D[axis])
        return p.replace(M_d=M)
    return change


def variants():
    from .watch_factors import _admittance_variant

    return collections.OrderedDict(
        (name, None if axis is None else _admittance_variant(_capped(axis, cap)))
        for name, axis, cap in CAPS)


def joint6_rest(lambda_b: float) -> dict:
    """One ``joint6_rest`` run (module docstring)."""
    from scipy import signal

    from app.runtime import ControlLoop
    from app.simulation import table1_admittance

    from .watch_band import WATCH_BAND
    from .watch_patch import patch_watch

    rows, fired = [], []
    restore = patch_watch(lambda g, m, f: (rows.append(np.r_[m.t, m.tool_velocity[:3], m.q[5]]),
                                           f and fired.append(float(m.t))), lambda: True)
    try:
        loop = ControlLoop()
        loop.reset()
        loop.resume()
        t1 = table1_admittance()
        loop.set_admittance(t1.replace(M_d=np.asarray(t1.D_d, dtype=float) * lambda_b))
        loop.run_ticks(300)
        loop.set_drag_target(loop.snapshot().tool_position + np.asarray(JOINT_6_PULL))
        loop.run_ticks(4000)
        released = float(loop.snapshot().t)
        loop.set_drag_target(None)
        loop.run_ticks(4000)
        fault, stop = loop.snapshot().fault, float(loop.sim.controller._lim_stops[0, 5])
        loop.stop()
    finally:
        restore()
    d = np.array(rows)
    t = d[:, 0]
    band = np.linalg.norm(signal.sosfiltfilt(WATCH_BAND, d[:, 1:4], axis=0), axis=1)
    per_s = [round(float(np.sqrt(np.mean(band[(t > released + a) & (t <= released + a + 1)] ** 2)))
                   * 1e3, 1) for a in range(4)]
    at_release = d[np.searchsorted(t, released), 4] - stop
    return {"lambda_b": lambda_b, "band_rms_per_s_after_release_mm_s": per_s,
            "watch_fired_after_release_s": [round(x - released, 2) for x in fired if x > released],
            "joint6_from_stop_at_release_rad": round(float(at_release), 4),
            "joint6_from_stop_end_rad": round(float(d[-1, 4] - stop), 4), "fault": fault}


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from . import watch_factors
    from .study_runner import run_named_studies

    seed = 0 if seed is None else int(seed)
    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study watch_corner_soak --out {out} --seed {seed}",
              "seed": seed, "max_firings": MAX_FIRINGS, "variants": [c[0] for c in CAPS]}

    def run_one(name: str):
        if name == "joint6_rest":
            return [joint6_rest(lb) for lb in REST_LAMBDA_B]
        saved = watch_factors.VARIANTS
        watch_factors.VARIANTS = variants()
        try:
            return watch_factors.probe_soak(seed, max_firings=MAX_FIRINGS)
        finally:
            watch_factors.VARIANTS = saved

    return run_named_studies(out, only, tuple(STUDIES), run_one,
                             f"watch_corner_soak_seed{seed}.json", header)


__all__ = ["CAPS", "JOINT_6_PULL", "MAX_FIRINGS", "REST_LAMBDA_B", "STUDIES", "joint6_rest",
           "run_study", "variants"]
