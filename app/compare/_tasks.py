"""One run of a comparison, as a Ray task: each protocol calls the experiment that owns it.

Every task returns a JSON-ready record: ``result`` (the figures the
comparison keeps, small: no per-tick data) or ``error`` (a run the law could
not finish, e.g. ``SimulationDiverged``: a finding, kept like a result), and
``sim_seconds`` / ``compute_seconds`` for the throughput.
"""

from __future__ import annotations

import functools
import json
import os
import time

from controller.errors import VdcError
from controller.robot import DEFAULT_ROBOT


@functools.lru_cache(maxsize=1)
def _gen3_observer_model():
    from app.observer_model import load_observer_model

    return load_observer_model()


def _observer_model(robot: str = DEFAULT_ROBOT):
    """The Gen3's identified observer model; None (the arm's nominal one,
    ``app.simulation.Simulation``) on another arm."""
    return _gen3_observer_model() if robot == DEFAULT_ROBOT else None


def _robot(item: dict) -> str:
    """The arm of a run (an item without one is the Gen3's: its key stays as it was)."""
    return item.get("robot", DEFAULT_ROBOT)


def _plant(seed: int, robot: str = DEFAULT_ROBOT):
    from app.experiments.common import plant_parameters

    return plant_parameters(seed, model_error_seed=seed, robot=robot)


def _bench(item: dict) -> tuple[dict, float]:
    from app.bench import WARMUP_TICKS, bench_tick
    from app.simulation import Simulation, SimulationConfig

    robot = _robot(item)
    sim = Simulation(SimulationConfig(plant=_plant(item["seed"], robot), controller=item["controller"],
                                      robot=robot), observer_model=_observer_model(robot))
    r = bench_tick(item["ticks"], sim)
    return ({"whole_tick_median_us": r["whole_tick"]["median_us"],
             "whole_tick_p99_us": r["whole_tick"]["p99_us"],
             "law_median_us": r["vdc_admittance"]["median_us"],
             "plant_step_median_us": r["plant_step"]["median_us"]},
            (WARMUP_TICKS + item["ticks"]) * 1e-3)


def _push(item: dict) -> tuple[dict, float]:
    from app.experiments.push import constant_push

    robot = _robot(item)
    r = constant_push(item["axis"], item["seed"], item["controller"], item["seconds"],
                      item["start_s"], item["settled_s"], observer_model=_observer_model(robot),
                      robot=robot)
    return r, item["seconds"]


def _tracking(item: dict) -> tuple[dict, float]:
    from app.experiments.tracking import free_space_tracking

    robot = _robot(item)
    r = free_space_tracking(item["seed"], item["controller"], item["seconds"], item["from_s"],
                            observer_model=_observer_model(robot), robot=robot)
    return r, item["seconds"]


def _contact(item: dict) -> tuple[dict, float]:
    from app.experiments import contact

    c, seed, robot = item["controller"], item["seed"], _robot(item)
    summary = contact.run(os.path.join(item["out"], "runs", "contact", f"{c}_seed{seed}"),
                          seed=seed, time_scale=item["time_scale"], duration=item["seconds"],
                          observer_model=_observer_model(robot), model_error_seed=seed,
                          controller=c, robot=robot)
    out = {}
    for source, run in summary["runs"].items():
        if "error" in run:
            out[source] = {"error": run["error"]}
            continue
        chatter = run["chatter_band_rms_per_contact"]
        out[source] = {
            "contacts": len(chatter),
            "chatter_band_rms_n": {"max": max(chatter), "min": min(chatter)},
            "max_y_error_mm": 1e3 * run["max_y_error_in_contact"],
            "table3_worst_error_pct": {p: v["max_error_pct"]
                                       for p, v in run["table3_spread"]["spread"].items()},
            "table3_windows": run["table3_spread"]["windows"],
        }
    return out, 2 * item["seconds"]


def _frf(item: dict) -> tuple[dict, float]:
    from app.experiments import frf
    from app.experiments.common import json_default

    robot = _robot(item)
    period = item.get("period_s", frf.PERIOD)  # an item without one has the default period
    logs = frf.run_condition(item["set"], item["condition"], item["source"], item["seed"],
                             item["periods"], _observer_model(robot), controller=item["controller"],
                             robot=robot, period=period)
    full = frf.analyse(logs, frf.ADMITTANCE_SETS[item["set"]], 1e-3, item["condition"], item["source"],
                       period=period)
    keep = ("frequency_hz", "response_re", "response_im", "valid_up_to_hz", "max_abs_db_to_3hz",
            "max_abs_deg_to_3hz", "min_coherence_to_3hz", "fit")
    out = {a: {k: full[a][k] for k in keep} for a in frf.AXES}
    out.update({k: full[k] for k in ("contact_fraction", "saturated_tick_fraction") if k in full})
    return json.loads(json.dumps(out, default=json_default)), item["periods"] * period


def _envelope(item: dict) -> tuple[dict, float]:
    from app.sweep.envelope_sweep import envelope_task

    r = envelope_task(dict(item["spec"], controller=item["controller"]))
    return {"verdict": r["verdict"], "metrics": r["metrics"]}, r["sim_seconds"]


_RUNNERS = {"bench": _bench, "push": _push, "tracking": _tracking, "contact": _contact,
            "frf": _frf, "envelope": _envelope}


def compare_task(item: dict) -> dict:
    """One run of ``item["protocol"]`` (a Ray task; JSON-ready record)."""
    start = time.perf_counter()
    record = {"protocol": item["protocol"], "controller": item["controller"],
              "seed": item.get("seed", item.get("spec", {}).get("seed")), "pid": os.getpid()}
    try:
        record["result"], sim_seconds = _RUNNERS[item["protocol"]](item)
    except VdcError as exc:  # the run could not finish: what stopped it is the finding
        record["error"], sim_seconds = f"{type(exc).__name__}: {exc}", 0.0
    record.update(sim_seconds=float(sim_seconds), compute_seconds=time.perf_counter() - start)
    return record
