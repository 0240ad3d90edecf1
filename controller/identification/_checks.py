"""Input checks shared by the identification routines (sample arrays, smoothing)."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidParameter
from ..observer import SIGN_SHAPES


def _samples(name: str, value, n_cols: int | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if n_cols is None:
        if arr.ndim != 1:
            raise InvalidParameter(f"{name} must be one-dimensional, got shape {arr.shape}")
    elif arr.ndim != 2 or arr.shape[1] != n_cols:
        raise InvalidParameter(f"{name} must have shape (N, {n_cols}), got {arr.shape}")
    if arr.shape[0] < 3:
        raise InvalidParameter(f"{name} needs at least 3 samples, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} contains NaN or inf")
    return arr


def _same_length(**arrays: np.ndarray) -> None:
    lengths = {k: v.shape[0] for k, v in arrays.items()}
    if len(set(lengths.values())) != 1:
        raise InvalidParameter(f"all inputs need the same number of samples, got {lengths}")


def _positive(name: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0):
        raise InvalidParameter(f"{name} must be positive and finite, got {value!r}")
    return float(value)


def _smoothing(value, n: int) -> np.ndarray:
    """Sign smoothing v_s [rad/s] as an (n,) array (a number means all joints)."""
    vs = np.asarray(value, dtype=float)
    if vs.ndim == 0:
        vs = np.full(n, float(vs))
    if vs.shape != (n,) or not (np.all(np.isfinite(vs)) and np.all(vs > 0)):
        raise InvalidParameter(
            f"smoothing_velocity must be positive, a number or shape ({n},), got {value!r}"
        )
    return np.array(vs)


N_BODY_PARAMETERS = 10


def _check_shape(shape: str) -> None:
    if shape not in SIGN_SHAPES:
        raise InvalidParameter(f"sign_shape must be one of {SIGN_SHAPES}, got {shape!r}")


def _compact(vs: np.ndarray):
    return float(vs[0]) if np.all(vs == vs[0]) else vs
