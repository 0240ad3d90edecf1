"""Scripted pushes: known wrench profiles on one axis (``_profile``) and the
measured motion against the desired admittance's analytic response
(``_response``). The loop applies them (``app.runtime.push``), the
dashboard's "Scripted push" folder starts them, ``vdc-lab push`` runs one
headless (``run_push``)."""

from ._profile import (MAX_DURATION, MAX_FORCE, MAX_FREQUENCY, MAX_MOMENT, PERIODIC_SHAPES,
                       PUSH_AXES, PUSH_SHAPES, PushProfile)
from ._response import PushComparison, PushTrace, axis_mdk, compare_push
from ._headless import add_push_parser, run_push, run_push_command, with_axis_mdk

__all__ = ["MAX_DURATION", "MAX_FORCE", "MAX_FREQUENCY", "MAX_MOMENT", "PERIODIC_SHAPES",
           "PUSH_AXES", "PUSH_SHAPES", "PushComparison", "PushProfile", "PushTrace", "axis_mdk",
           "add_push_parser", "compare_push", "run_push", "run_push_command", "with_axis_mdk"]
