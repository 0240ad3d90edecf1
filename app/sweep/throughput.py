"""``vdc-lab sweep throughput``: closed-loop simulated seconds per wall second on Ray.

For each worker count W: a fresh local Ray with ``num_cpus = W``, one
warm-up run per worker (``runner.warm_up``: imports, numba cache, first
MuJoCo model), then ``W * runs_per_worker`` identical sweep runs (section
5.3 z gains against a 5 kN/m surface, the full 3.1 s scenario) timed at the
driver. Reported: simulated seconds per wall second, the speed-up of W
workers over one, and Ray's overhead, ``1 - sum(task compute) / (W * wall)``
(``runner.Throughput``), with the per-task overhead in milliseconds.
Targets (docs, "Envelope"): 2 workers >= 1.8x one, overhead <= 5 %.
"""

from __future__ import annotations

import json

from .envelope_sweep import envelope_task
from .runner import Throughput, start_ray, stop_ray, timed_batch, warm_up
from .scenario import RunSpec

#: The run every task makes.
BENCH_SPEC = RunSpec("z", 200.0, 0.2, 6.0, 5e3, 0)
TARGETS = {"speedup_2": 1.8, "overhead": 0.05}


def measure_throughput(worker_counts=(1, 2), runs_per_worker: int = 4,
                       json_path: str | None = None) -> dict:
    """Measure each worker count in its own Ray session; print and return the figures."""
    results: dict[int, Throughput] = {}
    for w in worker_counts:
        stop_ray()
        start_ray(num_cpus=w)
        warm_up(w)
        results[w] = timed_batch(envelope_task, [BENCH_SPEC.to_dict()] * (w * runs_per_worker), w)
        stop_ray()
    base = results[min(results)]
    out = {"runs_per_worker": runs_per_worker, "spec": BENCH_SPEC.to_dict(), "targets": TARGETS,
           "workers": {}}
    for w, t in results.items():
        per_task_ms = 1e3 * (w * t.wall_s - t.compute_s) / t.runs
        out["workers"][str(w)] = dict(t.to_dict(), speedup=t.sim_per_wall / base.sim_per_wall,
                                      overhead_per_task_ms=per_task_ms)
        print(f"{t.line()}; x{t.sim_per_wall / base.sim_per_wall:.2f} of "
              f"{min(results)} worker(s); {per_task_ms:.0f} ms overhead per task of "
              f"{1e3 * t.compute_s / t.runs:.0f} ms")
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(out, fh, indent=2)
    return out
