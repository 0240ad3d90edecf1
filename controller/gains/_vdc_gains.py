"""The composition of every group: the gains the controller of Fig. 2 is built with."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..robot import RobotDescription, load_robot
from ..validation import finite_vector
from ._adaptation import AdaptationRates
from ._feedback import FeedbackGains
from ._filters import FilterSettings
from ._group import default_array
from ._limits import AdmittanceLimits
from ._priors import PriorsAndBounds

#: Group field of ``VdcGains`` -> its class.
GROUPS = {"feedback": FeedbackGains, "adaptation": AdaptationRates, "priors": PriorsAndBounds,
          "filters": FilterSettings, "limits": AdmittanceLimits}


@dataclass(frozen=True, eq=False)
class VdcGains:
    """Gains, initial estimates, bounds and limits of the controller, grouped by concern.

    ``VdcGains()`` is the tuned default. Each group is a frozen dataclass
    validated on construction; a setting is named ``group.field`` (as in
    error messages), for example ``filters.wrench_cutoff_hz``.

    To change one setting, replace it in its group and the group in the gains::

        gains = VdcGains(filters=FilterSettings(wrench_cutoff_hz=5.0))
        gains = gains.replace(filters=gains.filters.replace(wrench_cutoff_hz=5.0))

    Attributes:
        feedback: velocity and position feedback of every layer (``FeedbackGains``).
        adaptation: adaptation rates, leakage and dead zones (``AdaptationRates``).
        priors: initial estimates and bounds of the adapted parameters
            (``PriorsAndBounds``).
        filters: cut-offs, orders and time constants of the tick's filters
            (``FilterSettings``).
        limits: the admittances the inner loop accepts (``AdmittanceLimits``).
        torque_limit: motor torque saturation (n,) [N m], > 0 (a scalar is broadcast).

    The defaults are the Gen3's (``assets/robots/gen3.json``);
    ``VdcGains.for_robot(name)`` gives another arm's, from its description.
    Every per-joint array of every group has the same number of joints.
    """

    feedback: FeedbackGains = dataclasses.field(default_factory=FeedbackGains)
    adaptation: AdaptationRates = dataclasses.field(default_factory=AdaptationRates)
    priors: PriorsAndBounds = dataclasses.field(default_factory=PriorsAndBounds)
    filters: FilterSettings = dataclasses.field(default_factory=FilterSettings)
    limits: AdmittanceLimits = dataclasses.field(default_factory=AdmittanceLimits)
    torque_limit: np.ndarray = default_array(load_robot("gen3").hard_torque_limit)

    def __post_init__(self) -> None:
        for name, cls in GROUPS.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise InvalidParameter(f"VdcGains.{name} must be a {cls.__name__}, "
                                       f"got {type(value).__name__}")
        counts = {name: getattr(self, name).n_joints for name in GROUPS}
        counts = {k: v for k, v in counts.items() if v is not None}
        if len(set(counts.values())) > 1:
            raise InvalidParameter("VdcGains: the groups disagree on the number of joints: "
                                   + ", ".join(f"{k} has {v}" for k, v in counts.items()))
        n = next(iter(counts.values()))
        if np.ndim(self.torque_limit) >= 1 and len(self.torque_limit) != n:
            raise InvalidParameter(f"torque_limit [N m] must have {n} values (one per joint of "
                                   f"the groups), got {len(self.torque_limit)}")
        arr = finite_vector(self.torque_limit, "torque_limit [N m]", n, broadcast=True,
                            low=0.0, low_open=True)
        arr.setflags(write=False)
        object.__setattr__(self, "torque_limit", arr)

    @property
    def n_joints(self) -> int:
        """Number of joints the gains are for."""
        return len(self.torque_limit)

    @classmethod
    def for_robot(cls, robot: "str | RobotDescription") -> "VdcGains":
        """The default gains for ``robot``: its description's per-joint gains,
        priors, stiffness, hard torque limit, filter settings (``filters``) and
        adaptation rates (``adaptation``);
        every other setting as ``VdcGains()``.

        Raises:
            InvalidParameter: an unknown robot (the message lists the robots).
        """
        r = load_robot(robot)
        n, g = r.n_joints, r.gains
        return cls(
            feedback=FeedbackGains(k_vq=g["k_vq"], k_vphi=g["k_vphi"], k_pphi=g["k_pphi"]),
            adaptation=AdaptationRates(kf_dead_zone=g["kf_dead_zone"], dead_zone_q=np.zeros(n),
                                       dead_zone_phi=np.zeros(n), **r.adaptation),
            priors=PriorsAndBounds(theta_a0=g["theta_a0"], theta_a_max=[[10.0, 5.0]] * n,
                                   theta_b0=g["theta_b0"], theta_b_max=g["theta_b_max"],
                                   kf_nominal=r.joint_stiffness, kf_initial=r.joint_stiffness),
            filters=FilterSettings(**r.filters),
            torque_limit=r.hard_torque_limit,
        )

    def replace(self, **changes) -> "VdcGains":
        """A copy with whole groups (or ``torque_limit``) replaced, validated again.

        Raises:
            InvalidParameter: a name that is not a field of ``VdcGains`` (the
                message lists them).
        """
        names = [f.name for f in dataclasses.fields(self)]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise InvalidParameter(f"VdcGains has no field {', '.join(map(repr, unknown))}; "
                                   f"its fields are {', '.join(names)} (a single setting is "
                                   "changed in its group: gains.replace(filters="
                                   "gains.filters.replace(wrench_cutoff_hz=5.0)))")
        return dataclasses.replace(self, **changes)


__all__ = ["GROUPS", "VdcGains"]
