"""Free-space tracking of the section 5.3 path: how closely the tool follows x_d(t).

The closed loop (``app.simulation.Simulation``, any control law of
``app.choices.CONTROLLER_NAMES``) follows section 5.3's path
(``app.trajectory.SineTrajectory``: 0.1 m in y, 0.08 m in z, 10 s period)
with the section 5.3 admittance, in free space and fed by the ground truth
(no force acts, so an error is the motion control's own), on the default
plant as robot ``seed``. The paper's claim is about exactly this: a
controller that ignores the joints' flexibility tracks worse.
"""

from __future__ import annotations

import numpy as np

from controller.errors import InvalidParameter

from controller.robot import DEFAULT_ROBOT

from app.choices import DEFAULT_CONTROLLER


def free_space_tracking(seed: int = 0, controller: str = DEFAULT_CONTROLLER,
                        seconds: float = 20.0, from_s: float = 10.0, observer_model=None,
                        robot: str = DEFAULT_ROBOT) -> dict:
    """Track the path for ``seconds`` [s] on arm ``robot``; the tool error
    ``x - x_d`` from ``from_s`` on.

    Returns ``rms_mm`` (RMS of the error's norm [mm]), ``max_mm`` (its largest
    norm [mm]) and ``rms_axis_mm`` (RMS per axis [mm]).
    """
    from app.simulation import Simulation, SimulationConfig, section53_admittance

    from .common import plant_parameters

    if not 0.0 <= from_s < seconds:
        raise InvalidParameter(f"from_s must lie in [0, {seconds}) s, got {from_s!r}")
    plant = plant_parameters(seed, model_error_seed=seed, robot=robot)
    plant = plant.replace(obstacle=plant.obstacle.replace(enabled=False))
    sim = Simulation(SimulationConfig(plant=plant, admittance=section53_admittance(),
                                      force_source="truth", scenario="trajectory",
                                      controller=controller, robot=robot),
                     observer_model=observer_model)
    n, k0 = round(seconds / sim.plant.dt), round(from_s / sim.plant.dt)
    err = np.empty((n, 3))
    for k in range(n):
        err[k] = sim.step(None).tool_position - sim.x_d
    e = err[k0:]
    norm = np.linalg.norm(e, axis=1)
    return {"rms_mm": float(1e3 * np.sqrt(np.mean(norm ** 2))), "max_mm": float(1e3 * norm.max()),
            "rms_axis_mm": dict(zip("xyz", (1e3 * np.sqrt(np.mean(e ** 2, axis=0))).tolist()))}
