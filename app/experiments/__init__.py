"""Experiments reproducing the paper's Tables 2-3 and Figures 4-11 in simulation,
plus the admittance's frequency response and a long contact run."""

from __future__ import annotations

import logging
import os

from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING
from controller.robot import DEFAULT_ROBOT

log = logging.getLogger(__name__)

EXPERIMENTS = ("estimation", "drag", "contact", "frf", "estimation6")
LONG_CONTACT_S = 60.0  # the long contact run of ``experiment all`` (12 contacts)


def run_experiment(name: str, out: str, seed: int = 0, time_scale: float = 1.0,
                   duration: float | None = None, periods: int | None = None,
                   from_logs: bool = False, rendering: str = DEFAULT_RENDERING,
                   controller: str = DEFAULT_CONTROLLER, robot: str = DEFAULT_ROBOT,
                   frf_runs: dict | None = None, frf_period: float | None = None) -> dict:
    """Run one experiment (or ``all``) and write its outputs into ``out``.

    ``robot`` (``controller.robot.ROBOTS``) is the arm: every experiment runs
    on any (``app.experiments.arm``: each arm runs the observer model
    identified on it; another arm than the Gen3 has no envelope check; the
    summaries say so).
    ``frf_runs`` (``frf.run``'s ``sets``, ``conditions`` and ``sources``, each
    a list of names; absent: all) and ``frf_period`` (``frf.run``'s ``period``
    [s]; None: ``frf.PERIOD``) apply to ``frf``.

    ``duration`` [s] applies to ``contact``, ``periods`` and ``from_logs``
    (analyse ``out/runs`` only) to ``frf``, ``rendering`` (``app.rendering``)
    to ``contact`` and ``frf``, ``controller`` (``app.controllers``; the
    summaries record it) to ``drag``, ``contact`` and ``frf``; ``report`` only rebuilds ``report.md`` from
    the summaries already in ``out``; ``all`` runs every experiment with its
    defaults, then the contact run for ``LONG_CONTACT_S`` into
    ``out/contact_long``, then ``frf`` and ``contact`` in the compensated
    rendering into ``out/frf_compensated`` and ``out/contact_compensated``,
    then ``report.md``.
    """
    from . import contact, drag, estimation, estimation6, frf
    from .arm import check_experiment_robot, observer_model_for
    from .report import rebuild_report, write_report

    check_experiment_robot(name, robot)
    if name == "frf" and from_logs:
        return frf.summarise_logs(out, robot)
    if name == "report":
        path = rebuild_report(out, robot)
        print(f"report written to {path}")
        return {}
    common = dict(seed=seed, observer_model=observer_model_for(robot), robot=robot)
    on_arm = dict(common, controller=controller)
    runners = {
        "estimation": lambda o, **kw: estimation.run(o, time_scale=time_scale, **common),
        "drag": lambda o, **kw: drag.run(o, time_scale=time_scale, **on_arm),
        "contact": lambda o, duration=None, rendering=rendering: contact.run(
            o, time_scale=time_scale, duration=duration, rendering=rendering, **on_arm),
        "frf": lambda o, rendering=rendering, **kw: frf.run(
            o, periods=periods or frf.DEFAULT_PERIODS, rendering=rendering, **(frf_runs or {}),
            period=frf.PERIOD if frf_period is None else frf_period, **on_arm),
        "estimation6": lambda o, **kw: estimation6.run(o, time_scale=time_scale, **common),
    }
    if name != "all":
        return runners[name](out, duration=duration)
    summaries = {exp: runners[exp](os.path.join(out, exp)) for exp in EXPERIMENTS}
    summaries["contact_long"] = runners["contact"](os.path.join(out, "contact_long"),
                                                   duration=LONG_CONTACT_S * time_scale)
    for exp in ("frf", "contact"):
        summaries[f"{exp}_compensated"] = runners[exp](os.path.join(out, f"{exp}_compensated"),
                                                       rendering="compensated")
    path = write_report(out, summaries)
    log.info("report: %s", path)
    print(f"report written to {path}")
    return summaries
