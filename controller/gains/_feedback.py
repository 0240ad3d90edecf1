"""Feedback of the object, link and joint layers (eqs. 28, 29, 35, 38)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..robot import load_robot
from ._group import JOINTS as N
from ._group import SettingsGroup, default_array

#: The Gen3's per-joint defaults (``assets/robots/gen3.json``, ``gains``).
_GEN3 = load_robot("gen3").gains
#: ``wrench_feedforward`` when it is not set: eq. (28), the measured wrench
#: not compensated.
EQ28_WRENCH_FEEDFORWARD = 0.0


@dataclass(frozen=True, eq=False)
class FeedbackGains(SettingsGroup):
    """``VdcGains.feedback``: the velocity and position feedback of every layer.

    Arrays may be given as scalars (broadcast) or in the shape shown (n: the
    arm's joints; the defaults are the Gen3's, ``VdcGains.for_robot`` another arm's).

    Attributes:
        K_O: object velocity feedback ``K_O`` (6,) [N s/m x3, N m s/rad x3]
            (eq. 29); None: ``velocity_bandwidth`` times the diagonal of the
            object's nominal mass matrix ``M_O`` (eq. 4).
        K_B: link velocity feedback ``K_Bi`` (n, 6), same units; None:
            ``velocity_bandwidth`` times the diagonals of the ``M_Bi``.
        velocity_bandwidth: ``beta`` [1/s] of the default ``K = beta diag(M)``.
            Gains proportional to inertia give every joint the same
            link-side velocity bandwidth: a link-side gain much larger than
            the link's inertia times ~40 1/s destabilises a light link behind
            its spring (the non-collocated feedback of a flexible joint).
        k_vq: link-side joint velocity gain (n,) [N m s/rad] (eq. 38).
        k_vphi: motor-side joint velocity gain (n,) [N m s/rad] (eq. 38).
        k_pphi: motor-side position gain on ``phi_r - phi`` (n,) [N m/rad]
            (an addition to eq. 38, see ``controller.flexible_joint``).
        q_r_limit: clamp of ``|q_ir - q|`` [rad] (anti wind-up), > 0.
        posture_gain: null-space pull toward the reference posture [1/s] (eq. 35).
        posture_damping: null-space resistance to the measured joint velocity
            [-] (eq. 35, ``controller.posture``).
        pinv_damping: maximum damping ``lambda`` of the pseudo-inverse [-] (eq. 35).
        singular_threshold: ``s_min`` below which that damping starts [-], > 0.
        wrench_feedforward: ``c`` in the object's required wrench at {E},
            ``E F_r = -(f_d + c (f_e - f_d))`` [-], in [0, 1], or None: not
            set, ``EQ28_WRENCH_FEEDFORWARD`` unless a rendering sets it
            (``app.rendering``; ``effective_wrench_feedforward``).  0 is eq. (28),
            ``E F_r = T f_d``: the measured wrench then acts on the arm only
            through the admittance, and the human's push is a disturbance
            for the velocity feedback to reject.  1 compensates it, so the
            arm moves only as the admittance asks (``app.rendering``,
            "compensated").
    """

    _NAMESPACE = "feedback"
    _ARRAYS = {"K_O": ((6,), 0.0, False), "K_B": ((N, 6), 0.0, False),
               "k_vq": ((N,), 0.0, False), "k_vphi": ((N,), 0.0, False),
               "k_pphi": ((N,), 0.0, False)}
    _NUMBERS = {"velocity_bandwidth": (0.0, False), "q_r_limit": (0.0, True),
                "posture_gain": (0.0, False), "posture_damping": (0.0, False), "pinv_damping": (0.0, False),
                "singular_threshold": (0.0, True), "wrench_feedforward": (0.0, False)}
    _UNSET_ALLOWED = frozenset({"wrench_feedforward"})

    K_O: np.ndarray | None = None
    K_B: np.ndarray | None = None
    velocity_bandwidth: float = 30.0
    k_vq: np.ndarray = default_array(_GEN3["k_vq"])
    k_vphi: np.ndarray = default_array(_GEN3["k_vphi"])
    k_pphi: np.ndarray = default_array(_GEN3["k_pphi"])
    q_r_limit: float = 0.05
    posture_gain: float = 2.0
    posture_damping: float = 0.0
    pinv_damping: float = 0.05
    singular_threshold: float = 0.05
    wrench_feedforward: float | None = None

    @property
    def effective_wrench_feedforward(self) -> float:
        """``wrench_feedforward``, or ``EQ28_WRENCH_FEEDFORWARD`` when it is not set [-]."""
        return EQ28_WRENCH_FEEDFORWARD if self.wrench_feedforward is None else self.wrench_feedforward

    def _check(self) -> None:
        if self.wrench_feedforward is not None and self.wrench_feedforward > 1.0:
            raise InvalidParameter(f"{self.qualified('wrench_feedforward')} must be in [0, 1], "
                                   f"got {self.wrench_feedforward:g}")


__all__ = ["EQ28_WRENCH_FEEDFORWARD", "FeedbackGains"]
