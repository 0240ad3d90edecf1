"""Experiments reproducing the paper's Tables 2-3 and Figures 4-11 in simulation."""

from __future__ import annotations

import logging
import os

log = logging.getLogger(__name__)

EXPERIMENTS = ("estimation", "drag", "contact", "estimation6")


def run_experiment(name: str, out: str, seed: int = 0, time_scale: float = 1.0) -> dict:
    """Run one experiment (or ``all``) and write its outputs into ``out``."""
    from . import contact, drag, estimation, estimation6
    from .report import write_report
    from app.tools.identify import load_observer_model

    modules = {"estimation": estimation, "drag": drag, "contact": contact,
               "estimation6": estimation6}
    observer_model = load_observer_model()
    if name != "all":
        return modules[name].run(out, seed=seed, time_scale=time_scale, observer_model=observer_model)
    summaries = {}
    for exp in EXPERIMENTS:
        summaries[exp] = modules[exp].run(os.path.join(out, exp), seed=seed,
                                          time_scale=time_scale, observer_model=observer_model)
    path = write_report(out, summaries)
    log.info("report: %s", path)
    print(f"report written to {path}")
    return summaries
