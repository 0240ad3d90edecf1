"""Checked inputs of the controller's tick: shapes, finiteness, read-only views.

The 1 kHz tick validates its vectors with one reduction over all of them
(``checked_inputs``) and names the first bad one only when that fails.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidParameter


def checked_state(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise InvalidParameter(f"{name} must have shape ({n},), got {arr.shape}")
    # One reduction instead of isfinite + all: NaN and inf propagate into the sum.
    if not math.isfinite(arr.sum()):
        raise InvalidParameter(f"{name} must be finite, got {arr}")
    return arr


def checked_inputs(specs) -> list[np.ndarray]:
    """Shape-check every ``(name, value, n)`` and test finiteness once for all."""
    arrays = []
    for name, value, n in specs:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (n,):
            raise InvalidParameter(f"{name} must have shape ({n},), got {arr.shape}")
        arrays.append(arr)
    if not math.isfinite(np.concatenate(arrays).sum()):
        for (name, _, n), arr in zip(specs, arrays):
            checked_state(name, arr, n)
    return arrays


def readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (for properties that expose internal state)."""
    v = a.view()
    v.flags.writeable = False
    return v
