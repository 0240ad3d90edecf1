"""Desired tool trajectories x_d(t) used by the experiments and the dashboard."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.validation import finite_number, finite_vector, positive_number


@dataclass(frozen=True)
class SineTrajectory:
    """Section 5.3 path: ``x_d(t) = x0 + [0, a_y sin(pi t / 5), a_z sin(2 pi t / 5)]``.

    Attributes:
        x0: start point, world [m].
        amplitude_y: [m] (paper: 0.1).
        amplitude_z: [m] (paper: 0.08).
        period: period of the y motion [s] (paper: 10); z runs twice as fast.
    """

    x0: tuple[float, float, float]
    amplitude_y: float = 0.1
    amplitude_z: float = 0.08
    period: float = 10.0

    def __post_init__(self) -> None:
        x0 = finite_vector(self.x0, "trajectory x0 [m]", 3)
        object.__setattr__(self, "x0", tuple(float(v) for v in x0))
        for name in ("amplitude_y", "amplitude_z"):
            object.__setattr__(self, name, finite_number(getattr(self, name), f"{name} [m]"))
        object.__setattr__(self, "period", positive_number(self.period, "period [s]"))

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [m], velocity [m/s] and acceleration [m/s^2] at time ``t`` [s]."""
        wy = 2.0 * np.pi / self.period
        wz = 2.0 * wy
        sy, cy = np.sin(wy * t), np.cos(wy * t)
        sz, cz = np.sin(wz * t), np.cos(wz * t)
        x = np.array(self.x0, dtype=float)
        x[1] += self.amplitude_y * sy
        x[2] += self.amplitude_z * sz
        v = np.array([0.0, self.amplitude_y * wy * cy, self.amplitude_z * wz * cz])
        a = np.array([0.0, -self.amplitude_y * wy * wy * sy, -self.amplitude_z * wz * wz * sz])
        return x, v, a

    def points(self, n: int = 200) -> np.ndarray:
        """``n`` points along one full period, for drawing [m]."""
        ts = np.linspace(0.0, self.period, n)
        return np.array([self.sample(t)[0] for t in ts])
