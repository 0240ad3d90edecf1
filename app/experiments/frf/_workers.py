"""The FRF's runs simulated: in this process or on Ray workers, each log saved as it
ends, and the logs already made reused."""

from __future__ import annotations

import logging
import os

import numpy as np

from controller.robot import DEFAULT_ROBOT

from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING

from ._protocol import PERIOD, run_condition

#: The experiment's logger (``app.experiments.frf``).
log = logging.getLogger("app.experiments.frf")


def _cached_runs(out, jobs, seed, periods, observer_model, workers, reuse_logs, rendering,
                 controller=DEFAULT_CONTROLLER, robot=DEFAULT_ROBOT, period=PERIOD):
    """The runs' logs, from ``out/runs`` where allowed, else simulated and saved as each ends."""
    folder = os.path.join(out, "runs")
    os.makedirs(folder, exist_ok=True)
    paths = [os.path.join(folder, f"{s}_{c}_{src}.npz") for s, c, src in jobs]
    results: list = [None] * len(jobs)
    if reuse_logs:
        for i, path in enumerate(paths):
            if os.path.exists(path):
                with np.load(path) as data:
                    same = (int(data["seed"]) == seed and int(data["periods"]) == periods
                            and str(data["rendering"]) == rendering if "rendering" in data.files
                            else False) and str(data["controller"] if "controller" in data.files
                                                else DEFAULT_CONTROLLER) == controller
                    same = same and str(data["robot"] if "robot" in data.files
                                        else DEFAULT_ROBOT) == robot
                    same = same and float(data["period"] if "period" in data.files
                                          else PERIOD) == period
                    if same:
                        results[i] = {k: data[k] for k in data.files}
    todo = [i for i, r in enumerate(results) if r is None]

    def done(k: int, logs: dict) -> None:
        i = todo[k]
        np.savez_compressed(paths[i], seed=seed, periods=periods, period=period,
                            rendering=rendering, controller=controller, robot=robot, **logs)
        results[i] = logs

    _run_jobs([jobs[i] for i in todo], seed, periods, observer_model, workers, done, rendering,
              controller, robot, period)
    return results


def _run_jobs(jobs, seed, periods, observer_model, workers, done, rendering=DEFAULT_RENDERING,
              controller=DEFAULT_CONTROLLER, robot=DEFAULT_ROBOT, period=PERIOD) -> None:
    """Run every job, calling ``done(index, logs)`` as each finishes."""
    if not jobs:
        return
    if workers is None:
        workers = os.cpu_count() or 1
    if workers <= 1 or len(jobs) <= 1:
        if observer_model is None:
            from ..arm import observer_model_for

            observer_model = observer_model_for(robot)
        for k, (s, c, src) in enumerate(jobs):
            done(k, run_condition(s, c, src, seed, periods, observer_model, rendering,
                                  controller=controller, robot=robot, period=period))
        return
    # Under ``uv run`` Ray would otherwise package the tree and build a fresh
    # environment for its workers (slow enough to time out on a loaded
    # machine); Ray reads this when it is imported.  Its workers are niced to
    # 15 by default, which on a shared machine starves a compute-bound run.
    os.environ.setdefault("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")
    os.environ.setdefault("RAY_worker_niceness", "0")
    import ray

    started = not ray.is_initialized()
    if started and not _start_ray(ray, workers):
        log.warning("frf: Ray did not start; running the %d runs in this process", len(jobs))
        _run_jobs(jobs, seed, periods, observer_model, 1, done, rendering, controller, robot,
                  period)
        return
    try:
        remote = ray.remote(num_cpus=1)(run_condition)
        pending = {remote.remote(s, c, src, seed, periods, None, rendering, None, controller,
                                 robot, period): k
                   for k, (s, c, src) in enumerate(jobs)}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            k = pending.pop(ready[0])
            done(k, ray.get(ready[0]))
            log.info("frf: %s finished (%d to go)", "/".join(jobs[k]), len(pending))
    finally:
        if started:
            ray.shutdown()


def _start_ray(ray, workers: int, attempts: int = 3) -> bool:
    """A local Ray with ``workers`` CPUs; False if its raylet keeps timing out (a loaded machine)."""
    for _ in range(attempts):
        try:
            # address="local": a cluster of its own, never another process's
            # (Ray otherwise joins the one /tmp/ray/ray_current_cluster names).
            ray.init(address="local", num_cpus=workers, include_dashboard=False,
                     log_to_driver=False,
                     logging_level=logging.WARNING, configure_logging=False)
            return True
        except Exception as exc:  # Ray raises a bare Exception when its raylet starts too slowly
            if "timed out during startup" not in str(exc):
                raise
            log.warning("frf: Ray did not start in time; trying again")
            ray.shutdown()
    return False
