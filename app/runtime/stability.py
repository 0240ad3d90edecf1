"""The loop's stability watch: the detector on every tick, and what the loop does when it fires.

Contract: ``StabilityGuard.update(meas, tau)`` once per control tick (after
the controller; the detector is ``controller.oscillation.OscillationWatch`` on
the tool velocity, gated by the applied human or scripted force, with the
tick's motor torque command at the actuators' limit as its second cue). When it fires, ``respond(sim)`` decides, and returns a
``StabilityEvent`` saying which and why:

move (``action == "moved"``)
    the admittance is outside the measured envelope (a loop built without
    the envelope's limits, as the sweep builds them; the envelope is then the
    one measured for its rendering) and is moved to the nearest admissible node
    (``controller.envelope_retreat``), one grid step inside the stable set
    (``RETREAT_MARGIN``); or it is inside, the oscillation then
    comes from a surface stiffer than the envelope's design stiffness, and
    it is moved to the nearest node that was stable against every surface
    the sweep tried. The change goes through ``Simulation.set_admittance``,
    blended bumplessly like a slider's.
warn (``action == "warned"``)
    the admittance is already on the nearest node stable against every
    surface the sweep tried: nothing to retreat to, and the envelope calls
    it stable, so the loop warns and keeps running (the fault monitor stays).
hold (``action == "held"``)
    no such node exists, the simulation has no envelope, the move was
    refused, or the watch fires again within ``REPEAT_S`` of a move with the
    band RMS above ``RINGDOWN`` times its peak since the move (the retreat
    did not stop it). A firing in the first ``SETTLE_S`` after a move, or one
    below that level (the oscillation is ringing down), waits: the loop enters its safe damped hold
    (``app.runtime.hold``) with the reason.

``state()`` is the snapshot's read-only picture (``StabilityState``).
"""

from __future__ import annotations

from dataclasses import dataclass

from controller.envelope_retreat import nearest_admissible, retreat_description
from controller.errors import VdcError
from controller.oscillation import SATURATION_LEVEL, OscillationWatch, OscillationWatchParameters

#: After a move the watch does not fire for this long [s]: the new
#: admittance blends in (``FilterSettings.admittance_blend_time``) and the
#: oscillation rings down.
SETTLE_S = 0.5
#: The move goes to a node this many grid steps inside the stable set
#: (``nearest_admissible``'s margin): a node on the envelope's border can
#: keep an oscillation already under way (docs/dashboard.md, "Stability watch").
RETREAT_MARGIN = 1
#: A firing within this long after a move holds the arm [s] ...
REPEAT_S = 2.0
#: ... unless the band RMS has fallen below this share of its peak since the move [-].
RINGDOWN = 0.5


@dataclass(frozen=True)
class StabilityEvent:
    """What the loop did when the watch fired.

    Attributes:
        t: simulated time [s].
        action: "moved", "warned" or "held".
        message: which and why, for the status line and the log.
    """

    t: float
    action: str
    message: str


@dataclass(frozen=True)
class StabilityState:
    """The watch as the dashboard shows it.

    Attributes:
        rms: band RMS of the tool velocity [m/s].
        threshold: the watch's threshold [m/s].
        band_hz: the band [Hz].
        firings: how often it fired since the loop's reset.
        last: the last ``StabilityEvent``, or None.
    """

    rms: float = 0.0
    threshold: float = 0.01
    band_hz: tuple[float, float] = (20.0, 80.0)
    firings: int = 0
    last: StabilityEvent | None = None

    @property
    def ratio(self) -> float:
        """``rms / threshold`` [-]: 1 is the firing level."""
        return self.rms / self.threshold


def _envelope(sim):
    """The envelope the controller refuses by, else the one measured for the
    loop's rendering and force source (a loop built without the envelope's
    limits, as the sweep builds them), else None."""
    limits = getattr(getattr(getattr(sim, "controller", None), "gains", None), "limits", None)
    envelope = getattr(limits, "envelope", None)
    if envelope is None:
        from app.envelope_assets import measured_envelope

        envelope = measured_envelope(sim.rendering.name, sim.config.force_source, sim.robot.name)
    return envelope


class StabilityGuard:
    """The watch of one loop (module docstring)."""

    def __init__(self, params: OscillationWatchParameters | None = None,
                 torque_limit=None) -> None:
        """``torque_limit``: the actuators' limits (n,) [N m] (None: no saturation cue)."""
        self.watch = OscillationWatch(params)
        # Python floats: a per-tick numpy call costs more than seven comparisons.
        self._levels = ([] if torque_limit is None
                        else [SATURATION_LEVEL * float(x) for x in torque_limit])
        self.reset()

    def reset(self) -> None:
        self.watch.reset()
        self.firings = 0
        self.last: StabilityEvent | None = None
        self._moved_at: float | None = None
        self._peak = 0.0

    def rearm(self) -> None:
        """After a hold: count afresh, keep the filters."""
        self.watch.rearm()
        self._moved_at = None

    def update(self, meas, tau=None) -> bool:
        """One tick's measurement and the motor torque command applied in it (n,)
        [N m]; True when the watch fires (then call ``respond``)."""
        w = self.watch
        saturated = False
        if tau is not None and self._levels:
            saturated = any(t >= x or t <= -x for t, x in zip(tau.tolist(), self._levels))
        fired = w.update(meas.tool_velocity[:3], meas.human_wrench[:3], saturated)
        if self._moved_at is None:
            return fired
        since = meas.t - self._moved_at
        if since >= REPEAT_S:
            self._moved_at = None
            return fired
        self._peak = max(self._peak, w.rms)
        if fired and (since < SETTLE_S or w.rms < RINGDOWN * self._peak):
            w.rearm()  # still ringing down from before the move
            return False
        return fired

    def observe(self, meas) -> None:
        """Follow the signal without firing (the fault hold's ticks)."""
        self.watch.update(meas.tool_velocity[:3], meas.human_wrench[:3])
        self.watch.rearm()

    def respond(self, sim) -> StabilityEvent:
        """Move the admittance or hold (module docstring); the event says which."""
        self.firings += 1
        w = self.watch
        t = float(sim.meas.t)
        lo, hi = w.params.band_hz
        if w.cause == "saturation":
            why = (f"with a motor torque at its limit for {w.params.saturation_s * 1e3:g} ms "
                   f"while above {w.params.velocity_threshold * 1e3:g} mm/s")
        else:
            why = (f"above {w.params.velocity_threshold * 1e3:g} mm/s for {w.params.sustain_s:g} s "
                   f"(leaky count) and not ringing down")
        seen = f"stability watch: {lo:g}-{hi:g} Hz tool velocity {w.rms * 1e3:.1f} mm/s RMS, {why}"
        event = self._move(sim, t, seen)
        self.last = event
        self.watch.rearm()
        return event

    def _move(self, sim, t: float, seen: str) -> StabilityEvent:
        def held(why: str) -> StabilityEvent:
            self._moved_at = None
            return StabilityEvent(t, "held", f"{seen}; holding: {why}")

        if self._moved_at is not None and t - self._moved_at < REPEAT_S:
            return held(f"it persists {t - self._moved_at:.2f} s after the move to the "
                        f"envelope, at {self.watch.rms / self._peak:.0%} of its peak since "
                        f"(the retreat did not stop it)")
        envelope = _envelope(sim)
        if envelope is None:
            return held("this loop has no measured envelope to retreat into")
        current = sim.admittance
        inside = envelope.verdict(current).accepted
        stiffest = max(float(a.stiffness[-1]) for a in envelope.axes.values())
        up_to = stiffest if inside else envelope.design_stiffness
        target = nearest_admissible(envelope, current, up_to, RETREAT_MARGIN)
        # Inside the map the sweep saw this point stable: say what that covers,
        # not a cause (a stiffer surface, or a use unlike the sweep's short z runs).
        where = (f"inside the measured envelope (stable in the sweep's runs on z up to "
                 f"{envelope.design_stiffness / 1e3:g} kN/m), so oscillating in a use the "
                 f"sweep did not measure" if inside
                 else "outside the measured envelope")
        if target is None:
            return held(f"the admittance is {where}, and no swept node was stable, with its "
                        f"neighbours, against every surface up to {up_to / 1e3:g} kN/m")
        change = retreat_description(current, target)
        if change == "unchanged":
            # Nothing admissible to retreat to and the envelope calls this point
            # stable: a hold here stops ordinary contact chatter on the section 5.3
            # path, so the watch warns and leaves the fault monitor to act.
            self._moved_at = None
            return StabilityEvent(t, "warned", f"{seen}; warning only: the admittance is "
                                  f"{where}, and already on the nearest node stable, with its neighbours, up to "
                                  f"{up_to / 1e3:g} kN/m")
        try:
            sim.check_admittance(target)
            sim.set_admittance(target)
        except VdcError as exc:
            return held(f"the nearest admissible node ({change}) was refused: {exc}")
        self._moved_at, self._peak = t, 0.0
        return StabilityEvent(t, "moved", f"{seen}; the admittance was {where}: moved to the "
                              f"nearest node stable, with its neighbours, up to {up_to / 1e3:g} kN/m ({change})")

    def state(self) -> StabilityState:
        p = self.watch.params
        return StabilityState(self.watch.rms, p.velocity_threshold, p.band_hz, self.firings,
                              self.last)


__all__ = ["REPEAT_S", "RETREAT_MARGIN", "RINGDOWN", "SETTLE_S", "StabilityEvent", "StabilityGuard", "StabilityState"]
