"""What every control law of a loop offers: one tick, the admittance, the read-outs.

A loop (``app.simulation.Simulation``) runs any object that has the methods
and read-outs of :class:`ControlLaw`: the paper's
``controller.hierarchical.AdmittanceVdcController`` (with or without its
flexible-joint layer) and the baselines a lab would otherwise run
(``controller.torque_feedback_impedance``, ``controller.position_admittance``,
``controller.operational_space_impedance``). Every law reads the same
``AdmittanceParameters``, the same external wrench ``f_e`` and the same
measurements, and returns motor torques saturated at ``gains.torque_limit``.

A law that cannot render a term of the admittance says which and why, as
data (:class:`Limitation`), so that a loop can log it when the law is
selected and the dashboard and the docs can show it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .admittance import AdmittanceParameters
from .errors import InvalidParameter
from .gains import VdcGains

#: The admittance terms a limitation can name.
ADMITTANCE_TERMS = ("M_d", "D_d", "K_d", "M_rot", "D_rot", "K_rot", "f_e")


@dataclass(frozen=True)
class Limitation:
    """One admittance term a law does not render as asked, and why.

    Attributes:
        term: one of ``ADMITTANCE_TERMS`` (``"f_e"``: the law does not read
            the measured wrench at all).
        reason: one sentence: what the law renders instead, and the cause.
    """

    term: str
    reason: str

    def __post_init__(self) -> None:
        if self.term not in ADMITTANCE_TERMS:
            raise InvalidParameter(f"term must be one of {ADMITTANCE_TERMS}, got {self.term!r}")
        if not isinstance(self.reason, str) or not self.reason.strip():
            raise InvalidParameter("reason must be a non-empty sentence")

    def __str__(self) -> str:
        return f"{self.term}: {self.reason}"


@runtime_checkable
class ControlLaw(Protocol):
    """The interface a loop runs (module docstring).

    Attributes:
        gains: the limits every law shares, as ``VdcGains``: ``torque_limit``
            [N m] (7,), ``priors.kf_nominal`` [N m/rad] (the fault monitor's
            nominal stiffness) and ``limits.envelope`` (the measured
            envelope admittances are refused by; None: none measured for
            this law).
    """

    gains: VdcGains

    def reset(self, q: np.ndarray, dq: np.ndarray, phi: np.ndarray, dphi: np.ndarray,
              x_d: np.ndarray | None = None, keep_estimates: bool = False) -> None:
        """Start at the measured state; the desired orientation and the posture
        reference become the ones at ``q``; ``x_d`` defaults to the tool position."""

    def check_admittance(self, params: AdmittanceParameters) -> None:
        """Raise ``VdcError`` unless this law can run ``params``; changes nothing."""

    def set_admittance(self, params: AdmittanceParameters) -> None:
        """New admittance parameters (refused as by ``check_admittance``)."""

    def set_posture_reference(self, q_ref: np.ndarray) -> None:
        """Reference posture of the null-space term [rad] (7,)."""

    def update(self, q: np.ndarray, dq: np.ndarray, phi: np.ndarray, dphi: np.ndarray,
               f_e: np.ndarray, x_d: np.ndarray, xd_dot: np.ndarray, xd_ddot: np.ndarray,
               f_d: np.ndarray | None = None, tau_t: np.ndarray | None = None) -> np.ndarray:
        """One tick: link and motor angles [rad] and velocities [rad/s] (7,),
        ``f_e`` and ``f_d`` wrenches applied to the robot at {E}, world axes
        [N, N m] (6,), the desired tool motion [m, m/s, m/s^2] (3,), joint
        torques [N m] (7,); returns the motor torques [N m] (7,), saturated."""

    @property
    def kf_hat(self) -> np.ndarray:
        """The joint stiffness the law works with [N m/rad] (7,)."""

    @property
    def power_flows(self) -> dict[str, float]:
        """Virtual power flows of the last tick [W] by cutting point (empty if none)."""

    @property
    def tool_position(self) -> np.ndarray:
        """Tool position in world from the law's kinematics [m] (3,)."""

    @property
    def tool_rotation(self) -> np.ndarray:
        """World rotation of {E} (3, 3)."""

    @property
    def tool_acceleration(self) -> np.ndarray:
        """Filtered measured tool acceleration ``[x_ddot; al]`` [m/s^2, rad/s^2] (6,)."""

    @property
    def required_tool_velocity(self) -> np.ndarray:
        """The tool twist the law asks for ``[v; w]``, world axes [m/s, rad/s] (6,)."""

    def parameters_within_bounds(self) -> bool:
        """True if every adapted estimate is inside its bounds (True if none)."""


__all__ = ["ADMITTANCE_TERMS", "ControlLaw", "Limitation"]
