"""Runs many independent closed-loop runs as Ray tasks, resumably.

* ``start_ray``: by default a local Ray on this machine with one worker per
  core (``num_cpus``); ``address`` joins an existing cluster instead (its
  nodes need this package installed, as with any Ray job). No dashboard, no
  worker logs on the driver.
* ``run_tasks``: submits one task per item not yet done, shows a tqdm bar
  over ``ray.wait``, and appends each finished result as one JSON line to a
  results file as soon as it arrives. An interrupted sweep started again
  with the same file skips what is there (a half-written last line is
  dropped and its run repeated). Results come back in the items' order, so
  the same items give the same output however the tasks were scheduled.
  With a ``fingerprint`` (``fingerprint.code_fingerprint``) the file's first
  line holds it, and a file made by other code is refused (``StaleResults``).
* ``Throughput``: what a batch cost, from each task's own compute time
  (``time.perf_counter`` inside the task) against the batch's wall time.

Numba kernels compile once per process; with ``cache=True`` the compiled
code is stored in ``__pycache__`` and a new worker loads it (about 1 s)
instead of compiling. ``warm_up`` runs one short simulation on every worker
before a measurement, so that the figures are of the steady state.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from controller.errors import StaleResults

# Under ``uv run`` Ray (>= 2.43) would otherwise package the working tree
# and build a fresh virtual environment for its workers (slow, and without
# the numba cache); the workers here use this very environment.
os.environ.setdefault("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")

log = logging.getLogger(__name__)
#: Tries at starting a local Ray: it waits 30 s for its raylet, which a
#: machine loaded by other work can exceed.
STARTUP_ATTEMPTS = 3


def start_ray(address: str | None = None, num_cpus: int | None = None) -> int:
    """Connect to Ray (reusing a running session); returns the CPUs it offers."""
    import ray

    kwargs = dict(include_dashboard=False, log_to_driver=False,
                  logging_level=logging.WARNING, configure_logging=False)
    # address "local" starts a new local Ray even where /tmp/ray/ray_current_cluster names
    # a cluster another run left behind (plain ray.init() would try to join it).
    kwargs.update({"address": address} if address else
                  {"address": "local", "num_cpus": num_cpus or os.cpu_count()})
    for attempt in range(STARTUP_ATTEMPTS):
        if ray.is_initialized():
            break
        try:
            ray.init(**kwargs)
        except Exception as exc:  # Ray raises a bare Exception when its raylet starts too slowly
            if "timed out during startup" not in str(exc) or attempt + 1 == STARTUP_ATTEMPTS:
                raise
            log.warning("Ray did not start in time (a loaded machine?); trying again")
            ray.shutdown()
    return _ray_cpus()


def stop_ray() -> None:
    import ray

    if ray.is_initialized():
        ray.shutdown()


def read_results(path: str | os.PathLike) -> dict[str, dict]:
    """The results already in a JSON-lines file, by ``key`` (a torn last line is ignored)."""
    out: dict[str, dict] = {}
    p = Path(path)
    if not p.exists():
        return out
    for line in p.read_text().splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            log.warning("%s: dropping an incomplete line (interrupted write)", p)
            continue
        if "key" in rec:  # not the header
            out[rec["key"]] = rec
    return out


def header_fingerprint(path: Path) -> str | None:
    """The fingerprint in a results file's header line (None: no header)."""
    with open(path) as fh:
        first = fh.readline()
    try:
        return json.loads(first).get("fingerprint")
    except (json.JSONDecodeError, AttributeError):
        return None


def _check_resumable(path: Path, done: dict, fingerprint: str | None) -> None:
    """Refuse to add to results that other code made (before anything is written)."""
    if fingerprint is None or not done:
        return
    found = header_fingerprint(path)
    if found != fingerprint:
        raise StaleResults(
            f"{path} holds {len(done)} run(s) made by other code or data (fingerprint "
            f"{found or 'none: an older file'}, this code {fingerprint}); move it away or "
            "choose another --out to run the sweep afresh")


def run_tasks(task: Callable[[dict], dict], items: Sequence[dict], keys: Sequence[str],
              results_path: str | os.PathLike, desc: str = "runs",
              progress: bool = True, limit: int | None = None,
              fingerprint: str | None = None, local_workers: int | None = None,
              ) -> tuple[list[dict | None], Throughput | None]:
    """Run ``task(item)`` as Ray tasks for every item whose key is not in ``results_path``.

    Args:
        task: a module-level function returning a JSON-ready dict.
        items: the tasks' arguments (JSON-ready dicts).
        keys: one unique string per item (what resume matches on).
        results_path: JSON-lines file the results are appended to.
        limit: stop after this many new results (as an interruption would).
        fingerprint: what the results depend on; written as the file's header,
            and a file with another one raises ``StaleResults`` (None: no check).
        local_workers: None: on Ray; else not on Ray (where it cannot start,
            ``start_ray_or_none``) but in a pool of this many local processes
            (1: this process, one task after the other).

    Returns:
        The results of all items in ``items`` order (``None`` where not done),
        and the ``Throughput`` of the runs made by this call (None if none).
    """
    done = read_results(results_path)
    path = Path(results_path)
    _check_resumable(path, done, fingerprint)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fingerprint is not None and not done:
        path.write_text(json.dumps({"fingerprint": fingerprint}) + "\n")
    if path.exists() and path.stat().st_size and not path.read_bytes().endswith(b"\n"):
        with open(path, "a") as fh:  # end a torn last line, so the next record starts clean
            fh.write("\n")
    todo = [(k, it) for k, it in zip(keys, items) if k not in done]
    if done:
        log.info("%s: %d of %d already done, resuming", results_path, len(items) - len(todo),
                 len(items))
    finished = 0
    new: list[dict] = []
    start = time.perf_counter()
    run = todo if limit is None or limit > 0 else []
    completions = _on_ray(task, run) if local_workers is None else _in_pool(task, run, local_workers)
    with open(results_path, "a") as fh, tqdm(total=len(items), initial=len(items) - len(todo),
                                              desc=desc, unit="run", disable=not progress) as bar:
        for key, result in completions:
            rec = dict(result, key=key)
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            done[key] = rec
            new.append(rec)
            finished += 1
            bar.update(1)
            if limit is not None and finished >= limit:
                break
    completions.close()  # on Ray: cancels what is still pending
    wall = time.perf_counter() - start
    workers = _ray_cpus() if local_workers is None else local_workers
    stats = throughput_of(new, workers, wall) if new else None
    return [done.get(k) for k in keys], stats


def _ray_cpus() -> int:
    import ray

    return int(ray.cluster_resources().get("CPU", 1))


def _on_ray(task, todo):
    """(key, result) of each task as Ray finishes it; closing the generator cancels the rest."""
    import ray

    remote = ray.remote(num_cpus=1)(task)
    pending = {remote.remote(it): k for k, it in todo}
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                yield pending.pop(ref), ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def _in_pool(task, todo, workers: int):
    """(key, result) of each task as a pool of ``workers`` local processes finishes it
    (1: run here, one after the other); closing the generator cancels the rest."""
    if workers <= 1:
        for key, item in todo:
            yield key, task(item)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(task, item): key for key, item in todo}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            for future in futures:
                future.cancel()


#: Set when a local Ray did not start in this process: a failed start leaves
#: its GCS, dashboard and monitors running, so it is not tried again here.
_LOCAL_RAY_FAILED: list[str] = []


def start_ray_or_none(address: str | None = None, num_cpus: int | None = None) -> int | None:
    """``start_ray``, or None (logged) where a local Ray keeps timing out at its start
    on a loaded machine: the caller then runs its tasks in a local process pool
    (``run_tasks(local_workers=...)``). A cluster (``address``) that cannot be
    joined still raises."""
    if not address and _LOCAL_RAY_FAILED:
        return None
    try:
        return start_ray(address, num_cpus)
    except Exception as exc:  # Ray raises a bare Exception when its raylet starts too slowly
        if address or "timed out during startup" not in str(exc):
            raise
        _LOCAL_RAY_FAILED.append(str(exc))
        log.warning("a local Ray did not start in %d tries (a loaded machine?): running the "
                    "tasks in a local process pool instead", STARTUP_ATTEMPTS)
        return None


def _warm_up_task(_: int) -> int:
    from .scenario import RunSpec, run_scenario

    run_scenario(RunSpec("z", 200.0, 0.2, 6.0, 0.0, 0, time_scale=0.05))
    return os.getpid()


def warm_up(workers: int) -> list[int]:
    """One short simulation on each of ``workers`` workers (numba cache, imports).

    The tasks run at once, so each occupies its own worker; returns their pids.
    """
    import ray

    remote = ray.remote(num_cpus=1)(_warm_up_task)
    return ray.get([remote.remote(i) for i in range(workers)])


@dataclass(frozen=True)
class Throughput:
    """What a batch of runs cost.

    Attributes:
        workers: Ray workers (CPUs) used.
        runs: tasks in the batch.
        simulated_s: closed-loop time simulated by all of them [s].
        wall_s: wall time of the batch at the driver [s].
        compute_s: sum of the tasks' own compute times [s].
    """

    workers: int
    runs: int
    simulated_s: float
    wall_s: float
    compute_s: float

    @property
    def sim_per_wall(self) -> float:
        """Simulated seconds per wall second [-]."""
        return self.simulated_s / self.wall_s

    @property
    def overhead(self) -> float:
        """Share of the workers' wall time not spent inside a task's run [-]:
        ``1 - compute / (workers * wall)`` (scheduling, transfer, result
        handling, and idle workers at the batch's tail)."""
        return 1.0 - self.compute_s / (self.workers * self.wall_s)

    def to_dict(self) -> dict:
        return {"workers": self.workers, "runs": self.runs, "simulated_s": self.simulated_s,
                "wall_s": self.wall_s, "compute_s": self.compute_s,
                "sim_per_wall": self.sim_per_wall, "overhead": self.overhead}

    def line(self) -> str:
        return (f"{self.workers} worker(s): {self.runs} runs, {self.simulated_s:.1f} s simulated "
                f"in {self.wall_s:.1f} s wall = {self.sim_per_wall:.2f} simulated s per wall s; "
                f"Ray overhead {100 * self.overhead:.1f} % of the workers' time")


def throughput_of(records: Sequence[dict], workers: int, wall_s: float) -> Throughput:
    """``Throughput`` of results carrying ``sim_seconds`` and ``compute_seconds``."""
    return Throughput(workers=workers, runs=len(records),
                      simulated_s=float(sum(r["sim_seconds"] for r in records)),
                      wall_s=float(wall_s),
                      compute_s=float(sum(r["compute_seconds"] for r in records)))


def timed_batch(task: Callable[[dict], dict], items: Sequence[dict], workers: int) -> Throughput:
    """Run ``items`` (not saved) on the current Ray session; their ``Throughput``."""
    import ray

    remote = ray.remote(num_cpus=1)(task)
    start = time.perf_counter()
    records = ray.get([remote.remote(it) for it in items])
    return throughput_of(records, workers, time.perf_counter() - start)
