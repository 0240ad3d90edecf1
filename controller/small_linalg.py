"""Compiled Cholesky factorisation and solve for the small SPD systems of one tick.

``J J^T`` (6x6) appears in the observer's eq. (17) and in the redundancy
resolution of eq. (35).  LAPACK through numpy/scipy costs 2-10 us per call
at this size, mostly call overhead; these loops cost well under 1 us and,
called from other compiled kernels, nothing extra.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def gram(jac, a) -> None:
    """``a[:] = jac jac^T`` for a (rows, cols) ``jac`` and (rows, rows) ``a``."""
    rows, cols = jac.shape
    for i in range(rows):
        for j in range(i + 1):
            acc = 0.0
            for k in range(cols):
                acc += jac[i, k] * jac[j, k]
            a[i, j] = acc
            a[j, i] = acc


@njit(cache=True)
def cholesky_factor(a, low) -> bool:
    """Lower ``low`` with ``a = low low^T`` for symmetric ``a`` (only its lower
    triangle is read; ``low`` may be ``a``).  Returns False, ``low``
    undefined, if ``a`` is not positive definite."""
    n = a.shape[0]
    for j in range(n):
        d = a[j, j]
        for k in range(j):
            d -= low[j, k] * low[j, k]
        if not d > 0.0:
            return False
        ljj = math.sqrt(d)
        low[j, j] = ljj
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            low[i, j] = s / ljj
        for i in range(j):
            low[i, j] = 0.0
    return True


@njit(cache=True)
def cholesky_solve(low, b, x) -> None:
    """``x = (low low^T)^-1 b`` for a vector ``b`` (``x`` may be ``b``)."""
    n = low.shape[0]
    for i in range(n):  # low y = b
        s = b[i]
        for k in range(i):
            s -= low[i, k] * x[k]
        x[i] = s / low[i, i]
    for i in range(n - 1, -1, -1):  # low^T x = y
        s = x[i]
        for k in range(i + 1, n):
            s -= low[k, i] * x[k]
        x[i] = s / low[i, i]


@njit(cache=True)
def cholesky_det(low) -> float:
    """``det(a) = prod(diag(low))^2``."""
    d = 1.0
    for i in range(low.shape[0]):
        d *= low[i, i]
    return d * d
