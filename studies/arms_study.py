"""The constant push and the hold on every shipped arm: ``vdc-lab study arms``.

``tests/test_robot_push.py``'s protocol (the Gen3's in ``tests/test_controllers.py``):
the paper's VDC fed by the ground-truth force, the admittance M_d 2 kg, D_d
100 N s/m, K_d 200 N/m per axis; 5 s without force (the drift of the tool),
then 8 N on x, -8 N on y and 8 N on z at once, 3 s to settle, 2 s averaged.
On each arm's default plant (``PlantParameters.for_robot``) and gains
(``VdcGains.for_robot``), for two robots per arm (``model_error.seed`` 0 and
1: another inertial and stiffness error each). Reported per axis: ``K_d``
times the displacement over the force, less 1, over the 2 s and its range
over four 0.5 s windows.
"""

from __future__ import annotations

import logging

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.robot import ROBOTS

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

SET = AdmittanceParameters(M_d=[2.0] * 3, D_d=[100.0] * 3, K_d=[200.0] * 3)
PUSH = np.array([8.0, -8.0, 8.0, 0.0, 0.0, 0.0])  # N at {E}
HOLD_S, SETTLE_S, MEAN_S, WINDOWS = 5.0, 3.0, 2.0, 4
#: Model-error seeds: two robots of each arm.
SEEDS = (0, 1)


def push_and_hold(robot: str, seed: int) -> dict:
    """The protocol above on ``robot`` with ``model_error.seed = seed``."""
    from app.experiments.push import hold_then_push, rendered_error
    from app.plant import PlantParameters, load_default_plant_parameters
    from app.simulation import Simulation, SimulationConfig

    base = load_default_plant_parameters()
    plant = PlantParameters.for_robot(robot, base.replace(
        model_error=base.model_error.replace(seed=int(seed))))
    sim = Simulation(SimulationConfig(robot=robot, plant=plant, admittance=SET,
                                      force_source="truth"))
    run = hold_then_push(sim, PUSH, HOLD_S, SETTLE_S, MEAN_S)
    rest, pushed = run["rest"], run["pushed"]
    windows = np.array([rendered_error(w, rest, SET.K_d, PUSH)
                        for w in np.array_split(pushed, WINDOWS)])
    return {"drift_mm": 1e3 * run["drift"],
            "error": rendered_error(pushed, rest, SET.K_d, PUSH).tolist(),
            "window_min": windows.min(axis=0).tolist(), "window_max": windows.max(axis=0).tolist(),
            "n_joints": int(sim.arm.nv)}


def _cell(robot: str, seed: int) -> dict:
    log.info("arms: %s, robot seed %d", robot, seed)
    return push_and_hold(robot, seed)


def push() -> dict:
    """``push_and_hold`` on every arm of ``ROBOTS`` and seed of ``SEEDS``, as Ray
    tasks (one after the other in this process where a local Ray does not start)."""
    from app.sweep.runner import start_ray_or_none, stop_ray

    cells = [(robot, seed) for robot in ROBOTS for seed in SEEDS]
    if start_ray_or_none() is None:
        return _collect(cells, [_cell(*c) for c in cells])
    import ray

    try:
        remote = ray.remote(num_cpus=1)(_cell)
        results = ray.get([remote.remote(*c) for c in cells])
    finally:
        stop_ray()
    return _collect(cells, results)


def _collect(cells, results) -> dict:
    """The results by robot, then by seed (as a string, a JSON key)."""
    out: dict = {}
    for (robot, seed), result in zip(cells, results):
        out.setdefault(robot, {})[str(seed)] = result
    return out


STUDIES = {"push": push}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """The named studies into ``out/arms_study.json``."""
    from controller.errors import InvalidParameter

    if seed is not None:
        raise InvalidParameter("study arms runs the model-error seeds 0 and 1: it takes no --seed")
    header = {"protocol": "constant push 8 N, K_d 200 N/m, truth-fed VDC",
              "seeds": list(SEEDS), "robots": list(ROBOTS)}
    return run_named_studies(out, studies, tuple(STUDIES), lambda n: STUDIES[n](), "arms_study.json",
                             header)


__all__ = ["PUSH", "SEEDS", "SET", "STUDIES", "push_and_hold", "run_study"]
