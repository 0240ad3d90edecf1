"""Every compiled kernel of the tick loaded once per process, before anything measures it.

numba compiles a kernel on its first call and caches the machine code
(``cache=True``, in ``__pycache__``); even from the cache, a kernel's first
call in a process loads its code. Both happen the first time a code path
runs: a soak would count the memory they take as growth, and with nothing
cached yet (a fresh clone) every worker of the suite compiled the same
kernels again. ``compile_tick_kernels`` runs a few ticks of every control law,
free and in contact, observer-, sensor- and truth-fed, and of the dashboard's
loop (the stability watch); a few seconds once the cache exists.
"""

from __future__ import annotations

import functools

import numpy as np

#: The wrench [N, N m] pushed during the warm-up ticks (any nonzero one).
_PUSH = np.array([5.0, -3.0, 8.0, 0.2, 0.0, 0.0])
#: Simulated time of each warm-up run [s].
_RUN_S = 0.02


@functools.cache
def compile_tick_kernels() -> None:
    """Call every kernel of the tick once in this process (module docstring); later
    calls return at once."""
    from app.choices import CONTROLLER_NAMES, FORCE_SOURCES
    from app.dashboard.server import dashboard_loop_config
    from app.simulation import Simulation, SimulationConfig

    from .loop import ControlLoop

    for controller in CONTROLLER_NAMES:
        Simulation(SimulationConfig(controller=controller, scenario="trajectory")).run(_RUN_S, _PUSH)
    ControlLoop(dashboard_loop_config(realtime=False)).run_ticks(20)  # the stability watch
    for source in FORCE_SOURCES:
        sim = Simulation(SimulationConfig(force_source=source, rendering="compensated"))
        sim.plant.set_obstacle(enabled=True)
        sim.run(_RUN_S, _PUSH)


__all__ = ["compile_tick_kernels"]
