"""The suite's set-up: the tick's compiled kernels are compiled once, before the workers start.

numba compiles each kernel on its first call and caches the machine code
(``cache=True``, in ``__pycache__``). On a fresh clone nothing is cached, and
with ``-n 2`` both workers, and every dashboard a browser test starts in a
child process before the cache is written, compiled the same kernels again,
about a minute of CPU each. So the controlling process runs a few ticks of
every control law, free and in contact, observer-, sensor- and truth-fed,
before any worker starts (a no-op of a few seconds once the cache exists).
Single-process runs (``-n 0``) compile lazily as before.
"""

from __future__ import annotations

import os

# One BLAS thread per test process, set before numpy loads (the xdist workers and the
# dashboards the browser tests start inherit it): the suite already runs two workers,
# and OpenBLAS's own threads on top of them spin against each other. Under load the
# identification tests' small solves ran four to ten times slower with them.
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402


def _compile_tick_kernels() -> None:
    from app.choices import CONTROLLER_NAMES, FORCE_SOURCES
    from app.simulation import Simulation, SimulationConfig

    push = np.array([5.0, -3.0, 8.0, 0.2, 0.0, 0.0])
    for controller in CONTROLLER_NAMES:
        Simulation(SimulationConfig(controller=controller, scenario="trajectory")).run(0.02, push)
    from app.dashboard.server import dashboard_loop_config
    from app.runtime.loop import ControlLoop

    ControlLoop(dashboard_loop_config(realtime=False)).run_ticks(20)  # the stability watch
    for source in FORCE_SOURCES:
        sim = Simulation(SimulationConfig(force_source=source, rendering="compensated"))
        sim.plant.set_obstacle(enabled=True)
        sim.run(0.02, push)


def pytest_configure(config) -> None:
    workers = getattr(config.option, "numprocesses", None)
    if hasattr(config, "workerinput") or not workers or config.option.collectonly:
        return
    _compile_tick_kernels()
