"""``ControlLoop``'s commands: each setter validates in the caller's thread and posts
a command that the control thread applies between ticks (``app.runtime.loop``)."""

from __future__ import annotations

import logging

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter, RefusedCommand
from controller.posture import check_posture_gains
from controller.validation import choice, finite_number, finite_vector, whole_number

from app.push import PushProfile
from app.simulation import SCENARIOS
from app.tare import DEFAULT_TARE_S, TareAverage, apply_tare, motion_refusal, refuse_tare

from .faults import InjectedFault

#: The loop's logger: what the loop's parts log is the loop's.
log = logging.getLogger("app.runtime.loop")


class LoopCommands:
    """The setters of :class:`~app.runtime.loop.ControlLoop` (a part of it: its
    state is the loop's)."""

    def set_admittance(self, params: AdmittanceParameters) -> None:
        """Switch M_d, D_d, K_d (bumpless, see the controller)."""
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
        # Refuse here, in the caller's thread, so the UI can show why.
        self.sim.check_admittance(params)
        self._post(lambda: self.sim.set_admittance(params))

    def set_force_source(self, source: str) -> None:
        self.sim.check_force_source(source)  # refused in the caller's thread, like set_admittance
        self._post(lambda: self.sim.set_force_source(source))

    def set_controller(self, name: str) -> None:
        """Run the control law ``name`` (``app.choices.CONTROLLER_NAMES``) from
        the current state on (``Simulation.set_controller``).

        The law is built here, in the caller's thread (tens of ms, far more
        than a tick), and refused here (``InvalidParameter``, ``RefusedCommand``)
        with the running law untouched; the control thread only starts it
        between two ticks. An admittance posted in between is rendered by a
        law built again for it.
        """
        sim = self.sim
        admittance = sim.admittance
        law = sim.build_controller(name, admittance)

        def apply() -> None:
            fresh = law if sim.admittance is admittance else sim.build_controller(name)
            sim.set_controller(name, fresh)

        self._post(apply)

    def set_scenario(self, scenario: str) -> None:
        choice(scenario, "scenario", SCENARIOS)
        self._post(lambda: self.sim.set_scenario(scenario))

    def set_obstacle(self, enabled: bool, height: float) -> None:
        """Obstacle on or off, its top at ``height`` [m] in [-0.5, 1.5]."""
        height = finite_number(height, "obstacle height [m]", -0.5, 1.5)
        self._post(lambda: self.sim.plant.set_obstacle(enabled=bool(enabled), height=height))

    def set_drag_target(self, position: np.ndarray | None) -> None:
        """Gizmo position [m] in world (within 2 m of the home pose), or None when released."""
        if position is None:
            self._post(self._release_drag)
            return
        p = finite_vector(position, "drag target [m]", 3)
        if np.linalg.norm(p - self.sim.x_home) > 2.0:
            raise InvalidParameter("drag target is more than 2 m from the robot")
        self._post(lambda: setattr(self._drag, "target", p))

    def _release_drag(self) -> None:
        self._drag.release(self.sim.meas.t, self.sim.human)

    def start_push(self, profile) -> None:
        """Apply the scripted push ``profile`` (``app.push.PushProfile``) from
        the next tick on, added to the drag's human wrench; ``push_trace()``
        records it. Refused (``RefusedCommand``, with the reason) while a push
        runs or the loop holds in a fault."""
        if not isinstance(profile, PushProfile):
            raise InvalidParameter(f"expected a PushProfile, got {type(profile).__name__}")
        self._refuse_push()

        def apply() -> None:
            self._refuse_push()  # a second start posted before the first was applied
            self._push.start(profile, self.sim)

        self._post(apply)

    def _refuse_push(self) -> None:
        if self._push.running:
            raise RefusedCommand(f"a push is already running ({self._push.profile.describe()}); "
                                 "wait for it to end or stop it")
        if self._hold.reason is not None:
            raise RefusedCommand(f"the loop holds in a fault ({self._hold.reason}); resume first")

    def stop_push(self) -> None:
        """Stop the running push (its trace keeps the rows so far)."""
        self._post(lambda: self._push.abort("stopped by the user"))

    def push_trace(self):
        """The last push as recorded so far (``app.push.PushTrace``, copies), or None."""
        return self._push.trace()

    def set_drag_stiffness(self, stiffness: float) -> None:
        """Spring between gizmo and tool [N/m], in (0, 5000]."""
        k = finite_number(stiffness, "drag stiffness [N/m]", 0.0, 5000.0, low_open=True)
        self._post(lambda: setattr(self._drag, "stiffness", k))

    def tare(self, kind: str, seconds: float = DEFAULT_TARE_S) -> None:
        """Zero the F/T sensor (``"ft"``) or the joint torque sensors
        (``"torque"``) at the current pose (``app.tare``), averaged over
        ``seconds`` [s] of ticks by the control thread. Refused
        (``RefusedCommand``, with the reason) here while the arm moves, is
        pushed, paused or held, and by the control thread if that starts before
        or during the window, or if the torque readings still change over it (a
        warning then says so)."""
        average = TareAverage(kind, seconds, n_joints=self.sim.arm.nv)
        if self._paused:
            raise RefusedCommand("not zeroed: the loop is paused; resume it first")
        if self._hold.reason is not None:
            raise RefusedCommand("not zeroed: the arm is in the fault hold; resume it first")
        refuse_tare(self.sim, average.kind)
        self._post(lambda: self._start_tare(average))

    def _start_tare(self, average: TareAverage) -> None:
        reason = motion_refusal(self.sim, self.sim.meas, average.kind)
        if reason is not None:
            self._warnings.append(reason)
            return
        self._tare = average

    def _tare_tick(self, meas) -> None:
        average = self._tare
        reason = average.add(self.sim, meas)
        if reason is not None:
            self._tare = None
            self._warnings.append(reason)
        elif average.done:
            self._tare = None
            message = apply_tare(self.sim, average)
            log.info(message)

    def set_posture_gains(self, stiffness: float, damping: float) -> None:
        """Null-space posture stiffness k_p [1/s] and damping k_v [-] (eq. 35,
        ``controller.posture``), blended bumplessly; ``InvalidParameter`` outside
        their ranges."""
        kp, kv = check_posture_gains(stiffness, damping)
        if not hasattr(self.sim.controller, "set_posture_gains"):
            raise RefusedCommand("this controller has no null-space posture term")
        self._post(lambda: self.sim.controller.set_posture_gains(kp, kv))

    def pause(self) -> None:
        self._post(lambda: setattr(self, "_paused", True))

    def resume(self) -> None:
        """Unpause; after a fault, leave the hold once the arm is at rest
        (``app.runtime.hold``)."""
        def apply() -> None:
            self._paused = False
            self._hold.request_resume(self.sim.meas.t)

        self._post(apply)

    def inject_fault(self, kind: str, **kw) -> None:
        """Inject a fault (:class:`~app.runtime.faults.InjectedFault`: kind and options).

        Validated here (VdcError); applied between ticks. Injections survive
        ``reset`` and ``resume`` (they are broken hardware) until ``clear_faults``.
        """
        spec = InjectedFault(kind, **kw)
        self._post(lambda: self._injector.inject(spec))

    def clear_faults(self) -> None:
        """Stop every injected fault (a latched fault still needs ``resume``)."""
        self._post(self._injector.clear)

    def single_step(self, n: int = 1) -> None:
        """Pause and advance exactly ``n`` ticks (1..10000)."""
        n = whole_number(n, "single_step ticks", 1, 10000)

        def apply() -> None:
            self._paused = True
            self._pending_steps += n

        self._post(apply)

    def reset(self) -> None:
        self._post(self._reset_state)
