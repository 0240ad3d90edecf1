"""A physics setting (sub-steps per tick, integrator) put into the default plant, for
``benchmarks.substeps`` only; the plant's own default is never changed.

Two ways in:

* :func:`simulation` builds the default closed loop of ``vdc-lab bench`` with the setting
  (the plant parameters' ``simulation.physics_substeps``, then the integrator on the
  compiled model, then ``reset`` so the torque tare runs with it);
* as a pytest plugin, with the setting in the environment, every ``Gen3Plant`` the run
  constructs gets it (whatever sub-steps its parameters ask for)::

      VDC_PLANT_SETTING=5,implicitfast uv run pytest -n 0 -p benchmarks.plant_setting tests/plant

  ``benchmarks.substeps`` runs the plant's sensor and friction tests this way.
"""

from __future__ import annotations

import os

import mujoco

#: The environment variable the plugin reads: ``SUBSTEPS,INTEGRATOR``.
ENV = "VDC_PLANT_SETTING"
_I = mujoco.mjtIntegrator
#: Integrator name -> MuJoCo's.
INTEGRATORS = {"Euler": _I.mjINT_EULER, "implicitfast": _I.mjINT_IMPLICITFAST,
               "implicit": _I.mjINT_IMPLICIT, "RK4": _I.mjINT_RK4}


def parse(text: str) -> tuple[int, str]:
    """``"5,implicitfast"`` -> ``(5, "implicitfast")``; ValueError naming the valid forms."""
    substeps, _, integrator = text.partition(",")
    if not substeps.strip().isdigit() or integrator.strip() not in INTEGRATORS:
        raise ValueError(f"{ENV}={text!r}: expected SUBSTEPS,INTEGRATOR with INTEGRATOR one of "
                         f"{', '.join(INTEGRATORS)}")
    return int(substeps), integrator.strip()


def with_substeps(params, substeps: int):
    """``params`` (``PlantParameters``) with ``simulation.physics_substeps = substeps``."""
    return params.replace(simulation=params.simulation.replace(physics_substeps=substeps))


def set_integrator(model: mujoco.MjModel, integrator: str) -> None:
    model.opt.integrator = INTEGRATORS[integrator]


def simulation(substeps: int, integrator: str):
    """The bench's default ``Simulation`` with this physics setting, reset."""
    from app.plant import load_default_plant_parameters
    from app.simulation import Simulation, SimulationConfig

    sim = Simulation(SimulationConfig(plant=with_substeps(load_default_plant_parameters(),
                                                          substeps)))
    set_integrator(sim.plant.model, integrator)
    sim.reset()
    return sim


def patch_plant(substeps: int, integrator: str) -> None:
    """Make every ``Gen3Plant`` constructed from now on in this process use the setting."""
    from app.plant import Gen3Plant, PlantParameters, load_default_plant_parameters
    from controller.robot import DEFAULT_ROBOT, load_robot

    original = Gen3Plant.__init__

    def __init__(self, params=None, q0=None, robot=DEFAULT_ROBOT):
        if params is None:  # the default the constructor would take
            described = load_robot(robot)
            params = (load_default_plant_parameters() if described.name == DEFAULT_ROBOT
                      else PlantParameters.for_robot(described))
        if isinstance(params, PlantParameters):
            params = with_substeps(params, substeps)
        original(self, params, q0, robot)
        # The state reset() left does not depend on the integrator (mj_forward).
        set_integrator(self.model, integrator)

    Gen3Plant.__init__ = __init__


def pytest_configure(config) -> None:
    if os.environ.get(ENV):
        patch_plant(*parse(os.environ[ENV]))


def pytest_report_header(config) -> str | None:
    return f"plant setting ({ENV}): {os.environ[ENV]}" if os.environ.get(ENV) else None
