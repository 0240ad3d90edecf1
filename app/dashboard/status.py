"""The status line: control rate, tick times, pause, the law and its rendering, contact, faults, warnings, refusals.

Contract: :func:`status_markdown` is pure (a snapshot in, markdown out);
:class:`StatusLine` sends it only when it changed.
"""

from __future__ import annotations

def status_markdown(snap, *, paused: bool, realtime=None, error: str | None = None) -> str:
    """The status text for ``snap``.

    Args:
        snap: a ``Snapshot`` of the loop.
        paused: what the dashboard believes (a paused loop publishes nothing).
        realtime: the loop's ``RealtimeStatus`` when real time was requested, else None.
        error: the last refused input, if recent.
    """
    parts = [
        f"**{snap.rate_hz:.0f} Hz** control · tick p50 **{snap.tick_p50_us:.0f} µs** / "
        f"p99 **{snap.tick_p99_us:.0f} µs** · real-time factor **{snap.real_time_factor:.2f}** · "
        f"t = {snap.t:.2f} s" + (" · **paused**" if paused else ""),
    ]
    parts.append(f"controller: **{snap.controller}** · rendering: **{snap.rendering}** "
                 "(`app/rendering.py`)")
    if snap.missed_deadlines:
        parts.append(f"missed deadlines: {snap.missed_deadlines}")
    if realtime is not None:
        parts.append("scheduling: " + ("real-time" if realtime.realtime else "normal priority")
                     + (f" ({realtime.reasons[0]})" if realtime.reasons else ""))
    if snap.in_contact:
        parts.append("in contact with the obstacle")
    parts.append(tare_text(snap))
    if snap.stability is not None:
        parts.append(stability_text(snap.stability))
    if snap.fault:
        parts.append(f"⛔ **fault: {snap.fault}**: safe damped hold; press Resume to continue")
    for w in snap.warnings[-3:]:
        parts.append(f"⚠️ {w}")
    if error is not None:
        parts.append(f"❌ refused: {error}")
    return "  \n".join(parts)


def tare_text(snap) -> str:
    """When the F/T and the torque sensors were last zeroed (``app.tare``)."""
    names = (("ft", "F/T sensor"), ("torque", "torque sensors"))
    out = []
    for (kind, name), at in zip(names, snap.tared_at):
        if snap.taring == kind:
            out.append(f"{name}: zeroing…")
        else:
            out.append(f"{name} zeroed at t = {at:.2f} s" if at is not None else f"{name}: not zeroed")
    return " · ".join(out)


def stability_text(state) -> str:
    """The stability watch's level and its last event (``app.runtime.stability``)."""
    lo, hi = state.band_hz
    text = (f"stability watch: {lo:g}-{hi:g} Hz tool velocity {state.rms * 1e3:.1f} mm/s "
            f"({state.ratio:.0%} of {state.threshold * 1e3:g} mm/s)")
    if state.last is not None:
        text += f" · last at t = {state.last.t:.2f} s: {state.last.action}"
    return text


class StatusLine:
    """A markdown widget holding the status text."""

    def __init__(self, gui) -> None:
        # No panel label: the header keeps viser's "Connecting..."/"Connected" state.
        self.handle = gui.add_markdown("Starting...")

    @property
    def content(self) -> str:
        return self.handle.content

    def show(self, text: str) -> None:
        if self.handle.content != text:
            self.handle.content = text


__all__ = ["StatusLine", "stability_text", "status_markdown", "tare_text"]
