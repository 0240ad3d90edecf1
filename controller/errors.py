"""The project's exceptions: one root, :class:`VdcError`, and specific subclasses.

Catch :class:`VdcError` to catch anything vdc-lab raises on purpose. The
subclasses say what went wrong:

* :class:`InvalidParameter` — a parameter, setting, file or input is out of
  range, non-finite or malformed (also a ``ValueError``);
* :class:`RefusedCommand` — a well-formed command that cannot be carried out
  now or here, for example an admittance outside the realizable envelope
  (also a ``ValueError``);
* :class:`SimulationDiverged` — the plant's state became non-finite or left
  its physical range (also a ``RuntimeError``);
* :class:`StaleResults` — saved results to resume were made by other code or
  data (also a ``RuntimeError``).

Messages name the offending value and, where there is a finite set of valid
options, list them. Library code raises these; only the CLI turns them into
an exit status.
"""


class VdcError(Exception):
    """Root of every exception vdc-lab raises on purpose."""


class InvalidParameter(VdcError, ValueError):
    """A parameter, setting, file or input is out of range, non-finite or malformed."""


class RefusedCommand(VdcError, ValueError):
    """A well-formed command that cannot be carried out in the current state."""


class SimulationDiverged(VdcError, RuntimeError):
    """The simulation's state became non-finite or physically implausible."""


class StaleResults(VdcError, RuntimeError):
    """Saved results to resume were made by other code or data."""


__all__ = ["InvalidParameter", "RefusedCommand", "SimulationDiverged", "StaleResults", "VdcError"]
