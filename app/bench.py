"""``vdc-lab bench``: what one 1 kHz tick costs, measured in one run.

A benchmark, not a test: it prints medians and p99s of the plant step (all
physics sub-steps), the observer, VDC + admittance and the whole tick, the
controller-to-plant cost ratio, and the VDC cost for synthetic chains of
n = 7, 14, 28, 56 links with the log-log slope of cost against n.

How the tick is measured
    The real :meth:`Simulation.step` runs every tick (the same data flow as
    the dashboard's loop). Its three stages are timed by thin wrappers
    installed on that one simulation's objects: ``plant.step``;
    ``observer.update`` + ``observer.wrench`` (the observer); and
    ``controller.update`` (VDC + admittance). The whole tick is the wall time
    of ``Simulation.step`` around them (the wrappers add ~1 us to it). All
    four figures come from the same ticks, so per tick
    ``plant + observer + controller <= whole``. The arm is pushed by a 15 N
    sine at {E} that changes axis every second, so it moves and the admittance
    works. The first ``WARMUP_TICKS`` (compilation, caches) are left out.

How the scaling is measured
    ``controller.synthetic_chain.synthetic_chain_benchmark(n, ticks)`` times the VDC core
    (kinematics with the Jacobian of eq. 3, both recursions, regressors and
    the projection update) on a chain of ``n`` repeated Gen3 links and
    returns the median per tick. The sizes are measured in interleaved
    rounds and the median over rounds is kept, so that a burst of load from
    other processes hits all sizes alike. Besides the log-log slope, a
    straight line ``cost = fixed + per_link n`` is fitted: the fixed part is
    the per-call overhead (Python and kernel dispatch), the per-link part the
    recursion itself.
"""

from __future__ import annotations

import json
import os
import platform
import time

import numpy as np

from app.simulation import Simulation, SimulationConfig

#: Ticks run before measuring (numba cache loading, first allocations).
WARMUP_TICKS = 200
#: Synthetic chain sizes of the scaling measurement [links].
CHAIN_SIZES = (7, 14, 28, 56)
#: Interleaved rounds of the scaling measurement.
SCALING_ROUNDS = 5
#: The targets of the real-time issue (2-core machine).
TARGETS = {"controller_to_plant_ratio": 0.5, "whole_tick_median_us": 150.0, "loglog_slope": 1.15}
#: Stages in print order.
STAGES = ("plant_step", "observer", "vdc_admittance", "controller", "whole_tick")


def _stats(seconds: np.ndarray) -> dict[str, float]:
    us = np.asarray(seconds, dtype=float) * 1e6
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "max_us": float(us.max()),
    }


class _StageClock:
    """Accumulates the wall time spent in the callables it wraps."""

    def __init__(self) -> None:
        self.elapsed = 0.0

    def wrap(self, fn):
        clock = time.perf_counter

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                self.elapsed += clock() - t0

        return timed


def human_push(k: int) -> np.ndarray:
    """The bench's human wrench at tick ``k`` [N, N m]: 15 N sine, axis x/y/z by second."""
    wrench = np.zeros(6)
    wrench[k // 1000 % 3] = 15.0 * np.sin(2 * np.pi * k / 1000.0)
    return wrench


def bench_tick(ticks: int = 3000, sim: Simulation | None = None) -> dict:
    """Time each stage of :meth:`Simulation.step` on a pushed, moving arm."""
    if ticks < 1:
        raise ValueError(f"ticks must be >= 1, got {ticks}")
    sim = sim if sim is not None else Simulation(SimulationConfig())
    plant_clock, obs_clock, ctrl_clock = _StageClock(), _StageClock(), _StageClock()
    # Instance attributes shadow the methods for this simulation only.
    sim.plant.step = plant_clock.wrap(sim.plant.step)
    sim.observer.update = obs_clock.wrap(sim.observer.update)
    sim.observer.wrench = obs_clock.wrap(sim.observer.wrench)
    sim.controller.update = ctrl_clock.wrap(sim.controller.update)
    try:
        samples = np.zeros((ticks, 4))  # plant, observer, controller, whole [s]
        clock = time.perf_counter
        for k in range(WARMUP_TICKS + ticks):
            human = human_push(k)
            plant_clock.elapsed = obs_clock.elapsed = ctrl_clock.elapsed = 0.0
            t0 = clock()
            sim.step(human)
            whole = clock() - t0
            if k >= WARMUP_TICKS:
                samples[k - WARMUP_TICKS] = (
                    plant_clock.elapsed, obs_clock.elapsed, ctrl_clock.elapsed, whole
                )
    finally:
        for obj, name in ((sim.plant, "step"), (sim.observer, "update"),
                          (sim.observer, "wrench"), (sim.controller, "update")):
            del obj.__dict__[name]
    plant, obs, ctrl, whole = samples.T
    out = {
        "ticks": int(ticks),
        "joints": sim.robot.n_joints,
        "plant_step": _stats(plant),
        "observer": _stats(obs),
        "vdc_admittance": _stats(ctrl),
        "controller": _stats(obs + ctrl),
        "whole_tick": _stats(whole),
    }
    out["controller_to_plant_ratio"] = (
        out["controller"]["median_us"] / out["plant_step"]["median_us"]
    )
    out["real_time_factor"] = 1000.0 / out["whole_tick"]["median_us"]
    out["missed_deadlines"] = int(np.count_nonzero(whole > 1e-3))
    return out


def loglog_slope(sizes, costs) -> float:
    """Least-squares slope of log(cost) against log(n)."""
    return float(np.polyfit(np.log(np.asarray(sizes, float)), np.log(np.asarray(costs, float)), 1)[0])


def bench_scaling(ticks: int = 1500, sizes=CHAIN_SIZES, rounds: int = SCALING_ROUNDS) -> dict:
    """VDC cost per tick for synthetic chains of repeated Gen3-like links.

    ``ticks`` per size in total, split over ``rounds`` interleaved rounds.
    """
    from controller.synthetic_chain import synthetic_chain_benchmark

    per_round = max(1, ticks // rounds)
    runs = {n: [] for n in sizes}
    for _ in range(rounds):
        for n in sizes:
            runs[n].append(synthetic_chain_benchmark(n, per_round))
    costs = [float(np.median(runs[n])) for n in sizes]
    per_link, fixed = np.polyfit(np.asarray(sizes, float), np.asarray(costs) * 1e6, 1)
    return {
        "links": list(sizes),
        "ticks_per_size": per_round * rounds,
        "vdc_cost_us": {str(n): c * 1e6 for n, c in zip(sizes, costs)},
        "loglog_slope": loglog_slope(sizes, costs),
        "linear_fit_us": {"fixed": float(fixed), "per_link": float(per_link)},
    }


def _environment() -> dict:
    import numba

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "cpus": os.cpu_count(),
        "machine": platform.machine(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def _verdicts(result: dict) -> dict:
    tick, scaling = result["tick"], result["scaling"]
    return {
        "controller_to_plant_ratio": tick["controller_to_plant_ratio"]
        <= TARGETS["controller_to_plant_ratio"],
        "whole_tick_median_us": tick["whole_tick"]["median_us"] <= TARGETS["whole_tick_median_us"],
        "loglog_slope": scaling["loglog_slope"] <= TARGETS["loglog_slope"],
    }


def format_report(result: dict) -> str:
    """The printed table of a bench result."""
    tick, scaling = result["tick"], result["scaling"]
    ok = result["meets_targets"]
    mark = {True: "ok", False: "MISSED"}
    lines = [f"tick stages over {tick['ticks']} ticks ({result.get('robot', 'gen3')}):",
             f"{'stage':<22}{'median [us]':>12}{'p99 [us]':>11}"]
    labels = {"plant_step": "plant step", "observer": "observer",
              "vdc_admittance": "VDC + admittance", "controller": "controller (obs+VDC)",
              "whole_tick": "whole tick"}
    for name in STAGES:
        s = tick[name]
        lines.append(f"{labels[name]:<22}{s['median_us']:>12.1f}{s['p99_us']:>11.1f}")
    lines += [
        f"controller / plant cost ratio: {tick['controller_to_plant_ratio']:.2f} "
        f"(target <= {TARGETS['controller_to_plant_ratio']}: "
        f"{mark[ok['controller_to_plant_ratio']]})",
        f"whole tick median: {tick['whole_tick']['median_us']:.1f} us "
        f"(target <= {TARGETS['whole_tick_median_us']:.0f}: {mark[ok['whole_tick_median_us']]}); "
        f"real-time factor {tick['real_time_factor']:.1f}x; "
        f"ticks over 1 ms: {tick['missed_deadlines']}",
        f"VDC cost vs number of links ({scaling['ticks_per_size']} ticks each):",
    ]
    for n, c in scaling["vdc_cost_us"].items():
        lines.append(f"  n = {n:>3}: {c:8.1f} us")
    fit = scaling["linear_fit_us"]
    lines.append(f"log-log slope: {scaling['loglog_slope']:.2f} "
                 f"(target <= {TARGETS['loglog_slope']}: {mark[ok['loglog_slope']]}; "
                 f"paper: linear in n)")
    lines.append(f"linear fit: {fit['fixed']:.1f} us fixed + {fit['per_link']:.2f} us per link")
    return "\n".join(lines)


def run_bench(json_path: str | None = None, ticks: int = 3000, robot: str = "gen3") -> dict:
    """Measure, print the table and optionally write the same figures as JSON.

    ``robot`` (``controller.robot.ROBOTS``): the arm whose tick is timed; the
    scaling measurement is the synthetic chain's on every arm.
    """
    result = {
        "robot": robot,
        "tick": bench_tick(ticks, Simulation(SimulationConfig(robot=robot))),
        "scaling": bench_scaling(max(SCALING_ROUNDS, ticks // 2)),
        "targets": dict(TARGETS),
        "environment": _environment(),
    }
    result["meets_targets"] = _verdicts(result)
    print(format_report(result))
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(result, fh, indent=2)
    return result
