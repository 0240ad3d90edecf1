"""Physical consistency of rigid-body inertial parameters: the pseudo-inertia.

A body's 10 dynamic parameters ``pi = [m, h, I_origin]`` (pinocchio's order,
``h = m c``) are those of a rigid body (some density on some region) iff its
4x4 pseudo-inertia ``J = [[Sigma, h], [h^T, m]]``, ``Sigma = tr(I)/2 1 - I``,
is positive definite (Wensing, Kim and Slotine, "Linear matrix inequalities
for physically consistent inertial parameter identification", IEEE RA-L
2017): ``m > 0`` and the principal moments about the centre of mass satisfy
the strict triangle inequalities (each less than the sum of the other two,
hence each positive).

The log-Cholesky parameters ``theta`` (Rucker and Wensing, "Smooth
parameterization of rigid-body inertia", IEEE RA-L 2022) map every vector of
R^10 to a positive definite ``J = U U^T``, ``U = e^alpha [[e^d1, s12, s13, t1],
[0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]]``, and back; pinocchio's
``LogCholeskyParameters`` orders them ``(alpha, d1, d2, d3, s12, s23, s13,
t1, t2, t3)``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InvalidParameter
from ._checks import N_BODY_PARAMETERS


def _bodies(pi) -> np.ndarray:
    pi = np.atleast_2d(np.asarray(pi, dtype=float))
    if pi.ndim != 2 or pi.shape[1] != N_BODY_PARAMETERS:
        raise InvalidParameter(f"inertial parameters must have shape (n, 10), got {pi.shape}")
    if not np.all(np.isfinite(pi)):
        raise InvalidParameter("inertial parameters contain NaN or inf")
    return pi


def pseudo_inertia(p: np.ndarray) -> np.ndarray:
    """The 4x4 pseudo-inertia ``[[Sigma, h], [h^T, m]]`` [kg, kg m, kg m^2] of one body's
    10 dynamic parameters (pinocchio's order)."""
    return pin.PseudoInertia.FromDynamicParameters(np.asarray(p, dtype=float)).toMatrix()


def physically_consistent(pi) -> np.ndarray:
    """Per body (rows of ``pi``, (n, 10)): True when its pseudo-inertia is positive definite."""
    return np.array([np.linalg.eigvalsh(pseudo_inertia(p))[0] > 0.0 for p in _bodies(pi)])


def inertia_defects(p) -> list[str]:
    """What makes one body's parameters (10,) non-physical, in words (empty: physical)."""
    p = _bodies(p)[0]
    m = p[0]
    if not m > 0.0:
        return [f"mass {m:.4g} kg is not positive"]
    c = p[1:4] / m
    inertia_origin = pin.Inertia.FromDynamicParameters(p)
    moments = np.linalg.eigvalsh(np.asarray(inertia_origin.inertia))
    defects = []
    if moments[0] <= 0.0:
        defects.append(f"principal moment {moments[0]:.4g} kg m^2 about the centre of mass "
                       "is not positive")
    if moments[0] + moments[1] <= moments[2]:
        defects.append(f"principal moments ({', '.join(f'{v:.4g}' for v in moments)}) kg m^2 "
                       f"break the triangle inequality ({moments[0]:.4g} + {moments[1]:.4g} "
                       f"<= {moments[2]:.4g})")
    if not defects and np.linalg.eigvalsh(pseudo_inertia(p))[0] <= 0.0:
        defects.append(f"pseudo-inertia is not positive definite (centre of mass {c} m)")
    return defects


def check_physical(pi, names=None, what: str = "the inertial parameters") -> None:
    """Refuse ``pi`` (n, 10) unless every body is physical (positive definite pseudo-inertia).

    Raises:
        InvalidParameter: naming each failing body (``names[i]``, else its index from 1)
            and what is wrong with it.
    """
    pi = _bodies(pi)
    names = [f"body {i + 1}" for i in range(pi.shape[0])] if names is None else list(names)
    failures = [f"{names[i]}: {'; '.join(d)}" for i, p in enumerate(pi)
                if (d := inertia_defects(p))]
    if failures:
        raise InvalidParameter(f"{what} are not physical ({len(failures)} of {pi.shape[0]} "
                               "bodies): " + " | ".join(failures))


def log_cholesky(pi) -> np.ndarray:
    """The log-Cholesky parameters (n, 10) of physical bodies ``pi`` (n, 10).

    Raises:
        InvalidParameter: a body whose pseudo-inertia is not positive definite.
    """
    pi = _bodies(pi)
    check_physical(pi)
    flip = np.eye(4)[::-1]
    theta = np.empty_like(pi)
    for i, p in enumerate(pi):
        # J = U U^T with U upper triangular: the Cholesky factor of the flipped matrix, flipped.
        u = flip @ np.linalg.cholesky(flip @ pseudo_inertia(p) @ flip) @ flip
        scale = u[3, 3]
        u = u / scale
        theta[i] = [np.log(scale), *np.log(np.diag(u)[:3]), u[0, 1], u[1, 2], u[0, 2], *u[:3, 3]]
    return theta


def parameters_from_log_cholesky(theta) -> tuple[np.ndarray, np.ndarray]:
    """Dynamic parameters (n, 10) of log-Cholesky ``theta`` (n, 10) and the Jacobian
    (n, 10, 10) of each body's parameters with respect to its ``theta``."""
    theta = _bodies(theta)
    pi, jac = np.empty_like(theta), np.empty((theta.shape[0], N_BODY_PARAMETERS,
                                              N_BODY_PARAMETERS))
    for i, t in enumerate(theta):
        lc = pin.LogCholeskyParameters(t)
        pi[i] = lc.toDynamicParameters()
        jac[i] = lc.calculateJacobian()
    return pi, jac


__all__ = ["check_physical", "inertia_defects", "log_cholesky", "parameters_from_log_cholesky",
           "physically_consistent", "pseudo_inertia"]
