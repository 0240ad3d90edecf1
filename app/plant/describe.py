"""The readable summary of the simulated robot printed by ``vdc-lab info``."""

from __future__ import annotations

import numpy as np

from controller.model import LINK_NAMES

from .parameters import CONTROL_PERIOD, GROUPS, PlantParameters, load_default_plant_parameters
from .plant import Gen3Plant


def describe_plant(params: PlantParameters | None = None) -> str:
    """Parameters with units, the physics step and the model error of ``params``
    (default: ``assets/plant.json``), one line each."""
    if params is None:
        params = load_default_plant_parameters()
    plant = Gen3Plant(params)
    sim = params.simulation
    lines = [
        "Simulated Kinova Gen3, 7 flexible joints (MuJoCo, eq. 6 and 8)",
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
        scales = [plant.perturbation[name].mass_scale for name in LINK_NAMES]
        grip = next(p for n, p in plant.perturbation.items() if n.startswith("robotiq"))
        lines.append(
            "  model error: link mass factors "
            + ", ".join(f"{s:.3f}" for s in scales)
            + f"; gripper {grip.mass_scale:.3f}; COM shifts <= "
            f"{max(np.linalg.norm(p.com_shift) for p in plant.perturbation.values()) * 1e3:.1f} mm"
        )
    return "\n".join(lines)
