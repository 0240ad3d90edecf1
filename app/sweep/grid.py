"""The envelope grid: which runs a sweep makes, and what their verdicts add up to.

A grid point is one admittance on the swept axis, written in the ratios that
set the closed loop's character (eq. 20): ``D_d``, ``Lambda_b = M_d / D_d``
and ``Lambda_a = K_d / D_d``, each log-spaced (plus 0 for ``Lambda_b`` and
``Lambda_a``: no inertia shaping, free drag). Each point is run against every
environment stiffness (0 = free space) with every model-error seed; the
point's verdict in an environment is the worst over the seeds
(``VERDICTS`` in order of severity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.errors import InvalidParameter

from .classifier import VERDICTS
from .scenario import AXES, RunSpec

#: Section 5.3's z admittance as grid coordinates (D_d [N s/m], Lambda_b [s], Lambda_a [1/s]).
SECTION53_Z = (200.0, 0.2, 6.0)


def _values(name: str, values, zero_ok: bool) -> tuple[float, ...]:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be a non-empty list of finite numbers, got {values!r}")
    if np.any(arr < 0) or (not zero_ok and np.any(arr <= 0)):
        raise InvalidParameter(f"{name} must be {'>= 0' if zero_ok else '> 0'}, got {arr.tolist()}")
    if np.any(np.diff(arr) <= 0):
        raise InvalidParameter(f"{name} must be strictly increasing, got {arr.tolist()}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class EnvelopeGrid:
    """Grid of an envelope sweep.

    Attributes:
        axis: swept axis ("z": free space and surfaces; "x", "y": free space only).
        D_d: damping values [N s/m] (log-spaced, factor 2).
        Lambda_b: ``M_d / D_d`` values [s].
        Lambda_a: ``K_d / D_d`` values [1/s].
        stiffness: environments [N/m]; 0 is free space.
        seeds: model-error (and noise) seeds of the plant.
        time_scale: scenario time scale [-] (``scenario.PHASES``).
    """

    axis: str = "z"
    D_d: tuple[float, ...] = (25.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1600.0)
    Lambda_b: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.4)
    Lambda_a: tuple[float, ...] = (0.0, 2.0, 6.0, 20.0, 60.0)
    stiffness: tuple[float, ...] = (0.0, 1e3, 5e3, 2e4, 5e4)
    seeds: tuple[int, ...] = (0, 1)
    time_scale: float = 1.0

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        if self.axis not in AXES:
            raise InvalidParameter(f"axis must be one of {AXES}, got {self.axis!r}")
        put("D_d", _values("D_d", self.D_d, zero_ok=False))
        put("Lambda_b", _values("Lambda_b", self.Lambda_b, zero_ok=True))
        put("Lambda_a", _values("Lambda_a", self.Lambda_a, zero_ok=True))
        put("stiffness", _values("stiffness", self.stiffness, zero_ok=True))
        if self.axis != "z" and any(k > 0 for k in self.stiffness):
            raise InvalidParameter(f"axis {self.axis!r} has no surface (the plant's obstacle is "
                                   "horizontal): use stiffness (0,)")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise InvalidParameter(f"seeds must be distinct, got {self.seeds!r}")
        put("seeds", tuple(int(s) for s in self.seeds))

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(environments, D_d, Lambda_b, Lambda_a)."""
        return (len(self.stiffness), len(self.D_d), len(self.Lambda_b), len(self.Lambda_a))

    def specs(self) -> list[RunSpec]:
        """Every run, in a fixed order (environment, D_d, Lambda_b, Lambda_a, seed)."""
        return [RunSpec(self.axis, d, lb, la, k, s, self.time_scale)
                for k in self.stiffness for d in self.D_d for lb in self.Lambda_b
                for la in self.Lambda_a for s in self.seeds]

    def to_dict(self) -> dict:
        return {"axis": self.axis, "D_d": list(self.D_d), "Lambda_b": list(self.Lambda_b),
                "Lambda_a": list(self.Lambda_a), "stiffness": list(self.stiffness),
                "seeds": list(self.seeds), "time_scale": self.time_scale}


def envelope_grid(**values) -> EnvelopeGrid:
    """The default ``EnvelopeGrid`` with the fields given in ``values`` (``D_d``,
    ``Lambda_b``, ``Lambda_a``, ``stiffness``, ``seeds``) replaced where not None;
    validated as any grid."""
    return EnvelopeGrid(**{k: tuple(v) for k, v in values.items() if v is not None})


def worst(verdicts) -> str:
    """The most severe of ``verdicts`` (``VERDICTS`` order)."""
    return max(verdicts, key=VERDICTS.index)


def aggregate(grid: EnvelopeGrid, records: list[dict]) -> tuple[list[dict], np.ndarray]:
    """Per-point summaries and the worst-verdict array of ``grid.shape``.

    ``records`` are the runs' results in ``grid.specs()`` order.
    """
    n_seeds = len(grid.seeds)
    points = []
    verdict = np.empty(grid.shape, dtype=object)
    it = iter(records)
    for ik, k in enumerate(grid.stiffness):
        for i_d, d in enumerate(grid.D_d):
            for ib, lb in enumerate(grid.Lambda_b):
                for ia, la in enumerate(grid.Lambda_a):
                    runs = [next(it) for _ in range(n_seeds)]
                    w = worst(r["verdict"] for r in runs)
                    osc = [r["metrics"]["oscillation_index"] for r in runs
                           if "oscillation_index" in r["metrics"]]
                    verdict[ik, i_d, ib, ia] = w
                    points.append({
                        "axis": grid.axis, "stiffness": k, "D_d": d, "Lambda_b": lb,
                        "Lambda_a": la, "M_d": lb * d, "K_d": la * d, "verdict": w,
                        "seeds": {str(r["seed"]): r["verdict"] for r in runs},
                        "worst_oscillation_index": max(osc) if osc else None,
                        "peak_torque_ratio": max(r["metrics"]["peak_torque_ratio"] for r in runs),
                        "peak_contact_force": max(r["metrics"]["peak_contact_force"] for r in runs),
                        "diverged": [r["metrics"].get("diverged") for r in runs
                                     if r["verdict"] == "diverged"],
                    })
    return points, verdict
