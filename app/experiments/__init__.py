"""Experiments reproducing the paper's Tables 2-3 and Figures 4-11 in simulation,
plus the admittance's frequency response and a long contact run."""

from __future__ import annotations

import logging
import os

from app.choices import (DEFAULT_CONTROLLER, DEFAULT_OBSERVER_RECIPE, DEFAULT_RENDERING,
                         OBSERVER_RECIPES)
from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT
from controller.validation import choice

log = logging.getLogger(__name__)

EXPERIMENTS = ("estimation", "drag", "contact", "frf", "estimation6")
#: The experiments that run one observer recipe of the user's choice
#: (``run_experiment``'s ``observer_recipe``); ``estimation6`` runs every
#: recipe, the others the default.
RECIPE_EXPERIMENTS = ("estimation", "drag", "contact")
LONG_CONTACT_S = 60.0  # the long contact run of ``experiment all`` (12 contacts)


def run_experiment(name: str, out: str, seed: int = 0, time_scale: float = 1.0,
                   duration: float | None = None, periods: int | None = None,
                   from_logs: bool = False, rendering: str = DEFAULT_RENDERING,
                   controller: str = DEFAULT_CONTROLLER, robot: str = DEFAULT_ROBOT,
                   frf_runs: dict | None = None, frf_period: float | None = None,
                   observer_recipe: str = DEFAULT_OBSERVER_RECIPE) -> dict:
    """Run one experiment (or ``all``) and write its outputs into ``out``.

    ``robot`` (``controller.robot.ROBOTS``) is the arm: every experiment runs
    on any (``app.experiments.arm``: each arm runs the observer model
    identified on it; another arm than the Gen3 has no envelope check; the
    summaries say so).
    ``frf_runs`` (``frf.run``'s ``sets``, ``conditions`` and ``sources``, each
    a list of names; absent: all) and ``frf_period`` (``frf.run``'s ``period``
    [s]; None: ``frf.PERIOD``) apply to ``frf``. ``observer_recipe``
    (``app.choices.OBSERVER_RECIPES``; the summaries record it) applies to
    ``RECIPE_EXPERIMENTS``: another than the default for any other is
    ``InvalidParameter``.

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
    choice(observer_recipe, "observer recipe", OBSERVER_RECIPES)
    if observer_recipe != DEFAULT_OBSERVER_RECIPE and name not in RECIPE_EXPERIMENTS:
        raise InvalidParameter(
            f"observer recipe {observer_recipe!r} applies to experiments "
            f"{', '.join(RECIPE_EXPERIMENTS)} only, not {name!r} (estimation6 runs every "
            f"recipe; the others run the default, {DEFAULT_OBSERVER_RECIPE!r})")
    if name == "frf" and from_logs:
        return frf.summarise_logs(out, robot)
    if name == "report":
        path = rebuild_report(out, robot)
        print(f"report written to {path}")
        return {}
    common = dict(seed=seed, observer_model=observer_model_for(robot), robot=robot)
    on_arm = dict(common, controller=controller)
    chosen = dict(observer_model=observer_model_for(robot, observer_recipe),
                  observer_recipe=observer_recipe)
    runners = {
        "estimation": lambda o, **kw: estimation.run(o, time_scale=time_scale,
                                                     **dict(common, **chosen)),
        "drag": lambda o, **kw: drag.run(o, time_scale=time_scale, **dict(on_arm, **chosen)),
        "contact": lambda o, duration=None, rendering=rendering: contact.run(
            o, time_scale=time_scale, duration=duration, rendering=rendering,
            **dict(on_arm, **chosen)),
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
