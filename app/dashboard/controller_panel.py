"""The Controller folder: which control law runs, beside the rendering, and what it cannot render.

Contract.  The menu posts ``ControlLoop.set_controller``: the law is built
and refused in the caller's thread (a refusal reverts the menu and says
why), and started from the current state between two ticks.  Whatever
changed the law (this menu, another browser, a program), :meth:`ControllerPanel.follow`
sees it in the snapshot: the menu, the note, the envelope map and the
admittance sliders follow it.  A slider whose term the law does not render
is greyed, and one it renders with a caveat keeps working; both give the
reason in their hint (``app.controllers.ControllerSpec.limitations``).

Keys 1-5 (``CONTROLLER_HOTKEYS``, viser's command palette, Ctrl+K) switch
the law like the menu does, and work while the mouse holds or drags the
gizmo: a hand on the mouse cannot also open the menu.
"""

from __future__ import annotations

import threading

from controller.validation import choice

from app.choices import DEFAULT_CONTROLLER
from app.controllers import controller_spec

from .parameters import PARAMETER_SPECS
from .widgets import Widgets

#: Menu labels of ``app.choices.CONTROLLER_NAMES``.
CONTROLLER_LABELS = {
    "vdc": "VDC, flexible joints (eqs. 24-41)",
    "vdc_rigid": "VDC, rigid joints (eqs. 38-41)",
    "torque_feedback_impedance": "torque-feedback impedance (Albu-Schäffer, Ott)",
    "position_admittance": "position-mode admittance (ros2_controllers)",
    "operational_space_impedance": "operational-space impedance (Khatib, Franka)",
}

#: The key that switches to each law (a viser command-palette hotkey, no modifier).
CONTROLLER_HOTKEYS = {name: str(i) for i, name in enumerate(CONTROLLER_LABELS, start=1)}


def limitations(name: str) -> dict[str, str]:
    """What law ``name`` does not render as asked, by admittance term, with
    the reason (``app.controllers.ControllerSpec.limitations``)."""
    return {lim.term: lim.reason for lim in controller_spec(name).limitations}


def not_rendered(reason: str) -> bool:
    """The limitation's term is not rendered at all (its slider is greyed),
    rather than rendered with a caveat (its slider keeps working)."""
    return reason.startswith(("not rendered", "not read"))


def controller_note(name: str, rendering: str) -> str:
    """The text under the menu: the law, the rendering, and what it does not render."""
    lines = [f"**{name}**: {controller_spec(name).summary} (`app/controllers.py`). "
             f"Rendering **{rendering}** (`app/rendering.py`; chosen at start with "
             "`vdc-lab --rendering`)."]
    for term, reason in limitations(name).items():
        lines.append(f"*{term}*: {reason}")
    return "  \n".join(lines)


class ControllerPanel:
    """Builds the Controller folder in the current GUI container.

    Args:
        gui: ``server.gui``.
        loop: the control loop (``set_controller``, ``envelope``).
        widgets: where the menu is registered (the admittance sliders are looked up there).
        snap: the loop's snapshot at start.
        on_law: called with the snapshot each time the running law is a new one
            (the envelope panel follows it).
    """

    def __init__(self, gui, loop, widgets: Widgets, snap, on_law=lambda snap: None) -> None:
        self.loop = loop
        self.widgets = widgets
        self.on_law = on_law
        self._lock = threading.Lock()
        self.shown = getattr(snap, "controller", DEFAULT_CONTROLLER)
        with gui.add_folder("Controller"):
            label = CONTROLLER_LABELS[self.shown]
            keys = ", ".join(f"{k}: {n}" for n, k in CONTROLLER_HOTKEYS.items())
            widgets.add("controller",
                        gui.add_dropdown("Controller", tuple(CONTROLLER_LABELS.values()),
                                         initial_value=label,
                                         hint=f"Keys switch the law, also while dragging ({keys})"),
                        label, self._set_controller)
            self.note = gui.add_markdown(controller_note(self.shown, snap.rendering))
        #: The command-palette entry of each law, by name (its key: ``CONTROLLER_HOTKEYS``).
        self.commands = {}
        for name, key in CONTROLLER_HOTKEYS.items():
            command = self.commands[name] = gui.add_command(
                f"Controller: {CONTROLLER_LABELS[name]}", hotkey=key,
                description=controller_spec(name).summary)
            command.on_trigger(lambda event, name=name: self.choose(name, event.client))

    def choose(self, name: str, client=None) -> None:
        """Switch to law ``name`` as the menu would (its hotkey; a refusal is
        reported to ``client`` and the menu keeps the running law)."""
        self.widgets.choose("controller", CONTROLLER_LABELS[name], client)

    def observed(self, snap) -> dict:
        """The menu's value for the loop's snapshot (for ``Widgets.sync``)."""
        return {"controller": CONTROLLER_LABELS.get(getattr(snap, "controller", None))}

    def follow(self, snap) -> bool:
        """Show the law ``snap`` runs, if it is a new one; True if it was."""
        name = getattr(snap, "controller", DEFAULT_CONTROLLER)
        with self._lock:  # the publisher and a caller: the one that sees the change shows it all
            if name == self.shown:
                return False
            self.shown = name
            self.note.content = controller_note(name, snap.rendering)
            self.grey_unrendered()
            self.on_law(snap)
        return True

    def grey_unrendered(self) -> None:
        """Grey the sliders of the terms the shown law does not render; every
        slider of a term it renders only with a caveat keeps working, and each
        says why in its hint (the dashboard calls this once the sliders exist)."""
        name = self.shown
        missing = limitations(name)
        for spec in PARAMETER_SPECS:
            field = self.widgets.fields.get(spec.label)
            if field is None:
                continue
            reason = missing.get(spec.field)
            field.handle.disabled = reason is not None and not_rendered(reason)
            field.handle.hint = None if reason is None else f"{name}: {spec.field} {reason}"

    def _set_controller(self, label) -> str:
        name = {v: k for k, v in CONTROLLER_LABELS.items()}[
            choice(label, "controller", CONTROLLER_LABELS.values())]
        self.loop.set_controller(name)
        return label


__all__ = ["CONTROLLER_HOTKEYS", "CONTROLLER_LABELS", "ControllerPanel", "controller_note", "limitations", "not_rendered"]
