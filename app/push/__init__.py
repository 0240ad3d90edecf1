"""Scripted pushes: known wrench profiles on one axis (``_profile``) and the
measured motion against the desired admittance's analytic response
(``_response``). The loop applies them (``app.runtime.push``), the
dashboard's "Scripted push" folder starts them, ``vdc-lab push`` runs one
headless (``app.push.headless.run_push``; not imported here, since it
draws with the dashboard's plot helpers)."""

from ._profile import (MAX_DURATION, MAX_FORCE, MAX_FREQUENCY, MAX_MOMENT, PERIODIC_SHAPES,
                       PUSH_AXES, PUSH_SHAPES, PushProfile)
from ._response import PushComparison, PushTrace, axis_mdk, compare_push

__all__ = ["MAX_DURATION", "MAX_FORCE", "MAX_FREQUENCY", "MAX_MOMENT", "PERIODIC_SHAPES",
           "PUSH_AXES", "PUSH_SHAPES", "PushComparison", "PushProfile", "PushTrace", "axis_mdk",
           "compare_push"]
