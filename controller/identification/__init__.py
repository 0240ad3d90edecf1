"""Least-squares identification: joint friction, inertial parameters, admittance.

* :mod:`.friction` — the fixed link-side friction the momentum observer
  subtracts (eq. 8, footnote 2);
* :mod:`.inertial` — inertial parameters, regularised toward the nominal
  model, optionally fitted together with the friction;
* :mod:`.pseudo_inertia` — physical consistency of a body's parameters (its
  pseudo-inertia positive definite) and their log-Cholesky parameters;
  :mod:`.consistent_fit` solves the inertial fit over physical bodies only;
* :mod:`.admittance` — M, D, K of one axis from a recorded motion (eq. 18,
  Table 3).

Pure numpy/scipy + pinocchio; the data come from ``app/identification/``
and the experiments.
"""

from ._checks import N_BODY_PARAMETERS
from .admittance import identify_admittance, identify_admittance_tracking
from .friction import identify_friction
from .inertial import (
    DynamicsFit,
    DynamicsLeastSquares,
    identify_dynamics,
    identify_inertial_parameters,
    model_with_parameters,
    nominal_parameters,
    regressor_rows,
)
from .pseudo_inertia import (
    check_physical,
    inertia_defects,
    log_cholesky,
    parameters_from_log_cholesky,
    physically_consistent,
    pseudo_inertia,
)

__all__ = [
    "check_physical", "inertia_defects", "log_cholesky", "parameters_from_log_cholesky",
    "pseudo_inertia", "DynamicsFit", "DynamicsLeastSquares", "N_BODY_PARAMETERS", "identify_admittance",
    "identify_admittance_tracking", "identify_dynamics", "identify_friction",
    "identify_inertial_parameters", "model_with_parameters", "nominal_parameters",
    "physically_consistent", "regressor_rows",
]
