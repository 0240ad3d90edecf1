"""Adaptation rates of the inertial, friction and stiffness estimates (eqs. 32, 33, 41)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..flexible_joint import FRICTION_REGRESSORS
from ..validation import choice
from ..robot import load_robot
from ._group import JOINTS as N
from ._group import SettingsGroup, default_array

_GEN3 = load_robot("gen3")


@dataclass(frozen=True, eq=False)
class AdaptationRates(SettingsGroup):
    """``VdcGains.adaptation``: how fast each estimate adapts; 0 freezes it.

    Arrays may be given as scalars (broadcast) or in the shape shown.

    Attributes:
        rho_link, rho_object: adaptation rates of the 13 inertial parameters
            of the links and of the object (``rho = rate * half_width^2``,
            eqs. 32-33) [1/(J s)]-like, >= 0.
        rho_a: gains of ``theta_a = [f_vq, f_cq]`` (2,) (eq. 41).
        rho_b: gains of ``theta_b = [I_m, f_vphi, f_cphi]`` (3,) (eq. 41).
            Slow on purpose: with 10x these rates the motor-side estimates
            chased the spring transients in contact and the arm chattered at
            ~40 Hz.
        rho_kf: gain of ``kf_hat`` (eq. 41) [N m/rad per s and unit of s_kf].
        kf_position_weight: ``lambda`` [1/s] of the deflection term of
            ``s_kf`` (``controller.flexible_joint``; 0 = eq. 40).
        kf_velocity_weight: ``w`` [-] of eq. 40's velocity-error term of
            ``s_kf`` (1 = the paper's). Off by default: its integral gains
            the area of every load cycle in which the measured torque lags
            ``tau_tid``, and drove ``kf_hat`` to its bounds under random use.
        kf_dead_zone: ``D`` of the deflection term (n,) [N m]: a bound of
            what the torque sensor and encoders get wrong independently of
            ``k_f`` (``controller.stiffness_adaptation``). The default adds
            the assumed sensor's bias bound 0.2, three times its drift 0.02,
            five times its noise 0.05 after the 3 Hz filter, and the encoder
            quantisation times ``k_f`` (half a link and half a motor step:
            0.08 N m on joints 1-4, 0.035 on 5-7), rounded up.
        leakage_a, leakage_b: sigma-modification rates pulling theta_a (2,)
            and theta_b (3,) toward their priors [1/s] (0 = eq. 41); the
            link-side one keeps the friction estimates from drifting in long
            contacts.
        dead_zone_q, dead_zone_phi: dead zones of the link and motor velocity
            errors in the friction adaptation (n,) [rad/s].
        friction_regressor: the velocity the friction regressors read, one of
            ``controller.flexible_joint.FRICTION_REGRESSORS``.
        coulomb_adaptation_speed: the speed [rad/s] below which the link
            Coulomb friction ``f_cq_hat`` does not adapt, >= 0; 0: always
            (eq. 41; ``controller.flexible_joint``, "Coulomb adaptation speed").
    """

    _NAMESPACE = "adaptation"
    _ARRAYS = {"rho_a": ((2,), 0.0, False), "rho_b": ((3,), 0.0, False),
               "leakage_a": ((2,), 0.0, False), "leakage_b": ((3,), 0.0, False),
               "dead_zone_q": ((N,), 0.0, False), "dead_zone_phi": ((N,), 0.0, False),
               "kf_dead_zone": ((N,), 0.0, False)}
    _NUMBERS = {"rho_link": (0.0, False), "rho_object": (0.0, False), "rho_kf": (0.0, False),
                "kf_position_weight": (0.0, False), "kf_velocity_weight": (0.0, False),
                "coulomb_adaptation_speed": (0.0, False)}

    rho_link: float = 0.5
    rho_object: float = 0.5
    rho_a: np.ndarray = default_array([200.0, 100.0])
    rho_b: np.ndarray = default_array([0.2, 20.0, 10.0])
    rho_kf: float = 3e8
    kf_position_weight: float = 20.0
    kf_velocity_weight: float = 0.0
    kf_dead_zone: np.ndarray = default_array(_GEN3.gains["kf_dead_zone"])
    leakage_a: np.ndarray = default_array([0.2, 0.2])
    leakage_b: np.ndarray = default_array([0.0, 0.0, 0.0])
    dead_zone_q: np.ndarray = default_array([0.0] * _GEN3.n_joints)
    dead_zone_phi: np.ndarray = default_array([0.0] * _GEN3.n_joints)
    friction_regressor: str = "required"
    coulomb_adaptation_speed: float = 0.0

    def _check(self) -> None:
        choice(self.friction_regressor, self.qualified("friction_regressor"), FRICTION_REGRESSORS)


__all__ = ["AdaptationRates"]
