"""The entries of a robot description: per joint, the controller's defaults, the
identification's, and the text fields."""

from __future__ import annotations

from types import MappingProxyType

#: Per-joint physical entries: name -> (unit, lower bound, strict).
JOINT_ENTRIES = MappingProxyType({
    "joint_stiffness": ("N m/rad", 0.0, True),
    "rotor_inertia": ("kg m^2", 0.0, True),
    "peak_torque": ("N m", 0.0, True),
    "continuous_torque": ("N m", 0.0, True),
    "hard_torque_limit": ("N m", 0.0, True),
    "link_viscous": ("N m s/rad", 0.0, False),
    "link_coulomb": ("N m", 0.0, False),
    "motor_viscous": ("N m s/rad", 0.0, False),
    "motor_coulomb": ("N m", 0.0, False),
    "link_stribeck": ("N m", 0.0, False),
    "motor_stribeck": ("N m", 0.0, False),
    "torque_sensor_resolution": ("N m", 0.0, False),
})
#: Controller defaults per joint: name -> (columns or None, lower bound, strict).
GAIN_ENTRIES = MappingProxyType({
    "k_vq": (None, 0.0, False),
    "k_vphi": (None, 0.0, False),
    "k_pphi": (None, 0.0, False),
    "kf_dead_zone": (None, 0.0, False),
    "theta_a0": (2, 0.0, False),
    "theta_b0": (3, 0.0, False),
    "theta_b_max": (3, 0.0, False),
})
#: The identification's tracker and excitation per joint: name -> (unit, lower bound).
IDENTIFICATION_ENTRIES = MappingProxyType({
    "pd_stiffness": ("N m/rad", 0.0),
    "pd_damping": ("N m s/rad", 0.0),
    "excitation_amplitude": ("rad", 0.0),
})
#: Optional settings of the tick's filters an arm may change from
#: ``controller.gains.FilterSettings``' defaults: name -> (unit, lower bound, upper bound).
FILTER_ENTRIES = MappingProxyType({
    "tau_derivative_cutoff_hz": ("Hz", 0.0, 500.0),
})
#: Optional adaptation rates an arm may change from ``controller.gains.AdaptationRates``'
#: defaults (eq. 41's gains, one per regressor column, 0 freezes that estimate at its
#: prior): name -> (what the columns are, shape).
ADAPTATION_ENTRIES = MappingProxyType({
    "rho_a": ("gains of theta_a = [f_vq, f_cq]", (2,)),
    "rho_b": ("gains of theta_b = [I_m, f_vphi, f_cphi]", (3,)),
})
_TEXT = ("name", "title", "base_link", "flange_link")
