"""The scripted push the 1 kHz loop applies and records (``app.push``).

Contract.  ``start`` (between ticks) takes a :class:`~app.push.PushProfile`
and the simulation: the profile is tabulated once per tick, the tool's pose
and the admittance on the axis are noted, and the rows are allocated.  Each
control tick then adds ``wrench()`` to the human wrench and, after the
plant's step, ``observe`` writes one row (the force the plant got on the
axis and the tool's motion on it), until the table ends.  ``abort`` stops it
with a reason (a reset, a fault).  ``trace()`` copies the rows so far for UI
threads.  Nothing in the tick allocates but the wrench (as the drag does).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from app.plant import CONTROL_PERIOD
from app.push import PushProfile, PushTrace, axis_mdk


class ScriptedPush:
    """At most one push at a time (module docstring)."""

    def __init__(self) -> None:
        self.profile: PushProfile | None = None
        self.state = "idle"
        self.reason = ""
        self._zero = np.zeros(6)
        self._zero.setflags(write=False)

    @property
    def running(self) -> bool:
        return self.state == "running"

    def start(self, profile: PushProfile, sim) -> None:
        meas = sim.meas
        # ``trace`` runs on UI threads: it reads nothing until ``profile`` is set, last.
        self.profile = None
        self._count = 0
        self._axis = profile.axis_index
        self._table = profile.samples(CONTROL_PERIOD)
        n = self._table.size
        self._t = np.full(n, 0.0)
        self._force = np.full(n, 0.0)
        self._motion = np.full(n, 0.0)
        self._count = 0
        self._t0 = meas.t
        self._x0 = float(meas.tool_position[self._axis]) if self._axis < 3 else 0.0
        self._R0_T = meas.tool_rotation.T.copy()
        self._admittance = sim.admittance
        self._mdk = axis_mdk(sim.admittance, self._axis)
        self._admittance_changed = False
        self.profile = profile
        self.state, self.reason = "running", ""

    def abort(self, reason: str) -> None:
        if self.running:
            self.state, self.reason = "aborted", reason

    def wrench(self) -> np.ndarray:
        """This tick's push wrench at {E} (6,) [N, N m]; zeros when none runs."""
        if not self.running:
            return self._zero
        w = np.zeros(6)
        w[self._axis] = self._table[self._count]
        return w

    def observe(self, meas, human: np.ndarray, admittance) -> None:
        """Record the tick just stepped: ``human`` is the wrench the plant got,
        ``admittance`` the one in force (a change is noted, not followed)."""
        if not self.running:
            return
        if admittance is not self._admittance:
            self._admittance_changed = True
        i, a = self._count, self._axis
        self._t[i] = meas.t - self._t0
        self._force[i] = human[a]
        if a < 3:
            self._motion[i] = meas.tool_position[a] - self._x0
        else:
            self._motion[i] = pin.log3(meas.tool_rotation @ self._R0_T)[a - 3]
        self._count = i + 1
        if self._count == self._table.size:
            self.state = "done"

    def trace(self) -> PushTrace | None:
        """The rows so far (copies), or None before the first push."""
        if self.profile is None:
            return None
        n = self._count
        return PushTrace(self.profile, self._t[:n].copy(), self._force[:n].copy(),
                         self._motion[:n].copy(), self._mdk, self.state, self.reason,
                         self._admittance_changed)


__all__ = ["ScriptedPush"]
