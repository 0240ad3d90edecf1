"""``ControlLoop``'s tick: the plant, the fault monitor and the law, the safe hold
and the way out of a fault (``app.runtime.loop``)."""

from __future__ import annotations

import logging

import numpy as np

from controller.errors import SimulationDiverged

from .hold import reanchor

#: The loop's logger: what the loop's parts log is the loop's.
log = logging.getLogger("app.runtime.loop")


class LoopTick:
    """One control tick of :class:`~app.runtime.loop.ControlLoop`, and its faults (a
    part of it: its state is the loop's)."""

    def _tick(self) -> bool:
        """One control tick; False when paused (nothing advanced)."""
        if self._apply_commands() and self._paused:
            self._publish()  # a paused loop still shows what the user changed
        if self._paused:
            if self._pending_steps == 0:
                return False
            self._pending_steps -= 1
        try:
            if self._hold.reason is not None:
                self._hold_tick()
            else:
                self._control_tick()
        except SimulationDiverged:
            self._recover_from_divergence(
                f"simulation divergence: the physics became non-finite at t={self.sim.plant.time:.3f} s")
        except Exception as exc:  # nothing kills the control thread
            if self._hold.reason is None:
                log.exception("control tick failed")
                self._enter_fault(f"control error: {type(exc).__name__}: {exc}")
            else:  # the hold itself failed: start over from a sane state
                log.exception("safe hold failed")
                self._recover_from_divergence(f"safe hold failed: {type(exc).__name__}: {exc}")
        return True

    def _control_tick(self) -> None:
        """``Simulation.step`` with the fault injector and monitor between
        the plant and ``Simulation.control``."""
        sim, inj = self.sim, self._injector
        human = sim.human = inj.wrench(self._drag.wrench(sim.meas) + self._push.wrench())
        tau = inj.command(sim.tau)
        meas = sim.meas = inj.measurement(sim.plant.step(tau, human))
        inj.tick()
        self._push.observe(meas, human, sim.admittance)
        monitor = self._monitor
        reason = monitor.check(meas, tau, sim.force_source)
        if monitor.warning != self._monitor_warning:
            self._monitor_warning = monitor.warning
            if monitor.warning is not None:
                self._warnings.append(monitor.warning)
        if reason is not None:
            self._log_tick(meas)
            if monitor.kind == "divergence":
                self._recover_from_divergence(reason)
            else:
                self._enter_fault(reason, monitor.kind)
            return
        sim.control(meas)
        if self._stability.update(meas, tau):
            self._on_oscillation()
        if self._tare is not None:
            self._tare_tick(meas)
        self._log_tick(meas)
        if not np.isfinite(sim.tau).all():
            sim.tau = sim.plant.gravity_torque()
            self._enter_fault("control error: the controller produced a non-finite torque")

    def _on_oscillation(self) -> None:
        """The stability watch fired: move the admittance or hold (``app.runtime.stability``)."""
        event = self._stability.respond(self.sim)
        log.warning(event.message)
        if event.action == "held":
            self._enter_fault(event.message, "stability")
        else:
            self._warnings.append(event.message)

    def _hold_tick(self) -> None:
        meas, ready = self._hold.step(self.sim, self._injector)
        self._stability.observe(meas)
        self._log_tick(meas)
        if ready:
            self._hold.clear()
            self._rearm()

    def _enter_fault(self, reason: str, kind: str = "control") -> None:
        self._hold.enter(reason, kind)
        self._push.abort(f"fault: {reason}")
        self._warnings.append(reason)
        log.warning("fault: %s; holding (resume to continue)", reason)
        self._publish()

    def _recover_from_divergence(self, reason: str) -> None:
        """Reset to the start pose at rest (the state is garbage), then hold."""
        log.warning("%s: resetting the simulation", reason)
        try:
            self._reset_state()
        except Exception:  # pragma: no cover - a fresh plant must not fail
            log.exception("reset after divergence failed")
        self._enter_fault(f"{reason} (the simulation was reset to its start pose)", "divergence")

    def _rearm(self) -> None:
        """Leave the hold bumplessly (``hold.reanchor``) and re-arm the monitor."""
        meas = self.sim.meas
        warning = reanchor(self.sim, meas, self._hold.kind)
        if warning is not None:
            self._warnings.append(warning)
        self._drag.clear()  # a stale gizmo target would yank the arm
        self._monitor.rearm(meas)
        self._stability.rearm()
        self._monitor_warning = None
