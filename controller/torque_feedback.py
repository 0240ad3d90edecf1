"""Joint-torque feedback that scales the motors' apparent inertia (Albu-Schaeffer, Ott, Hirzinger 2007).

Motor side of a flexible joint, link-side quantities: ``B th_ddot + tau_J +
tau_f = tau_m`` with ``tau_J = k_f (th - q)``. The feedback

    tau_m = (B / B_th) u + (1 - B / B_th) (tau_J + D_J tau_J_dot)

turns it into ``B_th th_ddot + tau_J + (1 - B_th / B) D_J tau_J_dot +
(B_th / B) tau_f = u``: a motor with the apparent inertia ``B_th =
inertia_ratio B`` and friction scaled by the same ratio, driven by the new
input ``u``; ``D_J`` damps the motor-spring mode. ``B`` is the rotor inertia as
the law knows it; since only ``B / B_th`` enters, the plant's apparent inertia
is ``inertia_ratio`` times its true one whatever that is.

``D_J`` is set from a damping ratio ``zeta_J`` of the motor against a locked
link: ``B_th th_ddot + k (1 - B_th / B) D_J th_dot + k th = 0`` gives
``D_J = 2 zeta_J sqrt(B_th / k) / (1 - B_th / B)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidParameter
from .gains import SettingsGroup
from .gains._group import JOINTS


@dataclass(frozen=True, eq=False)
class TorqueFeedbackSettings(SettingsGroup):
    """The torque loop of every joint.

    Attributes:
        rotor_inertia: ``B``, the rotor inertia the law assumes, link side (n,)
            [kg m^2], > 0; None (the default): the one ``JointTorqueFeedback`` is
            given, the VDC's prior of the arm (``PriorsAndBounds.theta_b0[:, 0]``,
            from the robot's description).
        inertia_ratio: ``B_th / B`` [-] in (0, 1]; 1 switches the feedback off.
        damping_ratio: ``zeta_J`` of the motor-spring mode [-], >= 0 (module docstring).
    """

    _NAMESPACE = "torque_feedback"
    _ARRAYS = {"rotor_inertia": ((JOINTS,), 0.0, True)}
    _NUMBERS = {"inertia_ratio": (0.0, True), "damping_ratio": (0.0, False)}
    rotor_inertia: np.ndarray | None = None
    inertia_ratio: float = 0.7
    damping_ratio: float = 0.7

    def _check(self) -> None:
        if self.inertia_ratio > 1.0:
            raise InvalidParameter(f"{self.qualified('inertia_ratio')} must be in (0, 1], "
                                   f"got {self.inertia_ratio:g}")


class JointTorqueFeedback:
    """The feedback of the module docstring for n joints.

    Args:
        settings: ``B``, ``B_th / B`` and ``zeta_J``.
        stiffness: the joint stiffness ``k`` the law assumes (n,) [N m/rad], > 0.
        rotor_inertia: ``B`` (n,) [kg m^2], > 0, where ``settings`` leaves it None
            (the law passes the VDC's prior); ignored where ``settings`` gives it.
    """

    def __init__(self, settings: TorqueFeedbackSettings, stiffness: np.ndarray,
                 rotor_inertia: np.ndarray | None = None) -> None:
        if not isinstance(settings, TorqueFeedbackSettings):
            raise InvalidParameter(f"settings must be TorqueFeedbackSettings, "
                                   f"got {type(settings).__name__}")
        k = np.asarray(stiffness, dtype=float)
        n = k.size
        if k.ndim != 1 or not n or not np.all(np.isfinite(k) & (k > 0)):
            raise InvalidParameter(f"stiffness must be finite values > 0 [N m/rad], one per "
                                   f"joint, got {k}")
        if settings.rotor_inertia is None:
            if rotor_inertia is None:
                raise InvalidParameter("torque_feedback.rotor_inertia is None: give the rotor "
                                       "inertia B [kg m^2] (the VDC's prior theta_b0[:, 0])")
            settings = settings.replace(rotor_inertia=rotor_inertia)
        if settings.rotor_inertia.shape != (n,):
            raise InvalidParameter(f"torque_feedback.rotor_inertia has "
                                   f"{settings.rotor_inertia.size} values, the stiffness {n}")
        self.settings = settings
        ratio = settings.inertia_ratio
        #: ``B / B_th`` [-], the gain on ``u``.
        self.gain = 1.0 / ratio
        b_theta = ratio * settings.rotor_inertia
        #: ``D_J`` (n,) [s]; 0 when the feedback is off (ratio 1).
        self.torque_damping = (np.zeros(n) if ratio == 1.0 else
                               2.0 * settings.damping_ratio * np.sqrt(b_theta / k) / (1.0 - ratio))

    @property
    def apparent_inertia(self) -> np.ndarray:
        """``B_th`` as the law assumes it (n,) [kg m^2]."""
        return self.settings.inertia_ratio * self.settings.rotor_inertia

    def motor_torque(self, u: np.ndarray, tau_j: np.ndarray, tau_j_dot: np.ndarray) -> np.ndarray:
        """``tau_m`` [N m] (n,) for the input ``u`` [N m], the joint torque ``tau_J``
        [N m] and its rate [N m/s]."""
        return self.gain * u + (1.0 - self.gain) * (tau_j + self.torque_damping * tau_j_dot)


__all__ = ["JointTorqueFeedback", "TorqueFeedbackSettings"]
