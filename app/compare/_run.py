"""``vdc-lab compare``: every protocol on every controller, on Ray, resumably.

Writes into ``out``:

* ``runs.jsonl``: one line per finished run (the resume file, with the code's
  fingerprint in its header: ``app.sweep.runner``);
* ``comparison.json`` and ``comparison.md``: the table (``_summary``, ``_table``)
  and the paper's claim measured (``_claim``);
* ``bode_<set>_<axis>.png`` and ``envelopes.png`` (``_plots``);
* ``runs/contact/...``: the contact runs' own outputs (logs: not for git).
"""

from __future__ import annotations

import json
import logging
import os

from controller.errors import InvalidParameter, VdcError
from controller.robot import DEFAULT_ROBOT, ROBOTS
from controller.validation import choice

from app.choices import CONTROLLER_NAMES

from ._grid import CompareGrid, grid_named, items
from ._tasks import compare_task

log = logging.getLogger(__name__)
# Ray nices its workers to 15 by default; on a shared machine that starves a
# compute-bound run (as app.experiments.frf found). Read when Ray starts.
os.environ.setdefault("RAY_worker_niceness", "0")


def buildable(controllers, robot: str = DEFAULT_ROBOT) -> tuple[list[str], dict[str, str]]:
    """The controllers a ``Simulation`` of arm ``robot`` can be built with here,
    and why the others cannot."""
    from app.simulation import Simulation, SimulationConfig

    from ._tasks import _observer_model

    ok, not_built = [], {}
    for c in controllers:
        try:
            Simulation(SimulationConfig(controller=c, torque_tare_s=0.0, robot=robot),
                       observer_model=_observer_model(robot))
        except VdcError as exc:
            not_built[c] = str(exc)
        else:
            ok.append(c)
    return ok, not_built


def _check_controllers(controllers) -> list[str]:
    controllers = list(controllers)
    bad = [c for c in controllers if c not in CONTROLLER_NAMES]
    if bad or not controllers or len(set(controllers)) != len(controllers):
        raise InvalidParameter(f"controllers must be distinct names of {', '.join(CONTROLLER_NAMES)}; "
                               f"got {controllers!r}")
    return controllers


def run_compare(out: str, controllers=CONTROLLER_NAMES, grid: str | CompareGrid = "docs",
                address: str | None = None, workers: int | None = None, progress: bool = True,
                limit: int | None = None, report_only: bool = False,
                command: str | None = None, ray: bool = True,
                robot: str = DEFAULT_ROBOT) -> dict:
    """Run (or resume) the comparison and write its outputs (module docstring).

    Args:
        controllers: the laws to compare; those that cannot be built on this
            code are left out and listed (``not_built``).
        grid: a name of ``GRIDS`` ("tiny", "docs", "full") or a ``CompareGrid``.
        address: a Ray cluster to join (None: a local Ray, ``workers`` CPUs;
            where a local Ray keeps timing out at its start, a local process pool).
        limit: stop after this many new runs (as an interruption would).
        report_only: write the outputs from the runs already in ``runs.jsonl``;
            run nothing (an interrupted comparison's partial table).
        ray: False: a local process pool of ``workers`` instead of Ray.
        robot: the arm (``controller.robot.ROBOTS``); every run is on it, and
            the fingerprint names it, so ``out`` holding another arm's runs is
            refused (``StaleResults``).

    Returns:
        The comparison document, with ``new_runs``: the runs this call made.
    """
    from app.sweep.fingerprint import code_fingerprint
    from app.sweep.runner import read_results, run_tasks, start_ray_or_none

    controllers = _check_controllers(controllers)
    robot = choice(robot, "robot", ROBOTS)
    name = grid if isinstance(grid, str) else "custom"
    grid = grid_named(grid) if isinstance(grid, str) else grid
    command = command or (f"vdc-lab compare --out {out} --grid {name} --controllers "
                          + ",".join(controllers)
                          + ("" if robot == DEFAULT_ROBOT else f" --robot {robot}"))
    os.makedirs(out, exist_ok=True)
    built, not_built = buildable(controllers, robot)
    for c, why in not_built.items():
        log.warning("compare: %s left out: %s", c, why)
    if not built:
        raise InvalidParameter(f"none of {controllers} can be built here: {not_built}")
    runs, keys = items(grid, built, os.path.abspath(out), robot)
    path = os.path.join(out, "runs.jsonl")
    if report_only:
        done = read_results(path)
        records, throughput, new = [done.get(k) for k in keys], None, 0
    else:
        on_ray = ray and start_ray_or_none(address, workers) is not None
        local = None if on_ray else (workers or os.cpu_count() or 1)
        before = len(read_results(path))
        records, throughput = run_tasks(compare_task, runs, keys, path, desc="compare",
                                        progress=progress, limit=limit,
                                        fingerprint=code_fingerprint(robot), local_workers=local)
        new = throughput.runs if throughput else 0
        log.info("compare: %d new runs (%d were done)", new, before)
    doc = write_outputs(out, grid, name, built, not_built, runs, records, command, throughput,
                        robot)
    doc["new_runs"] = new
    return doc


def write_outputs(out, grid, name, controllers, not_built, runs, records, command, throughput,
                  robot: str = DEFAULT_ROBOT) -> dict:
    """``comparison.json``, ``comparison.md`` and the figures of the runs in ``records``."""
    from ._plots import plot_bode_overlays, plot_envelopes
    from ._summary import frf_curves, summarise
    from ._markdown import comparison_markdown

    from app.sweep.runner import header_fingerprint

    doc = summarise(grid, name, controllers, not_built, runs, records, command, throughput)
    doc["robot"] = robot
    results = os.path.join(out, "runs.jsonl")
    # the code the runs came from (runs.jsonl's header; app.sweep.fingerprint)
    doc["fingerprint"] = header_fingerprint(results) if os.path.exists(results) else None
    figures = plot_bode_overlays(out, frf_curves(runs, records), controllers, doc["settings"])
    env = plot_envelopes(out, doc["protocols"]["envelope"], doc["settings"]["envelope"])
    doc["figures"] = figures + ([env] if env else [])
    with open(os.path.join(out, "comparison.json"), "w") as fh:
        json.dump(doc, fh, indent=1)
    with open(os.path.join(out, "comparison.md"), "w") as fh:
        fh.write(comparison_markdown(doc, doc["figures"]))
    return doc
