"""Joint position limits of the arm, read from its URDF through the pinocchio model.

Contract
    :func:`position_limits` returns the lower and upper limit of every joint
    [rad], with -inf/+inf for the URDF's continuous joints (``controller.model``
    turns them into revolute joints with +-4 pi limits, so that pinocchio keeps
    one coordinate per joint; a range wider than a full turn marks them).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

#: A joint whose range exceeds this is continuous [rad].
CONTINUOUS_RANGE = 2.0 * np.pi


def position_limits(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) position limits (nq,) [rad]; +-inf for continuous joints."""
    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    continuous = upper - lower > CONTINUOUS_RANGE
    lower[continuous] = -np.inf
    upper[continuous] = np.inf
    return lower, upper


def limited_joints(model: pin.Model) -> tuple[int, ...]:
    """1-based numbers of the joints with finite position limits."""
    lower, upper = position_limits(model)
    return tuple(int(i) + 1 for i in np.flatnonzero(np.isfinite(lower) & np.isfinite(upper)))


__all__ = ["CONTINUOUS_RANGE", "limited_joints", "position_limits"]
