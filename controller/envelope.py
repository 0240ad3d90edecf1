"""The measured admittance envelope: which (M_d, D_d, K_d) this arm renders stably.

``assets/envelope.json`` is written by ``vdc-lab sweep envelope``:
per swept axis, a grid over ``D_d``, ``Lambda_b = M_d / D_d`` and
``Lambda_a = K_d / D_d`` (eq. 20), and for every grid node and environment
stiffness the worst verdict over the model-error seeds ("stable",
"limit_cycle", "saturated" or "diverged"). This module only reads it; it is
pure (no files beyond ``load_envelope``, no state).

Acceptance rule (the margin)
    A node is *admissible* when it was stable in free space and against
    every surface up to ``design_stiffness`` (the surface the controller
    must be able to touch), for every seed. A value is accepted when every
    node of the grid cell around it is admissible: in each of the three
    ratios, the grid values just below and just above it (only the node
    itself if it sits on one, within 1e-6 relative). Between the last stable
    and the first unstable node of the sweep everything is refused, so the
    margin is one grid step (a factor 2 in ``D_d`` and ``Lambda_b``,
    about 3 in ``Lambda_a``) toward wherever the sweep saw a failure. Values
    outside the swept range are refused: the sweep says nothing there.

Axes not in the envelope are not judged by it (``covers``); the controller
keeps its hand-set limits for those.

Refusals beside the map (``controller.envelope_refusal``, ``with_refusals``)
refuse boxes the grid admits but a use the sweep did not run showed
unstable; a node inside one is not admissible either.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .admittance import AdmittanceParameters
from .envelope_coordinates import AXES, COORDINATES
from .envelope_refusal import EnvelopeRefusal
from .errors import InvalidParameter, RefusedCommand
from .validation import read_json_file

VERDICTS = ("stable", "limit_cycle", "saturated", "diverged")
#: How every map of the envelope (sweep figures, dashboard) colours a verdict.
VERDICT_COLOURS = {"stable": "#4caf50", "limit_cycle": "#ffb300", "saturated": "#e65100",
                   "diverged": "#b71c1c"}
_ON_NODE = 1e-6


def _grid(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InvalidParameter(f"envelope grid {name} must be a non-empty list of numbers >= 0, "
                               f"got {values!r}")
    if np.any(np.diff(arr) <= 0):
        raise InvalidParameter(f"envelope grid {name} must be strictly increasing, got {values!r}")
    arr.setflags(write=False)
    return arr


def environment(stiffness: float) -> str:
    """'in free space' or 'against a 5 kN/m surface'."""
    return "in free space" if stiffness <= 0 else f"against a {stiffness / 1e3:g} kN/m surface"


@dataclass(frozen=True, eq=False)
class AxisEnvelope:
    """The sweep of one axis.

    Attributes:
        axis: "x", "y" or "z".
        D_d, Lambda_b, Lambda_a: grid values [N s/m], [s], [1/s] (increasing).
        stiffness: environments swept [N/m] (0 = free space).
        verdict: worst verdict per (environment, D_d, Lambda_b, Lambda_a).
    """

    axis: str
    D_d: np.ndarray
    Lambda_b: np.ndarray
    Lambda_a: np.ndarray
    stiffness: np.ndarray
    verdict: np.ndarray

    @classmethod
    def from_dict(cls, axis: str, data: dict) -> "AxisEnvelope":
        try:
            grids = [_grid(n, data[n]) for n in ("D_d", "Lambda_b", "Lambda_a", "stiffness")]
            verdict = np.array(data["verdict"], dtype=object)
        except KeyError as exc:
            raise InvalidParameter(f"envelope axis {axis!r} lacks {exc}") from None
        shape = (len(grids[3]), len(grids[0]), len(grids[1]), len(grids[2]))
        if verdict.shape != shape:
            raise InvalidParameter(f"envelope axis {axis!r}: verdict has shape {verdict.shape}, "
                                   f"expected {shape} (stiffness, D_d, Lambda_b, Lambda_a)")
        bad = set(verdict.ravel()) - set(VERDICTS)
        if bad:
            raise InvalidParameter(f"envelope axis {axis!r}: unknown verdicts {sorted(bad)}; "
                                   f"known: {VERDICTS}")
        if grids[0][0] <= 0:
            raise InvalidParameter(f"envelope axis {axis!r}: D_d values must be > 0")
        return cls(axis, *grids, verdict)

    def ratios(self, params: AdmittanceParameters) -> tuple[float, float, float]:
        i = AXES.index(self.axis)
        return (float(params.D_d[i]), float(params.Lambda_b[i]), float(params.Lambda_a[i]))


def _bracket(grid: np.ndarray, x: float) -> list[int] | None:
    """Indices of the grid values around ``x`` (one if on a node); None outside."""
    near = np.flatnonzero(np.abs(grid - x) <= _ON_NODE * max(abs(x), 1e-12))
    if near.size:
        return [int(near[0])]
    j = int(np.searchsorted(grid, x))
    if j == 0 or j == len(grid):
        return None
    return [j - 1, j]


@dataclass(frozen=True)
class EnvelopeVerdict:
    """What the envelope says about one admittance.

    Attributes:
        accepted: whether the controller takes it.
        reason: why not ("" when accepted), naming the quantity and the
            sweep's finding, e.g. "M_d/D_d = 0.3 s on z: limit cycle against
            a 5 kN/m surface in the sweep (...)".
        axis: the axis the reason is about (None when accepted).
    """

    accepted: bool
    reason: str = ""
    axis: str | None = None


@dataclass(frozen=True)
class EnvelopeMap:
    """Everything needed to draw one axis's map with the current point on it.

    Attributes:
        axis: the axis.
        D_d, Lambda_b, Lambda_a, stiffness: the grid (see ``AxisEnvelope``).
        verdict: worst verdict per (environment, D_d, Lambda_b, Lambda_a).
        admissible: per (D_d, Lambda_b, Lambda_a), stable in every
            environment up to the design stiffness.
        design_stiffness: that stiffness [N/m].
        point: the current (D_d, Lambda_b, Lambda_a) on this axis.
        current: the envelope's verdict on the whole admittance.
    """

    axis: str
    D_d: np.ndarray
    Lambda_b: np.ndarray
    Lambda_a: np.ndarray
    stiffness: np.ndarray
    verdict: np.ndarray
    admissible: np.ndarray
    design_stiffness: float
    point: tuple[float, float, float]
    current: EnvelopeVerdict


@dataclass(frozen=True, eq=False)
class AdmittanceEnvelope:
    """The measured envelope (module docstring); ``check`` is what the controller calls.

    Attributes:
        axes: axis name -> ``AxisEnvelope``.
        design_stiffness: surfaces up to this stiffness must be stable [N/m].
        source: how it was made (the command), for messages and the README.
        refusals: ``EnvelopeRefusal`` boxes refused beside the grid (``with_refusals``).
    """

    axes: dict
    design_stiffness: float
    source: str = ""
    refusals: tuple = ()

    @classmethod
    def from_dict(cls, data: dict) -> "AdmittanceEnvelope":
        if not isinstance(data, dict) or not isinstance(data.get("axes"), dict) or not data["axes"]:
            raise InvalidParameter("an envelope must be a mapping with a non-empty 'axes' mapping")
        unknown = sorted(set(data["axes"]) - set(AXES))
        if unknown:
            raise InvalidParameter(f"envelope axes {unknown} unknown; known: {AXES}")
        try:
            design = float(data["design_stiffness"])
        except (KeyError, TypeError, ValueError):
            raise InvalidParameter("an envelope needs a numeric 'design_stiffness' [N/m]") from None
        if not np.isfinite(design) or design < 0:
            raise InvalidParameter(f"design_stiffness must be finite and >= 0, got {design}")
        axes = {a: AxisEnvelope.from_dict(a, d) for a, d in data["axes"].items()}
        for a in axes.values():
            if not np.any(a.stiffness <= design) or a.stiffness[0] != 0.0:
                raise InvalidParameter(f"envelope axis {a.axis!r} must include free space (0 N/m)")
        return cls(axes, design, str(data.get("command", "")))

    def with_refusals(self, refusals) -> "AdmittanceEnvelope":
        """This envelope with ``refusals`` (``EnvelopeRefusal``) added: on an axis it covers
        they refuse beside its grid, on another beside that axis's hand-set limits."""
        refusals = tuple(refusals)
        for r in refusals:
            if not isinstance(r, EnvelopeRefusal):
                raise InvalidParameter(f"expected EnvelopeRefusal, got {type(r).__name__}")
        return replace(self, refusals=self.refusals + refusals)

    def refused_nodes(self, axis: str) -> np.ndarray:
        """Per (D_d, Lambda_b, Lambda_a) node of ``axis``: inside one of ``refusals``."""
        env = self.axes[axis]
        out = np.zeros((len(env.D_d), len(env.Lambda_b), len(env.Lambda_a)), dtype=bool)
        for r in (r for r in self.refusals if r.axis == axis):
            for node in itertools.product(*(range(n) for n in out.shape)):
                out[node] |= r.refuses(tuple(float(g[i]) for g, i
                                             in zip((env.D_d, env.Lambda_b, env.Lambda_a), node)))
        return out

    @property
    def covers(self) -> tuple[str, ...]:
        """The axes this envelope judges."""
        return tuple(a for a in AXES if a in self.axes)

    def admissible(self, axis: str) -> np.ndarray:
        """Per (D_d, Lambda_b, Lambda_a): stable in every environment up to the design stiffness."""
        env = self.axes[axis]
        use = env.stiffness <= self.design_stiffness
        return np.all(env.verdict[use] == "stable", axis=0) & ~self.refused_nodes(axis)

    def verdict(self, params: AdmittanceParameters) -> EnvelopeVerdict:
        """Accepted, or the first axis's reason for refusing (module docstring)."""
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
        for axis in self.covers:
            reason = self._refusal(self.axes[axis], params)
            if reason:
                return EnvelopeVerdict(False, reason, axis)
        for r in self.refusals:
            i = AXES.index(r.axis)
            point = (float(params.D_d[i]), float(params.Lambda_b[i]), float(params.Lambda_a[i]))
            if r.refuses(point):
                return EnvelopeVerdict(False, r.message(point), r.axis)
        return EnvelopeVerdict(True)

    def check(self, params: AdmittanceParameters) -> None:
        """Raise ``RefusedCommand`` with the reason if ``params`` is outside the envelope."""
        v = self.verdict(params)
        if not v.accepted:
            raise RefusedCommand(v.reason)

    def map_data(self, params: AdmittanceParameters, axis: str = "z") -> EnvelopeMap:
        """The map of ``axis`` and where ``params`` sits on it (for a dashboard plot)."""
        if axis not in self.axes:
            raise InvalidParameter(f"the envelope has no axis {axis!r}; it has {self.covers}")
        env = self.axes[axis]
        return EnvelopeMap(axis, env.D_d, env.Lambda_b, env.Lambda_a, env.stiffness, env.verdict,
                           self.admissible(axis), self.design_stiffness, env.ratios(params),
                           self.verdict(params))

    def _refusal(self, env: AxisEnvelope, params: AdmittanceParameters) -> str:
        point = env.ratios(params)
        grids = (env.D_d, env.Lambda_b, env.Lambda_a)
        brackets = []
        for (name, unit), grid, x in zip(COORDINATES, grids, point):
            b = _bracket(grid, x)
            if b is None:
                return (f"{name} = {x:.4g} {unit} on {env.axis} is outside the swept range "
                        f"{grid[0]:g}-{grid[-1]:g} {unit} (the sweep measured nothing there)")
            brackets.append(b)
        use = np.flatnonzero(env.stiffness <= self.design_stiffness)
        failures = []  # (severity, stiffness index, node, verdict, stiffness)
        for node in itertools.product(*brackets):
            for ik in use:
                v = env.verdict[(ik, *node)]
                if v != "stable":
                    failures.append((VERDICTS.index(v), int(ik), node, v, env.stiffness[ik]))
                    break
        if not failures:
            return ""
        # Name the coordinate that separates the failing nodes from the stable ones.
        failing = {f[2] for f in failures}
        stable = set(itertools.product(*brackets)) - failing
        culprit = None
        for c in (1, 2, 0):
            values = {n[c] for n in failing}
            if len(values) == 1 and any(n[c] not in values for n in stable):
                culprit = c
                break
        # Report the failure in the softest environment (the most telling), the worst there.
        _, _, node, v, k = min(failures, key=lambda f: (f[1], -f[0]))
        where = ", ".join(f"{name} = {g[i]:g} {unit}" for (name, unit), g, i
                          in zip(COORDINATES, grids, node))
        if culprit is None:
            lead = ", ".join(f"{name} = {x:.4g} {unit}" for (name, unit), x
                             in zip(COORDINATES, point))
        else:
            name, unit = COORDINATES[culprit]
            lead = f"{name} = {point[culprit]:.4g} {unit}"
        return (f"{lead} on {env.axis}: {v.replace('_', ' ')} {environment(k)} in the sweep "
                f"(grid point {where})")


def load_envelope(path: str | Path) -> AdmittanceEnvelope:
    """Read an envelope JSON file (as written by ``vdc-lab sweep envelope``)."""
    return AdmittanceEnvelope.from_dict(read_json_file(path, "the envelope"))


__all__ = ["VERDICTS", "VERDICT_COLOURS", "AdmittanceEnvelope", "AxisEnvelope", "EnvelopeMap",
           "EnvelopeVerdict", "environment", "load_envelope"]
