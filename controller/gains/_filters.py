"""Filters and smoothing inside the tick: differentiators, low-passes, the smooth sign."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidParameter
from ..validation import whole_number
from ._group import SettingsGroup

#: The Nyquist frequency of the 1 kHz tick [Hz]: every cut-off stays below it.
NYQUIST_HZ = 500.0
#: ``wrench_cutoff_hz`` when it is not set [Hz].
DEFAULT_WRENCH_CUTOFF_HZ = 10.0
_CUTOFFS = ("tau_derivative_cutoff_hz", "required_acceleration_cutoff_hz",
            "measured_acceleration_cutoff_hz", "task_acceleration_cutoff_hz", "wrench_cutoff_hz",
            "kf_deflection_cutoff_hz")


@dataclass(frozen=True, eq=False)
class FilterSettings(SettingsGroup):
    """``VdcGains.filters``: cut-offs, orders and time constants of the tick's filters.

    Every cut-off is below the 500 Hz Nyquist frequency of the 1 kHz tick.

    Attributes:
        sign_velocity_scale: velocity scale of the smooth sign of the Coulomb
            regressors [rad/s], > 0.  A trade-off: at 0.01 rad/s the adapted
            Coulomb feed-forward switches like a relay on joints held still in
            long contacts (a ~40 Hz chatter that grows with f_c_hat); 0.05
            removes it but leaves an error in the static f/K_d under a push.
        tau_derivative_cutoff_hz: cut-off of the tau_tid differentiator [Hz] (eq. 39).
        required_acceleration_cutoff_hz: cut-off of the ddq_r differentiator [Hz] (eq. 36).
        measured_acceleration_cutoff_hz: cut-off of the measured ddq
            differentiator (power flows only) [Hz].
        task_acceleration_cutoff_hz: Butterworth cut-off for x_ddot [Hz]
            (section 5.1: 5 Hz).
        task_acceleration_filter_order: its order [-], a whole number >= 1
            (paper: 4; ``controller.hierarchical``).
        wrench_cutoff_hz: cut-off [Hz] of the 2nd-order Butterworth low-pass
            on the wrench ``f_e`` the admittance reads (observer, F/T sensor
            or truth), >= 0; 0: none; None: not set, ``DEFAULT_WRENCH_CUTOFF_HZ``
            unless a rendering sets it (``app.rendering``;
            ``effective_wrench_cutoff_hz``).  The admittance (19) passes ``Lc f_e``
            straight into the required velocity, whose derivative the VDC
            feeds forward: unfiltered, an observer's noise from a quantised
            encoder reaches the motors as tick-to-tick torque steps.  The
            paper's own estimate is low-passed (3 Hz on the joint torques,
            section 5.1).
        kf_deflection_cutoff_hz: cut-off of the first-order low-pass on the
            measured joint torque and deflection that the stiffness
            adaptation compares [Hz] (``controller.stiffness_adaptation``; the
            paper filters its joint torques at 3 Hz, section 5.1).
        admittance_blend_time: duration of bumpless admittance changes [s], >= 0.
    """

    _NAMESPACE = "filters"
    _NUMBERS = {"sign_velocity_scale": (0.0, True), "tau_derivative_cutoff_hz": (0.0, True),
                "required_acceleration_cutoff_hz": (0.0, True),
                "measured_acceleration_cutoff_hz": (0.0, True),
                "task_acceleration_cutoff_hz": (0.0, True), "wrench_cutoff_hz": (0.0, False),
                "admittance_blend_time": (0.0, False), "kf_deflection_cutoff_hz": (0.0, True)}
    _UNSET_ALLOWED = frozenset({"wrench_cutoff_hz"})

    sign_velocity_scale: float = 0.01
    tau_derivative_cutoff_hz: float = 25.0
    required_acceleration_cutoff_hz: float = 40.0
    measured_acceleration_cutoff_hz: float = 40.0
    task_acceleration_cutoff_hz: float = 5.0
    task_acceleration_filter_order: int = 3
    wrench_cutoff_hz: float | None = None
    admittance_blend_time: float = 0.08
    kf_deflection_cutoff_hz: float = 3.0

    @property
    def effective_wrench_cutoff_hz(self) -> float:
        """``wrench_cutoff_hz``, or ``DEFAULT_WRENCH_CUTOFF_HZ`` when it is not set [Hz]."""
        return DEFAULT_WRENCH_CUTOFF_HZ if self.wrench_cutoff_hz is None else self.wrench_cutoff_hz

    def _check(self) -> None:
        object.__setattr__(self, "task_acceleration_filter_order", whole_number(
            self.task_acceleration_filter_order, self.qualified("task_acceleration_filter_order"),
            low=1))
        for name in _CUTOFFS:
            if getattr(self, name) is not None and getattr(self, name) >= NYQUIST_HZ:
                raise InvalidParameter(f"{self.qualified(name)} must be below the "
                                       f"{NYQUIST_HZ:g} Hz Nyquist frequency, got "
                                       f"{getattr(self, name):g} Hz")


__all__ = ["DEFAULT_WRENCH_CUTOFF_HZ", "NYQUIST_HZ", "FilterSettings"]
