"""``vdc-lab bench``: what one 1 kHz tick costs, measured in one run.

A benchmark, not a test: it prints medians and p99s of the plant step (all
physics sub-steps), the observer, VDC + admittance and the whole tick, the
controller-to-plant cost ratio, and the VDC cost for synthetic chains of
n = 7, 14, 28, 56 links with the log-log slope of cost against n.
"""

from __future__ import annotations

import json
import time

import numpy as np

from .simulation import Simulation, SimulationConfig


def _stats(samples: list[float]) -> dict[str, float]:
    a = np.asarray(samples) * 1e6
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99))}


def bench_tick(ticks: int = 3000) -> dict:
    """Time each stage of :meth:`Simulation.step` on a pushed, moving arm."""
    sim = Simulation(SimulationConfig())
    plant, observer, controller = sim.plant, sim.observer, sim.controller
    clock = time.perf_counter
    t_plant, t_obs, t_ctrl, t_tick = [], [], [], []
    zero3 = np.zeros(3)
    for k in range(ticks + 200):
        human = np.zeros(6)
        human[k // 1000 % 3] = 15.0 * np.sin(2 * np.pi * k / 1000.0)
        t0 = clock()
        meas = plant.step(sim.tau, human)
        t1 = clock()
        observer.update(meas.q, meas.dq, meas.tau_t)
        f_est = observer.wrench(meas.q)
        t2 = clock()
        sim.tau = controller.update(meas.q, meas.dq, meas.phi, meas.dphi, f_est, sim.x_d,
                                    zero3, zero3, tau_t=meas.tau_t)
        t3 = clock()
        sim.step(human)
        t4 = clock()
        if k >= 200:  # warm-up excluded
            t_plant.append(t1 - t0)
            t_obs.append(t2 - t1)
            t_ctrl.append(t3 - t2)
            t_tick.append(t4 - t3)
    out = {
        "plant_step": _stats(t_plant),
        "observer": _stats(t_obs),
        "vdc_admittance": _stats(t_ctrl),
        "whole_tick": _stats(t_tick),
    }
    controller_cost = out["observer"]["median_us"] + out["vdc_admittance"]["median_us"]
    out["controller_to_plant_ratio"] = controller_cost / out["plant_step"]["median_us"]
    out["real_time_factor"] = 1000.0 / out["whole_tick"]["median_us"]
    return out


def bench_scaling(ticks: int = 2000, sizes=(7, 14, 28, 56)) -> dict:
    """VDC cost per tick for synthetic chains of repeated Gen3-like links."""
    from controller.vdc import synthetic_chain_benchmark

    costs = {}
    for n in sizes:
        costs[n] = synthetic_chain_benchmark(n, ticks)
    ns = np.array(sizes, dtype=float)
    cs = np.array([costs[n] for n in sizes])
    slope = float(np.polyfit(np.log(ns), np.log(cs), 1)[0])
    return {"vdc_cost_us": {str(n): c * 1e6 for n, c in costs.items()}, "loglog_slope": slope}


def run_bench(json_path: str | None = None, ticks: int = 3000) -> dict:
    result = {"tick": bench_tick(ticks), "scaling": bench_scaling(max(500, ticks // 2))}
    tick = result["tick"]
    print("stage                 median [us]    p99 [us]")
    for name in ("plant_step", "observer", "vdc_admittance", "whole_tick"):
        s = tick[name]
        print(f"{name:<20} {s['median_us']:>12.1f} {s['p99_us']:>11.1f}")
    print(f"controller / plant cost ratio: {tick['controller_to_plant_ratio']:.2f}")
    print(f"real-time factor (1 ms / median tick): {tick['real_time_factor']:.1f}x")
    print("VDC cost vs number of links:")
    for n, c in result["scaling"]["vdc_cost_us"].items():
        print(f"  n = {n:>3}: {c:8.1f} us")
    print(f"log-log slope: {result['scaling']['loglog_slope']:.2f} (paper: linear in n)")
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(result, fh, indent=2)
    return result
