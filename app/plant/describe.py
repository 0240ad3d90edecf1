"""The readable summary of the simulated robot printed by ``vdc-lab info``."""

from __future__ import annotations

import numpy as np

from controller.robot import DEFAULT_ROBOT, load_robot

from .parameters import CONTROL_PERIOD, GROUPS, PlantParameters, load_default_plant_parameters
from .plant import Gen3Plant


def describe_plant(params: PlantParameters | None = None, robot=DEFAULT_ROBOT) -> str:
    """Parameters with units, the physics step and the model error of ``params``
    (default: ``assets/plant.json``, or ``PlantParameters.for_robot(robot)``)
    for ``robot``, one line each."""
    robot = load_robot(robot)
    if params is None:
        params = (load_default_plant_parameters() if robot.name == DEFAULT_ROBOT
                  else PlantParameters.for_robot(robot))
    plant = Gen3Plant(params, robot=robot)
    sim = params.simulation
    lines = [
        f"Simulated {robot.title} (robot {robot.name}), {robot.n_joints} flexible joints "
        "(MuJoCo, eq. 6 and 8)",
        f"  control tick {CONTROL_PERIOD * 1e3:g} ms = {sim.physics_substeps} x "
        f"{sim.physics_timestep * 1e3:g} ms physics steps (Euler, implicit damping); "
        f"stiffest mode at q0 {plant.omega_max:.0f} rad/s, omega*h = "
        f"{plant.omega_max * sim.physics_timestep:.2f}",
    ]
    for group, settings in params.to_dict().items():
        for name, value in settings.items():
            unit = GROUPS[group].unit(name)
            unit = f" [{unit}]" if unit else ""
            if isinstance(value, list):
                value = ", ".join(f"{v:g}" for v in value)
            lines.append(f"  {group}.{name}{unit}: {value}")
    if plant.perturbation:
        scales = [plant.perturbation[name].mass_scale for name in robot.links]
        grip = next(p for n, p in plant.perturbation.items() if n in robot.object_links)
        lines.append(
            "  model error: link mass factors "
            + ", ".join(f"{s:.3f}" for s in scales)
            + f"; gripper {grip.mass_scale:.3f}; COM shifts <= "
            f"{max(np.linalg.norm(p.com_shift) for p in plant.perturbation.values()) * 1e3:.1f} mm"
        )
    return "\n".join(lines)
