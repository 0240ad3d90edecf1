"""The Sensors & stability folder: tare buttons, the live stability watch, the null-space sliders.

Contract: the buttons and sliders only post commands (``ControlLoop.tare``,
``ControlLoop.set_posture_gains``); a refusal (the arm moves, a value out of
range) raises ``VdcError`` there and is reported like any refused input
(``Widgets.refuse``: a red notification and the status line).
``BenchPanel.show(snap)`` redraws the watch's indicator from a snapshot
(the publisher thread, 10 Hz); the tare times are in the status line.
"""

from __future__ import annotations

from controller.errors import VdcError
from controller.posture import MAX_POSTURE_DAMPING, MAX_POSTURE_STIFFNESS, check_posture_gains

from app.tare import TARE_NAMES

from .widgets import Widgets

#: Widget keys and labels of the posture sliders.
POSTURE_STIFFNESS = ("posture_stiffness", "Posture stiffness k_p [1/s]")
POSTURE_DAMPING = ("posture_damping", "Posture damping k_v [-]")


def stability_markdown(state) -> str:
    """The watch's indicator: a bar of the band RMS against the threshold, and the last event."""
    if state is None:
        return "Stability watch: not running"
    ratio = state.ratio
    filled = min(10, int(round(10 * min(ratio, 1.0))))
    mark = "🟥" if ratio >= 1.0 else ("🟧" if ratio >= 0.5 else "🟩")
    lo, hi = state.band_hz
    text = (f"**Stability watch** {mark * filled}{'⬜' * (10 - filled)} "
            f"{state.rms * 1e3:.1f} / {state.threshold * 1e3:g} mm/s  \n"
            f"{lo:g}-{hi:g} Hz band RMS of the tool velocity; fired {state.firings}×")
    if state.last is not None:
        text += f"  \nlast, t = {state.last.t:.2f} s: {state.last.message}"
    return text


class BenchPanel:
    """Builds the folder in the current GUI container.

    Args:
        gui: ``server.gui``.
        loop: the control loop.
        widgets: where the sliders are registered.
        snap: the loop's snapshot at start.
    """

    def __init__(self, gui, loop, widgets: Widgets, snap) -> None:
        self.loop = loop
        self.widgets = widgets
        with gui.add_folder("Sensors and stability"):
            gui.add_markdown("Zero a sensor at the current pose, with the arm at rest and "
                             "nothing touching the tool (refused while it moves or is pushed).")
            self.tare_buttons = {}
            for kind, name in TARE_NAMES.items():
                button = gui.add_button(f"Zero the {name}")
                button.on_click(lambda event, k=kind: self.tare(k, event.client))
                self.tare_buttons[kind] = button
            self.indicator = gui.add_markdown(stability_markdown(snap.stability))
            with gui.add_folder("Null-space posture"):
                gui.add_markdown("Pulls the elbow toward its posture at reset (k_p) and resists "
                                 "self-motion (k_v) without moving the tool (eq. 35); blended "
                                 "in like the admittance.")
                kp, kv = snap.posture if snap.posture is not None else (2.0, 0.0)
                for (key, label), value, high, step in (
                        (POSTURE_STIFFNESS, kp, MAX_POSTURE_STIFFNESS, 0.1),
                        (POSTURE_DAMPING, kv, MAX_POSTURE_DAMPING, 0.01)):
                    handle = gui.add_slider(label, min=0.0, max=high, step=step,
                                            initial_value=min(max(value, 0.0), high))
                    widgets.add(key, handle, value, lambda v, k=key: self._set_posture(k, v))

    def tare(self, kind: str, client=None) -> bool:
        """Post a tare; False (and the refusal shown) when the loop refuses it."""
        try:
            self.loop.tare(kind)
        except VdcError as exc:
            self.widgets.refuse(client, f"Zero the {TARE_NAMES.get(kind, kind)}: refused", str(exc))
            return False
        return True

    def _set_posture(self, key: str, value) -> float:
        kp = self.widgets[POSTURE_STIFFNESS[0]].good
        kv = self.widgets[POSTURE_DAMPING[0]].good
        kp, kv = check_posture_gains(value if key == POSTURE_STIFFNESS[0] else kp,
                                     value if key == POSTURE_DAMPING[0] else kv)
        self.loop.set_posture_gains(kp, kv)
        return kp if key == POSTURE_STIFFNESS[0] else kv

    def observed(self, snap) -> dict:
        """Slider values for the loop's snapshot (for ``Widgets.sync``)."""
        if snap.posture is None:
            return {}
        return {POSTURE_STIFFNESS[0]: float(snap.posture[0]), POSTURE_DAMPING[0]: float(snap.posture[1])}

    def show(self, snap) -> None:
        text = stability_markdown(snap.stability)
        if self.indicator.content != text:
            self.indicator.content = text


__all__ = ["BenchPanel", "POSTURE_DAMPING", "POSTURE_STIFFNESS", "stability_markdown"]
