"""``frf.run``: every run checked, simulated (or read back) and summarised."""

from __future__ import annotations

from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT

from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING, FORCE_SOURCES

from ._jobs import _check, _jobs, refused_jobs
from ._protocol import CONDITIONS, DEFAULT_PERIODS, HELD, PERIOD, check_period
from ._sets import ADMITTANCE_SETS, KNOWN_SETS
from ._summary import summarise
from ._workers import _cached_runs


def run(out: str, seed: int = 0, periods: int = DEFAULT_PERIODS, observer_model=None, sets=None,
        conditions=CONDITIONS + (HELD,), sources=FORCE_SOURCES, workers: int | None = None,
        reuse_logs: bool = False, rendering: str = DEFAULT_RENDERING,
        controller: str = DEFAULT_CONTROLLER, robot: str = DEFAULT_ROBOT,
        period: float = PERIOD) -> dict:
    """Every (set, condition, source) run, analysed, plotted, summarised in ``out``.

    The ``held`` condition runs only with the ``HELD_SOURCES``; ``rendering``
    is ``app.rendering``'s (``"paper"`` or ``"compensated"``), ``controller``
    the law (``app.controllers``), ``robot`` the arm (``app.experiments.arm``:
    each runs the observer model identified on it; another than the Gen3 has
    no envelope check; the summary says so).

    Each run's log goes to ``out/runs/<set>_<condition>_<source>.npz``
    (generated data, not in git).

    Args:
        periods: periods per run (the first is dropped); at least 3.
        period: the multisine's period T_p [s] (``check_period``): the lines
            are 1 / T_p .. 5 Hz every 1 / T_p, a run lasts ``periods * period``.
        sets, conditions, sources: subsets (default: all).
        workers: Ray workers (default: one per core; 1 runs in this process).
        reuse_logs: analyse the logs already in ``out/runs`` (same seed,
            periods and period) instead of simulating them again.
    """
    sets = list(ADMITTANCE_SETS) if sets is None else list(sets)
    _check("admittance set", sets, list(KNOWN_SETS))
    _check("condition", conditions, CONDITIONS + (HELD,))
    from app.rendering import rendering as check_rendering

    check_rendering(rendering)
    _check("force source", sources, FORCE_SOURCES)
    if not (isinstance(periods, int) and periods >= 3):
        raise InvalidParameter(f"periods must be an integer >= 3 (one is dropped), got {periods!r}")
    period = check_period(period)
    from controller.robot import load_robot

    load_robot(robot)
    jobs, refused = refused_jobs(list(_jobs(sets, conditions, sources)), rendering, robot)
    results = _cached_runs(out, jobs, seed, periods, observer_model, workers, reuse_logs, rendering,
                           controller, robot, period)
    return summarise(out, jobs, results, seed, periods, rendering, refused, controller, robot,
                     period)
