"""The regularised least squares of ``DynamicsLeastSquares`` over physical bodies only.

The inertial parameters are written as ``pi(theta)``, each body's log-Cholesky
parameters (``pseudo_inertia``), so every iterate is a rigid body by
construction, and the same cost (data rows and the nominal prior's rows, the
friction bounds) is minimised over ``theta`` and the friction by
``scipy.optimize.least_squares`` (trust region reflective), starting from the
nominal model. The cost is quadratic in ``pi``: it is evaluated on the
triangular factors the linear fit already has (``|A x - b|^2 = |R x - Q^T b|^2
+ const``), so an iteration costs a few small matrix products, not a pass over
the samples.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy import optimize

from .pseudo_inertia import log_cholesky, parameters_from_log_cholesky

#: Stopping tolerances of the solve (relative cost, step and gradient) and its budget.
TOLERANCE = 1e-10
MAX_EVALUATIONS = 2000
#: The thinnest body the solve may reach, relative to the nominal one [-]: its mass
#: at least this share of the nominal body's, and each diagonal entry of its
#: mass-normalised Cholesky factor ``U / sqrt(m)`` (a length: the body's spread
#: along one direction) at least its square root of the nominal one. The log-Cholesky map covers only the interior of
#: the physical set; where the data pull a body to its boundary (a body of no
#: thickness, which unmodelled torques can favour) the unbounded solve runs its
#: logarithms toward -inf and ends on a pseudo-inertia that is singular to
#: rounding. Bounded, the result stays strictly physical.
THINNEST = 0.1


def consistent_solve(
    rmat: np.ndarray, qtb: np.ndarray, qta2: np.ndarray, r2: np.ndarray, qtb2: np.ndarray,
    s1: np.ndarray, pi0: np.ndarray, x2_start: np.ndarray, upper: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, optimize.OptimizeResult]:
    """Minimise ``|rmat (s1 pi(theta)) + qta2 x2 - qtb|^2 + |r2 x2 - qtb2|^2`` with
    ``0 <= x2 <= upper``.

    Args:
        rmat, qtb: the triangular factor of the (column-scaled) inertial block
            and the right-hand side projected on it.
        qta2, r2, qtb2: the friction block projected on the inertial block, and
            the triangular factor and right-hand side of its complement.
        s1: the inertial columns' scaling (``x1 = s1 pi``).
        pi0: the nominal parameters (n, 10), the start (physical).
        x2_start: the scaled friction to start from (clipped into its bounds).
        upper: the scaled friction's upper bounds (``inf``: none).

    Returns:
        The inertial parameters (n, 10) (physical), the scaled friction, and
        scipy's result (``status``, ``nfev``, ``cost``).
    """
    n_bodies = pi0.shape[0]
    n_theta = pi0.size
    m = qta2.shape[1]
    rs = rmat * s1[None, :]

    def unpack(z):
        pi, jac = parameters_from_log_cholesky(z[:n_theta].reshape(n_bodies, 10))
        return pi, jac, z[n_theta:]

    def residual(z):
        pi, _, x2 = unpack(z)
        return np.concatenate([rs @ pi.reshape(-1) + qta2 @ x2 - qtb, r2 @ x2 - qtb2])

    def jacobian(z):
        _, jac, _ = unpack(z)
        top = np.hstack([rs @ scipy.linalg.block_diag(*jac), qta2])
        bottom = np.hstack([np.zeros((r2.shape[0], n_theta)), r2])
        return np.vstack([top, bottom])

    theta0 = log_cholesky(pi0)
    # theta = (alpha, d1, d2, d3, ...): m = e^(2 alpha), U_ii = e^(alpha + d_i).
    floor = np.full(theta0.shape, -np.inf)
    floor[:, 0] = theta0[:, 0] + 0.5 * np.log(THINNEST)
    floor[:, 1:4] = theta0[:, 1:4] + 0.5 * np.log(THINNEST)
    lower = np.concatenate([floor.reshape(-1), np.zeros(m)])
    high = np.concatenate([np.full(n_theta, np.inf), upper])
    z0 = np.concatenate([theta0.reshape(-1), np.clip(x2_start, 0.0, upper)])
    result = optimize.least_squares(residual, z0, jac=jacobian, bounds=(lower, high),
                                    method="trf", ftol=TOLERANCE,
                                    xtol=TOLERANCE, gtol=TOLERANCE, max_nfev=MAX_EVALUATIONS)
    pi, _, x2 = unpack(result.x)
    return pi, x2, result


__all__ = ["MAX_EVALUATIONS", "THINNEST", "TOLERANCE", "consistent_solve"]
