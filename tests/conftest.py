"""The suite's set-up: the tick's compiled kernels are compiled once, before the workers start.

numba compiles each kernel on its first call and caches the machine code
(``cache=True``, in ``__pycache__``). On a fresh clone nothing is cached, and
with ``-n 2`` both workers, and every dashboard a browser test starts in a
child process before the cache is written, compiled the same kernels again,
about a minute of CPU each. So the controlling process runs
``app.runtime.kernel_warmup.compile_tick_kernels`` before any worker starts
(a few seconds once the cache exists).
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


def pytest_configure(config) -> None:
    workers = getattr(config.option, "numprocesses", None)
    if hasattr(config, "workerinput") or not workers or config.option.collectonly:
        return
    from app.runtime.kernel_warmup import compile_tick_kernels

    compile_tick_kernels()
