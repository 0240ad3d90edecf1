"""Initial estimates and bounds of the adapted parameters (eqs. 32, 33, 41)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..robot import load_robot
from ._group import JOINTS as N
from ._group import SettingsGroup, default_array

_GEN3 = load_robot("gen3")

#: Absolute half-width floor of the inertial bounds per theta entry
#: [kg, kg m x3, kg m^2 x9]: lets entries whose nominal value is ~0 adapt.
THETA_FLOOR = np.array([0.05, 5e-3, 5e-3, 5e-3] + [5e-4] * 9)


@dataclass(frozen=True, eq=False)
class PriorsAndBounds(SettingsGroup):
    """``VdcGains.priors``: where each estimate starts and the box it stays in.

    Arrays may be given as scalars (broadcast) or in the shape shown (n: the
    arm's joints; the defaults are the Gen3's, ``VdcGains.for_robot`` another arm's).

    Attributes:
        inertial_bound_fraction: the link and object inertial parameters stay
            within ``theta_nom -/+ (f |theta_nom| + THETA_FLOOR)`` [-].
        theta_a0: initial link-side friction estimates (n, 2) [N m s/rad, N m].
        theta_a_max: upper bounds of theta_a (lower bound 0) (n, 2).
        theta_b0: initial motor-side estimates (n, 3) [kg m^2, N m s/rad, N m].
        theta_b_max: upper bounds of theta_b (n, 3); the rotor inertia
            column must be >= ``rotor_inertia_min``.
        rotor_inertia_min: lower bound of the adapted rotor inertia [kg m^2], > 0.
        kf_nominal: nominal joint stiffness (n,) [N m/rad] (bounds are
            ``kf_nominal (1 -/+ kf_bound_fraction)``).
        kf_initial: initial ``kf_hat`` (n,) [N m/rad].
        kf_bound_fraction: relative half-width of the kf bounds [-], in [0, 1).
    """

    _NAMESPACE = "priors"
    _ARRAYS = {"theta_a0": ((N, 2), 0.0, False), "theta_a_max": ((N, 2), 0.0, False),
               "theta_b0": ((N, 3), 0.0, False), "theta_b_max": ((N, 3), 0.0, False),
               "kf_nominal": ((N,), 0.0, True), "kf_initial": ((N,), 0.0, True)}
    _NUMBERS = {"inertial_bound_fraction": (0.0, False), "rotor_inertia_min": (0.0, True),
                "kf_bound_fraction": (0.0, False)}

    inertial_bound_fraction: float = 0.3
    # Viscous priors inside the bound box, 40 % (link side) and 2 % (motor
    # side) of a Gen3 joint's viscous friction: a joint that barely moves
    # keeps its prior instead of resting on the lower bound 0. The Coulomb
    # estimates start at 0: a Coulomb prior made the arm creep under a
    # constant push. The motor side has no leakage, so its prior is small: a
    # 40 % one drove other robots' estimates to their bounds.
    theta_a0: np.ndarray = default_array(_GEN3.gains["theta_a0"])
    theta_a_max: np.ndarray = default_array([[10.0, 5.0]] * _GEN3.n_joints)
    theta_b0: np.ndarray = default_array(_GEN3.gains["theta_b0"])
    theta_b_max: np.ndarray = default_array(_GEN3.gains["theta_b_max"])
    rotor_inertia_min: float = 0.1
    kf_nominal: np.ndarray = default_array(_GEN3.joint_stiffness)
    kf_initial: np.ndarray = default_array(_GEN3.joint_stiffness)
    kf_bound_fraction: float = 0.5

    def _check(self) -> None:
        if self.kf_bound_fraction >= 1.0:
            raise InvalidParameter(f"{self.qualified('kf_bound_fraction')} must be < 1, "
                                   f"got {self.kf_bound_fraction:g}")
        if np.any(self.theta_b_max[:, 0] < self.rotor_inertia_min):
            raise InvalidParameter(f"{self.qualified('theta_b_max')}[:, 0] (rotor inertia) must "
                                   f"be >= {self.qualified('rotor_inertia_min')} = "
                                   f"{self.rotor_inertia_min:g} kg m^2")


__all__ = ["THETA_FLOOR", "PriorsAndBounds"]
