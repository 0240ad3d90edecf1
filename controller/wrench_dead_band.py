"""A dead band on an estimated external wrench: read as zero while it stays within its noise at rest.

An admittance driven by an estimate moves the arm by the estimate's error
too: nobody pushing, the momentum observer's error at rest still reaches the
virtual mass (and, with the wrench compensated, the motors). The band gates
it: a first-order low-pass of the force (moment) with cut-off ``cutoff_hz``
gives a level ``r``, the norm of the filtered force (moment); the wrench
passes scaled by the smoothstep ``s(u) = 3u^2 - 2u^3`` of ``u = (r - d) / d``
clipped to [0, 1], with ``d`` the force (moment) threshold. So below ``d`` the
force reads zero, above ``2 d`` it passes whole (a push's static force is
rendered unchanged), and in between it grows continuously. The gate is
decided on the filtered level, so a noise spike alone does not open it; the
wrench passed is the unfiltered one, so an open gate adds no lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .validation import finite_number


@dataclass(frozen=True)
class WrenchDeadBandParameters:
    """The band's thresholds and the cut-off of the level it is decided on.

    Attributes:
        force: force threshold ``d`` [N], > 0: the filtered force's norm
            below it reads zero, above twice it passes whole.
        moment: moment threshold [N m], > 0, the same for the moment.
        cutoff_hz: cut-off of the first-order low-pass of the level [Hz], in (0, 500).
    """

    force: float
    moment: float
    cutoff_hz: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", finite_number(
            self.force, "dead band force threshold [N]", 0.0, None, low_open=True))
        object.__setattr__(self, "moment", finite_number(
            self.moment, "dead band moment threshold [N m]", 0.0, None, low_open=True))
        object.__setattr__(self, "cutoff_hz", finite_number(
            self.cutoff_hz, "dead band cut-off [Hz]", 0.0, 500.0, low_open=True, high_open=True))


def _gate(level: float, threshold: float) -> float:
    u = min(max((level - threshold) / threshold, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


class WrenchDeadBand:
    """The band of ``params`` (module docstring) at the tick ``dt`` [s]."""

    def __init__(self, params: WrenchDeadBandParameters, dt: float = 1e-3) -> None:
        self.params = params
        self._alpha = math.exp(-2.0 * math.pi * params.cutoff_hz * dt)
        self._level = np.zeros(6)
        self._out = np.zeros(6)
        self.gates = (0.0, 0.0)  # the last tick's (force, moment) scale [-]

    def reset(self) -> None:
        """Back to a zero level (nobody pushing)."""
        self._level[:] = 0.0
        self.gates = (0.0, 0.0)

    def apply(self, wrench: np.ndarray) -> np.ndarray:
        """``wrench`` (6,) [N, N m] through the band (a new array)."""
        level = self._level
        level *= self._alpha
        level += (1.0 - self._alpha) * wrench
        p = self.params
        gf = _gate(math.sqrt(level[0] ** 2 + level[1] ** 2 + level[2] ** 2), p.force)
        gm = _gate(math.sqrt(level[3] ** 2 + level[4] ** 2 + level[5] ** 2), p.moment)
        out = self._out
        out[:3] = wrench[:3] * gf
        out[3:] = wrench[3:] * gm
        self.gates = (gf, gm)
        return out.copy()


__all__ = ["WrenchDeadBand", "WrenchDeadBandParameters"]
