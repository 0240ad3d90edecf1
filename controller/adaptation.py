"""The projection function of parameter adaptation (eqs. 30-33, Zhu 2010).

Continuous time (Definition 2)::

    dP/dt = k s kappa ,  kappa = 0 if (P <= a and s <= 0) or (P >= b and s >= 0),
                         kappa = 1 otherwise                                  (30)

and for every constant ``a <= P_c <= b``::

    (P_c - P) (s - dP/dt / k) <= 0                                             (31)

Discrete time (one control tick ``dt``)
---------------------------------------
``project_update`` takes one explicit Euler step and projects it back onto the
box: ``P+ = clip(P + dt k s, a, b)``.  This never leaves ``[a, b]``, equals
(30) when the step stays inside, stops at a bound when (30) would stop, and
satisfies the discrete form of (31) *at the updated value*::

    (P_c - P+) (s - (P+ - P) / (k dt)) <= 0      for all a <= P_c <= b

(the variational inequality of the Euclidean projection onto a box), which is
what the Lyapunov arguments (46)-(60) need from one step to the next.
``property_31`` evaluates that product so tests and soak runs can check it.
All functions work element-wise on arrays of any shape; ``project_step`` is
the same update compiled (numba) for arrays of one shape, used by
``project_update`` when it can and by the controller's kernels directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import InvalidParameter


def projection_rate(p: np.ndarray, s: np.ndarray, k: np.ndarray, lower: np.ndarray,
                    upper: np.ndarray) -> np.ndarray:
    """``dP/dt`` of eq. (30), element-wise."""
    p = np.asarray(p, dtype=float)
    s = np.asarray(s, dtype=float)
    stop = ((p <= lower) & (s <= 0.0)) | ((p >= upper) & (s >= 0.0))
    return np.where(stop, 0.0, k * s)


@njit(cache=True)
def project_step(theta_hat, s, rho, lower, upper, dt, out) -> None:
    """``out = clip(theta_hat + dt rho s, lower, upper)`` element by element (eqs. 30-33).

    All arrays have one shape; ``out`` may be ``theta_hat``.
    """
    for idx in np.ndindex(theta_hat.shape):
        p = theta_hat[idx] + rho[idx] * s[idx] * dt
        out[idx] = min(max(p, lower[idx]), upper[idx])


@njit(cache=True)
def dead_zone(e: float, width: float) -> float:
    """``sign(e) max(|e| - width, 0)``: the error beyond a band of ``width`` (robust adaptation)."""
    if e > width:
        return e - width
    if e < -width:
        return e + width
    return 0.0


def _same_shape_arrays(shape, arrays) -> bool:
    for a in arrays:
        if type(a) is not np.ndarray or a.shape != shape or a.dtype.char != "d":
            return False
    return True


def project_update(theta_hat: np.ndarray, s: np.ndarray, rho: np.ndarray, lower: np.ndarray,
                   upper: np.ndarray, dt: float, out: np.ndarray | None = None) -> np.ndarray:
    """One tick of the projection function: ``clip(theta + dt rho s, lower, upper)``.

    Args:
        theta_hat: current estimates (any shape).
        s: adaptation signals of eqs. (32), (40) (same shape).
        rho: update gains ``rho >= 0`` (broadcastable; 0 freezes an entry).
        lower, upper: bounds (broadcastable), ``lower <= upper``.
        dt: time step [s].
        out: optional output buffer (may be ``theta_hat`` for an in-place update).

    Returns:
        The updated estimates, always inside ``[lower, upper]``.
    """
    if out is None:
        out = np.empty(np.shape(theta_hat))
    if _same_shape_arrays(out.shape, (theta_hat, s, rho, lower, upper, out)):
        project_step(theta_hat, s, rho, lower, upper, float(dt), out)
        return out
    step = np.multiply(rho, s)
    step *= dt
    np.add(theta_hat, step, out=out)  # safe when out is theta_hat
    np.clip(out, lower, upper, out=out)
    return out


def property_31(p_c: np.ndarray, p_old: np.ndarray, p_new: np.ndarray, s: np.ndarray,
                rho: np.ndarray, dt: float) -> np.ndarray:
    """``(P_c - P+) (s - (P+ - P) / (rho dt))``: must be <= 0 (eq. 31, discrete)."""
    rate = (np.asarray(p_new) - np.asarray(p_old)) / dt
    return (np.asarray(p_c) - p_new) * (np.asarray(s) - rate / rho)


def _as_array(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if shape is not None and arr.shape != shape:
        raise InvalidParameter(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be finite, got {arr}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class ParameterBounds:
    """Box bounds ``[lower, upper]`` of adapted parameters (eq. 33).

    Attributes:
        lower: lower bounds (units of the parameters).
        upper: upper bounds, same shape, ``upper >= lower``.
    """

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        lower = _as_array("lower", self.lower)
        upper = _as_array("upper", self.upper, lower.shape)
        if np.any(upper < lower):
            raise InvalidParameter(f"upper must be >= lower everywhere, got lower={lower}, upper={upper}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @classmethod
    def around(cls, nominal: np.ndarray, fraction: float, floor: np.ndarray | float = 0.0
               ) -> "ParameterBounds":
        """``nominal -/+ (fraction |nominal| + floor)``.

        Args:
            nominal: nominal parameter values.
            fraction: relative half-width [-], >= 0.
            floor: absolute half-width added to every entry, so that entries
                whose nominal value is zero can still adapt (units of the
                parameters), >= 0.
        """
        if not (np.isfinite(fraction) and fraction >= 0):
            raise InvalidParameter(f"fraction must be finite and >= 0, got {fraction}")
        floor_arr = np.asarray(floor, dtype=float)
        if not np.all(np.isfinite(floor_arr)) or np.any(floor_arr < 0):
            raise InvalidParameter(f"floor must be finite and >= 0, got {floor}")
        nominal = np.asarray(nominal, dtype=float)
        half = fraction * np.abs(nominal) + floor_arr
        return cls(nominal - half, nominal + half)

    def contains(self, theta: np.ndarray, tol: float = 0.0) -> bool:
        """True if every entry of ``theta`` is inside the box (up to ``tol``)."""
        theta = np.asarray(theta, dtype=float)
        return bool(np.all(theta >= self.lower - tol) and np.all(theta <= self.upper + tol))


@dataclass(frozen=True)
class AdaptationGains:
    """Update gains ``rho`` of the projection function (eqs. 33, 41).

    Attributes:
        rho: one gain per parameter, ``>= 0`` (the paper requires > 0; 0 is
            allowed here and freezes that parameter). Units: [parameter^2 /
            (signal s)] so that ``rho s dt`` has the parameter's unit.
    """

    rho: np.ndarray

    def __post_init__(self) -> None:
        rho = _as_array("rho", self.rho)
        if np.any(rho < 0):
            raise InvalidParameter(f"rho must be >= 0, got {rho}")
        object.__setattr__(self, "rho", rho)
