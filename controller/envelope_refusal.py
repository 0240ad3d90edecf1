"""Refusals added to a measured envelope: where its grid admits what a use it did not run showed unstable.

The envelope (``controller.envelope``) judges a value by the grid nodes around
it, each measured in the sweep's one scenario. Where the grid is coarse (a
factor 2 in ``M_d / D_d``) and a use the sweep did not run (the section 5.3
path with soft x/y) oscillates between two nodes it calls stable, the map
alone admits what rings. An ``EnvelopeRefusal`` is one box in the envelope's
coordinates on one axis, made from such a measurement, refused with its
reason:

* ``D_d`` from ``D_d[0]`` (included) to ``D_d[1]`` (excluded) [N s/m], so that
  boxes side by side along ``D_d`` do not overlap;
* ``M_d / D_d`` *above* ``Lambda_b[0]`` (the largest value measured quiet, the
  margin rule: everything beyond the last quiet value is refused, as the map
  refuses everything beyond its last stable node) up to ``Lambda_b[1]`` [s];
* ``K_d / D_d`` from ``Lambda_a[0]`` to ``Lambda_a[1]`` [1/s] (both included).

Pure: no state, no files beyond ``load_refusals``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .envelope_coordinates import AXES, COORDINATES
from .errors import InvalidParameter
from .validation import read_json_file

_BOXES = ("D_d", "Lambda_b", "Lambda_a")
_ON_EDGE = 1e-6


def _within(x: float, interval: tuple[float, float]) -> bool:
    lo, hi = interval
    return lo * (1 - _ON_EDGE) - 1e-12 <= x <= hi * (1 + _ON_EDGE) + 1e-12


def _interval(name: str, values) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in values)
    except (TypeError, ValueError):
        raise InvalidParameter(f"a refusal's {name} must be two numbers [low, high], "
                               f"got {values!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo < 0 or hi < lo:
        raise InvalidParameter(f"a refusal's {name} must be finite, >= 0 and increasing, "
                               f"got {values!r}")
    return lo, hi


@dataclass(frozen=True)
class EnvelopeRefusal:
    """One refused box (module docstring).

    Attributes:
        axis: "x", "y" or "z".
        D_d: range of ``D_d``, the lower end included, the upper not [N s/m].
        Lambda_b: ``M_d / D_d`` above the first value, up to the second [s].
        Lambda_a: included range of ``K_d / D_d`` [1/s].
        reason: what was measured there, with its command (ends the refusal's message).
    """

    axis: str
    D_d: tuple[float, float]
    Lambda_b: tuple[float, float]
    Lambda_a: tuple[float, float]
    reason: str

    def __post_init__(self) -> None:
        if self.axis not in AXES:
            raise InvalidParameter(f"a refusal's axis must be one of {AXES}, got {self.axis!r}")
        for name in _BOXES:
            object.__setattr__(self, name, _interval(name, getattr(self, name)))
        if not isinstance(self.reason, str) or not self.reason.strip():
            raise InvalidParameter("a refusal needs a reason (what was measured, and how)")

    @classmethod
    def from_dict(cls, data: dict) -> "EnvelopeRefusal":
        if not isinstance(data, dict):
            raise InvalidParameter(f"a refusal must be a mapping, got {type(data).__name__}")
        missing = sorted({"axis", "reason", *_BOXES} - set(data))
        if missing:
            raise InvalidParameter(f"a refusal lacks {missing}")
        unknown = sorted(set(data) - {"axis", "reason", *_BOXES})
        if unknown:
            raise InvalidParameter(f"a refusal has unknown fields {unknown}; known: "
                                   f"{['axis', *_BOXES, 'reason']}")
        return cls(data["axis"], data["D_d"], data["Lambda_b"], data["Lambda_a"], data["reason"])

    def refuses(self, point: tuple[float, float, float]) -> bool:
        """Whether (D_d, M_d/D_d, K_d/D_d) on ``axis`` lies in the box."""
        d, lb, la = point
        lo, hi = self.Lambda_b
        # Within a relative 1e-6 of an edge counts as on it (M_d / D_d is computed in floats).
        return (self.D_d[0] * (1 - _ON_EDGE) <= d < self.D_d[1] * (1 - _ON_EDGE)
                and lb > lo * (1 + _ON_EDGE) + 1e-12
                and lb <= hi * (1 + _ON_EDGE) and _within(la, self.Lambda_a))

    def message(self, point: tuple[float, float, float]) -> str:
        """The refusal's text for ``point``: the values, the box and its reason."""
        values = ", ".join(f"{name} = {x:.4g} {unit}" for (name, unit), x in zip(COORDINATES, point))
        return (f"{values} on {self.axis}: refused beside the map, M_d/D_d above "
                f"{self.Lambda_b[0]:g} s with K_d/D_d {self.Lambda_a[0]:g}-{self.Lambda_a[1]:g} 1/s "
                f"and D_d from {self.D_d[0]:g} to below {self.D_d[1]:g} N s/m: {self.reason}")


def load_refusals(path: str | Path, envelope_name: str) -> tuple[EnvelopeRefusal, ...]:
    """The refusals a JSON file lists for the envelope file ``envelope_name``:
    ``{"refusals": [{"envelopes": ["envelope.json", ...], "axis": ..., ...}, ...]}``,
    those whose ``envelopes`` name it; none if none does."""
    data = read_json_file(path, "the envelope refusals")
    rows = data.get("refusals") if isinstance(data, dict) else None
    if not isinstance(rows, list):
        raise InvalidParameter(f"{path}: needs a 'refusals' list")
    out = []
    for row in rows:
        names = row.get("envelopes") if isinstance(row, dict) else None
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise InvalidParameter(f"{path}: each refusal needs 'envelopes', a list of envelope "
                                   f"file names, got {names!r}")
        if envelope_name in names:
            out.append(EnvelopeRefusal.from_dict({k: v for k, v in row.items() if k != "envelopes"}))
    return tuple(out)


__all__ = ["EnvelopeRefusal", "load_refusals"]
