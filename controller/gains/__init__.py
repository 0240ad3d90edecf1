"""The gains of the hierarchical controller (Fig. 2), one frozen group per concern.

:class:`VdcGains` composes five groups and the torque limit; each group is a
frozen dataclass with units in its docstring, validated on construction
(:class:`~controller.errors.InvalidParameter` naming ``group.field``):

* ``feedback``: :class:`FeedbackGains`, velocity and position feedback (eqs. 28, 29, 35, 38);
* ``adaptation``: :class:`AdaptationRates`, rates, leakage and dead zones (eqs. 32, 33, 41);
* ``priors``: :class:`PriorsAndBounds`, initial estimates and their bounds;
* ``filters``: :class:`FilterSettings`, differentiators, low-passes, the smooth sign;
* ``limits``: :class:`AdmittanceLimits`, the admittances the inner loop accepts.

One setting is changed in its group, and the group in the gains::

    gains.replace(filters=gains.filters.replace(wrench_cutoff_hz=5.0))
"""

from ._adaptation import AdaptationRates
from ._feedback import EQ28_WRENCH_FEEDFORWARD, FeedbackGains
from ._filters import DEFAULT_WRENCH_CUTOFF_HZ, NYQUIST_HZ, FilterSettings
from ._group import JOINTS, SettingsGroup, default_array
from ._limits import AdmittanceLimits
from ._priors import THETA_FLOOR, PriorsAndBounds
from ._vdc_gains import GROUPS, VdcGains

__all__ = ["DEFAULT_WRENCH_CUTOFF_HZ", "JOINTS", "EQ28_WRENCH_FEEDFORWARD", "GROUPS", "NYQUIST_HZ", "THETA_FLOOR",
           "AdaptationRates", "AdmittanceLimits", "FeedbackGains", "FilterSettings", "PriorsAndBounds",
           "SettingsGroup", "VdcGains", "default_array"]
