"""Damping ratio and natural frequency of the target admittance, per axis.

For the target dynamics M_d x'' + D_d x' + K_d x = f (eq. 18) along one
axis, with M > 0 and K > 0:

    omega_n = sqrt(K / M)                  natural frequency [rad/s]
    zeta    = D / (2 sqrt(M K))            damping ratio [-]
    D       = 2 zeta sqrt(M K)             the inverse

ζ is undefined where M K = 0 (no spring, or no mass: first order), so a
damping *ratio* cannot be turned into a damping there; those conversions
raise :class:`~controller.errors.InvalidParameter` naming the axis, while
the display helpers return NaN.  Pure numpy; arrays broadcast.  The
round trip D -> ζ -> D uses the same ``2 sqrt(M K)`` both ways, so it is
exact to one unit in the last place.
"""

from __future__ import annotations

import numpy as np

from .errors import InvalidParameter
from .validation import finite_vector

_AXES = "xyz"


def _scale(M, K) -> np.ndarray:
    """2 sqrt(M K) per axis (M, K >= 0)."""
    return 2.0 * np.sqrt(np.asarray(M, float) * np.asarray(K, float))


def natural_frequency(M, K) -> np.ndarray:
    """omega_n = sqrt(K / M) [rad/s] per axis; NaN where M = 0."""
    M, K = np.asarray(M, float), np.asarray(K, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(M > 0, np.sqrt(K / np.where(M > 0, M, 1.0)), np.nan)


def damping_ratio_or_nan(M, D, K) -> np.ndarray:
    """zeta = D / (2 sqrt(M K)) per axis; NaN where M K = 0 (for display)."""
    s = _scale(M, K)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > 0, np.asarray(D, float) / np.where(s > 0, s, 1.0), np.nan)


def _check_defined(M, K, what: str) -> np.ndarray:
    s = _scale(M, K)
    undefined = np.flatnonzero(np.atleast_1d(~(s > 0)))
    if undefined.size:
        axes = ", ".join(_AXES[i] if s.ndim and s.size == 3 else str(i) for i in undefined)
        raise InvalidParameter(
            f"{what}: the damping ratio is undefined where M_d K_d = 0 (axis {axes}: "
            f"M_d = {np.atleast_1d(M)[undefined].tolist()}, K_d = {np.atleast_1d(K)[undefined].tolist()}); "
            "enter D_d there instead, or give that axis a stiffness K_d > 0")
    return s


def damping_ratio(M, D, K) -> np.ndarray:
    """zeta = D / (2 sqrt(M K)) per axis [-]; refuses axes with M K = 0."""
    M = finite_vector(M, "M_d", np.shape(M), low=0.0)
    K = finite_vector(K, "K_d", np.shape(K), low=0.0)
    D = finite_vector(D, "D_d", np.shape(D), low=0.0)
    return np.asarray(D / _check_defined(M, K, "D_d -> zeta"), float)


def damping_from_ratio(zeta, M, K) -> np.ndarray:
    """D = 2 zeta sqrt(M K) per axis [N s/m]; zeta must be finite and > 0,
    and M K > 0 on every axis given."""
    zeta = finite_vector(zeta, "damping ratio zeta", np.shape(zeta), low=0.0, low_open=True)
    M = finite_vector(M, "M_d", np.shape(M), low=0.0)
    K = finite_vector(K, "K_d", np.shape(K), low=0.0)
    return np.asarray(zeta * _check_defined(M, K, "zeta -> D_d"), float)


__all__ = ["damping_from_ratio", "damping_ratio", "damping_ratio_or_nan", "natural_frequency"]
