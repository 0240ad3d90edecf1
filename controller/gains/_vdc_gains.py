"""The composition of every group: the gains the controller of Fig. 2 is built with."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..gen3 import GEN3_TORQUE_LIMIT
from ..validation import finite_vector
from ._adaptation import AdaptationRates
from ._feedback import FeedbackGains
from ._filters import FilterSettings
from ._group import default_array
from ._limits import AdmittanceLimits
from ._priors import PriorsAndBounds

N = 7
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
        torque_limit: motor torque saturation (7,) [N m], > 0 (a scalar is broadcast).
    """

    feedback: FeedbackGains = dataclasses.field(default_factory=FeedbackGains)
    adaptation: AdaptationRates = dataclasses.field(default_factory=AdaptationRates)
    priors: PriorsAndBounds = dataclasses.field(default_factory=PriorsAndBounds)
    filters: FilterSettings = dataclasses.field(default_factory=FilterSettings)
    limits: AdmittanceLimits = dataclasses.field(default_factory=AdmittanceLimits)
    torque_limit: np.ndarray = default_array(GEN3_TORQUE_LIMIT)

    def __post_init__(self) -> None:
        for name, cls in GROUPS.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise InvalidParameter(f"VdcGains.{name} must be a {cls.__name__}, "
                                       f"got {type(value).__name__}")
        arr = finite_vector(self.torque_limit, "torque_limit [N m]", N, broadcast=True,
                            low=0.0, low_open=True)
        arr.setflags(write=False)
        object.__setattr__(self, "torque_limit", arr)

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
