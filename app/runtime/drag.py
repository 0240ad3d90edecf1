"""The human hand of the dashboard: a spring from the drag gizmo to the tool {E},
and the ramp of its force to zero after a release."""

from __future__ import annotations

import numpy as np


class HumanDrag:
    """The human wrench at {E} [N, N m], world axes, from the drag gizmo.

    While a target is set: ``stiffness (target - x) - damping v``, clipped to
    ``max_force`` in norm. After ``release`` the last force ramps linearly to
    zero over ``release_ramp`` [s] of simulated time.

    Args:
        stiffness: spring [N/m]; damping: on the tool velocity [N s/m];
        max_force: norm clip [N]; release_ramp: [s] (validated by ``LoopConfig``).
    """

    def __init__(self, stiffness: float, damping: float, max_force: float,
                 release_ramp: float) -> None:
        self.stiffness = float(stiffness)
        self.damping = float(damping)
        self.max_force = float(max_force)
        self.release_ramp = float(release_ramp)
        self.clear()

    @property
    def dragging(self) -> bool:
        return self.target is not None

    def clear(self) -> None:
        """No target and no release ramp (reset, resume after a fault)."""
        self.target: np.ndarray | None = None
        self._release_force = np.zeros(6)
        self._release_t = -np.inf

    def release(self, t: float, current: np.ndarray) -> None:
        """Let go at simulated time ``t`` [s]; ``current`` is the last human wrench."""
        if self.target is not None:
            self._release_force = np.array(current, dtype=float)
            self._release_t = t
        self.target = None

    def wrench(self, meas) -> np.ndarray:
        """The human wrench for this tick (6,) [N, N m]."""
        if self.target is not None:
            f = self.stiffness * (self.target - meas.tool_position)
            f -= self.damping * meas.tool_velocity[:3]
            norm = np.linalg.norm(f)
            if norm > self.max_force:
                f *= self.max_force / norm
            wrench = np.zeros(6)
            wrench[:3] = f
            return wrench
        s = (meas.t - self._release_t) / self.release_ramp
        if s >= 1.0:
            return np.zeros(6)
        return self._release_force * (1.0 - s)


__all__ = ["HumanDrag"]
