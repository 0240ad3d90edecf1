"""The FRF's summary: every run analysed, ``summary.json`` and the Bode plots, from
runs just made or from the logs in a folder."""

from __future__ import annotations

import os

import numpy as np

from controller.errors import InvalidParameter
from controller.gains import VdcGains
from controller.robot import DEFAULT_ROBOT

from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING, FORCE_SOURCES

from ._analysis import analyse
from ._jobs import _jobs, refused_jobs
from ._protocol import CONDITIONS, FIT_BAND_HZ, HELD, PERIOD, TARGET_BAND_HZ, preload
from ._sets import ADMITTANCE_SETS, KNOWN_SETS


def summarise_logs(out: str, robot: str | None = None) -> dict:
    """Analyse every run log already in ``out/runs`` (one seed, period count and period) into ``out``.

    For a report assembled from runs made by several ``run`` calls (copied
    into one ``runs`` folder): nothing is simulated. ``robot``, if given,
    must be the arm the logs were run on (a log without one is the Gen3's).
    """
    folder = os.path.join(out, "runs")
    names = sorted(f for f in os.listdir(folder) if f.endswith(".npz")) if os.path.isdir(folder) else []
    if not names:
        raise InvalidParameter(f"no run logs in {folder!r}; run 'vdc-lab experiment frf' first")
    jobs, results, meta, renderings = [], [], set(), set()
    for name in names:
        s, c, src = name[:-4].rsplit("_", 2)
        with np.load(os.path.join(folder, name)) as data:
            results.append({k: data[k] for k in data.files})
        meta.add((int(results[-1]["seed"]), int(results[-1]["periods"]),
                  float(results[-1].get("period", PERIOD))))
        renderings.add((str(results[-1].get("rendering", DEFAULT_RENDERING)),
                        str(results[-1].get("controller", DEFAULT_CONTROLLER)),
                        str(results[-1].get("robot", DEFAULT_ROBOT))))
        jobs.append((s, c, src))
    if len(meta) != 1 or len(renderings) != 1:
        raise InvalidParameter(f"the logs in {folder!r} mix seeds/periods/renderings/controllers/"
                               f"robots: "
                               f"{sorted(meta)}, {sorted(renderings)}")
    (seed, periods, period), = meta
    order = {j: i for i, j in enumerate(_jobs(KNOWN_SETS, CONDITIONS + (HELD,), FORCE_SOURCES))}
    ranked = sorted(zip(jobs, results), key=lambda jr: order[jr[0]])
    name, controller, logged_robot = renderings.pop()
    if robot is not None and robot != logged_robot:
        raise InvalidParameter(f"the logs in {folder!r} were run on the {logged_robot}, not the "
                               f"{robot}: pass --robot {logged_robot}")
    _, refused = refused_jobs(list(_jobs(ADMITTANCE_SETS, CONDITIONS + (HELD,), FORCE_SOURCES)), name,
                             logged_robot)
    return summarise(out, [j for j, _ in ranked], [r for _, r in ranked], seed, periods, name,
                     refused, controller, logged_robot, period)


def virtual_lead(rendering_name, source: str) -> float | None:
    """The lead [s] ``rendering_name`` (a name or a ``Rendering``) tracks its
    virtual model with, fed by ``source`` (as ``Simulation`` sets it), or None
    for a rendering without one."""
    from app.rendering import rendering

    r = rendering(rendering_name)
    if not r.lead_force_delay:
        return None
    return r.force_delay(source, r.observer_gain, r.wrench_cutoff(VdcGains(), source)) if source != "truth" else 0.0


def summarise(out: str, jobs, results, seed: int, periods: int, rendering: str = DEFAULT_RENDERING,
              refused: dict | None = None, controller: str = DEFAULT_CONTROLLER,
              robot: str = DEFAULT_ROBOT, period: float = PERIOD) -> dict:
    """Analyse, write ``summary.json`` and the Bode plots of the given runs
    (of multisine period ``period`` [s])."""
    from ..arm import arm_summary
    from ..common import savefig, write_summary
    from ..frf_plots import plot_bode

    dt = 1e-3
    sets = list(dict.fromkeys(s for s, _, _ in jobs))
    summary = {"experiment": "frf", **arm_summary(robot, "frf"), "rendering": rendering, "controller": controller, "seed": seed, "periods": periods, "period_s": period,
               "target_band_hz": list(TARGET_BAND_HZ), "fit_band_hz": list(FIT_BAND_HZ),
               "sets": {s: {"note": KNOWN_SETS[s].note,
                            "force_rms": list(KNOWN_SETS[s].force_rms),
                            "preload_in_contact": preload(KNOWN_SETS[s])} for s in sets},
               "runs": {}, "refused": dict(refused or {})}
    for (s, c, src), logs in zip(jobs, results):
        summary["runs"].setdefault(s, {}).setdefault(c, {})[src] = analyse(
            logs, KNOWN_SETS[s], dt, c, src, virtual_lead(rendering, src), period)
    write_summary(out, summary)
    for s, conditions in summary["runs"].items():
        for c, runs in conditions.items():
            if c == HELD:
                continue
            savefig(plot_bode(KNOWN_SETS[s], c, runs), out, f"frf_{s}_{c}.png")
    return summary
