"""The soak's firings at z M_d/D_d ~0.19 s run again with z's (or y's) M_d/D_d capped.

``vdc-lab study watch_factors``'s machinery (``studies.watch_factors.probe_soak``:
the soak as recorded, a copy of the loop every 0.5 s, each firing run again
from the last quiet copy at least 1 s before, the watch observing only), with
its variants replaced by ``VARIANTS``: as recorded, and with z's ``M_d / D_d``
capped at 0.175 or 0.15 s, or y's at 0.1 s (``D_d`` and ``K_d`` kept), at the
copy and at every later admittance the user sets.

Run: ``uv run vdc-lab study watch_corner_soak --out static/report/watch --seed S``
(``watch_corner_soak_seedS.json``).
"""

from __future__ import annotations

import collections
import os

import numpy as np

STUDIES = {"soak": "the soak's first firings, run again with z's or y's M_d/D_d capped"}
MAX_FIRINGS = 2
#: (name, axis index, cap on M_d/D_d [s]); None: as recorded.
CAPS = (("as_recorded", None, None), ("z_cap_0.175", 2, 0.175), ("z_cap_0.15", 2, 0.15),
        ("y_cap_0.1", 1, 0.1))


def _capped(axis: int, cap: float):
    def change(p):
        M, D = np.array(p.M_d, dtype=float), np.array(p.D_d, dtype=float)
        M[axis] = min(M[axis], cap * D[axis])
        return p.replace(M_d=M)
    return change


def variants():
    from .watch_factors import _admittance_variant

    return collections.OrderedDict(
        (name, None if axis is None else _admittance_variant(_capped(axis, cap)))
        for name, axis, cap in CAPS)


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from . import watch_factors
    from .study_runner import run_named_studies

    seed = 0 if seed is None else int(seed)
    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study watch_corner_soak --out {out} --seed {seed}",
              "seed": seed, "max_firings": MAX_FIRINGS, "variants": [c[0] for c in CAPS]}

    def run_one(name: str):
        saved = watch_factors.VARIANTS
        watch_factors.VARIANTS = variants()
        try:
            return watch_factors.probe_soak(seed, max_firings=MAX_FIRINGS)
        finally:
            watch_factors.VARIANTS = saved

    return run_named_studies(out, only, tuple(STUDIES), run_one,
                             f"watch_corner_soak_seed{seed}.json", header)


__all__ = ["CAPS", "MAX_FIRINGS", "STUDIES", "run_study", "variants"]
