"""The observer's friction model class: eq. 8 against the load-dependent one, per robot.

``vdc-lab study friction`` (``--only observer_models``): for each of the
Monte Carlo robots (``estimation6.MODEL_ERROR_SEEDS``: each its own inertia,
k_f and friction, ``model_error.friction_spread``), the robot is identified
on its own (``run_identification``: the shipped ``assets/observer_model.json``
for the robot of ``assets/plant.json``), and the observer runs with the eq. 8
class and with the load-dependent class of the same identification, for the
default recipe, on

* Table 2's protocol (``app.experiments.estimation``: the scripted pushes,
  the observer feeding the admittance), RMS error per axis as % of the peak;
* the held-out six-axis interaction (``app.experiments.estimation6``: a
  multisine wrench on all axes while moving, which no identification saw).

Beside them, the identification's own validation: the residual RMS per joint
of each class on an excitation no fit saw (``held_out_validation``).
"""

from __future__ import annotations

import logging
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from app.choices import DEFAULT_OBSERVER_RECIPE
from app.experiments import estimation, estimation6
from app.experiments.common import error_stats, human_wrench, run_protocol
from app.observer_model import DEFAULT_MODEL_PATH, observer_model_from_document
from controller.observer import FRICTION_MODELS

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

#: Excitation of each robot's identification [s] (``vdc-lab identify``'s default).
IDENTIFY_S = 60.0
#: Robots run at once (the machine's cores).
WORKERS = 2


def _table2(params, observer_model, seed: int) -> dict:
    from app.simulation import Simulation, SimulationConfig, table1_admittance

    sim = Simulation(SimulationConfig(plant=params, admittance=table1_admittance(),
                                      force_source="observer",
                                      observer_recipe=DEFAULT_OBSERVER_RECIPE),
                     observer_model=observer_model)
    bumps, rotation_start, duration = estimation.scripted_pushes()
    on_tick = estimation.rotation_switch(sim, rotation_start)
    logs = run_protocol(sim, duration, lambda t: human_wrench(bumps, t), "table2", on_tick)
    return {name: round(error_stats(logs["f_est"][:, k], logs["f_true"][:, k])["rms_error_pct"], 3)
            for name, k in estimation.AXES.items()}


def _six_axis(params, observer_model, seed: int) -> dict:
    logs = estimation6.run_case(params, DEFAULT_OBSERVER_RECIPE, observer_model, seed,
                                estimation6.DURATION_S)
    stats = estimation6.axis_stats(logs)
    return {name: round(stats[name]["rms_error_pct"], 3) for name in estimation6.AXES}


def _identified(params, shipped_seed: int) -> dict:
    """The robot's observer-model document: the shipped one, or identified now."""
    import json

    if params.model_error.seed == shipped_seed:
        return json.loads(DEFAULT_MODEL_PATH.read_text())
    from app.identification import run_identification

    return run_identification(IDENTIFY_S, seed=0, plant_parameters=params).document


def robot(model_error_seed: int, seed: int = 0) -> dict:
    """One robot: its identification's held-out residual, Table 2 and the six-axis
    interaction with each friction class (RMS % of the peak per axis)."""
    from app.experiments.common import plant_parameters

    base = plant_parameters(seed)
    params = plant_parameters(seed, model_error_seed)
    doc = _identified(params, base.model_error.seed)
    models = {m: observer_model_from_document(doc, DEFAULT_OBSERVER_RECIPE, m)
              for m in FRICTION_MODELS}
    held = doc["held_out_validation"]["residual_rms_Nm"]
    out = {"held_out_residual_rms_Nm": {m: np.round(held[m][DEFAULT_OBSERVER_RECIPE], 4).tolist()
                                        for m in FRICTION_MODELS},
           "identified_load": np.round(models["load"][1].load, 4).tolist()}
    for m in FRICTION_MODELS:
        out[m] = {"table2": _table2(params, models[m], seed),
                  "six_axis": _six_axis(params, models[m], seed)}
        log.info("robot %d, %s: %s", model_error_seed, m, out[m])
    return out


def observer_models(seed: int = 0, robots=estimation6.MODEL_ERROR_SEEDS) -> dict:
    with ProcessPoolExecutor(WORKERS) as pool:
        results = dict(zip((str(r) for r in robots),
                           pool.map(robot, robots, [seed] * len(robots))))
    worst = {}
    for m in FRICTION_MODELS:
        worst[m] = {proto: {axis: max(r[m][proto][axis] for r in results.values())
                            for axis in next(iter(results.values()))[m][proto]}
                    for proto in ("table2", "six_axis")}
    return {"recipe": DEFAULT_OBSERVER_RECIPE, "identify_s": IDENTIFY_S, "robots": results,
            "worst": worst,
            "targets_pct": {"table2": 3.0, "six_axis": dict(estimation6.TARGET_PCT)}}


#: The studies by name (``--only``), in the order they run.
STUDIES = {"observer_models": observer_models}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """Run ``studies`` on seed ``seed`` (default 0); writes ``out/friction_study.json``."""
    seed = 0 if seed is None else seed
    return run_named_studies(out, studies, tuple(STUDIES), lambda name: STUDIES[name](seed),
                             "friction_study.json", {"seed": seed})
