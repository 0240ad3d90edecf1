"""Replay: a second recording overlaid on the first, on the same axes.

Contract.  :func:`overlay_curves` puts one quantity of two logs on one time
axis, the time since each log's first tick [s]: log A's ticks (every n-th,
at most ``MAX_POINTS``) over the span both logs cover, log B linearly
interpolated at them.  It knows nothing of the GUI.  :func:`build_overlay`
builds the "Overlay a second log" part of the replay folder: open B (a path
on this machine or an upload; a bad file is refused and the old B stays),
pick the quantity, and the plot shows A solid and B dashed (the two
controllers, or the two admittances, of two runs).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from controller.errors import InvalidParameter, VdcError
from controller.validation import choice

from app.runtime.recording import RunLog, load_log

MAX_POINTS = 2000
#: label -> (field, column, unit)
QUANTITIES = {
    **{f"{a} [m]": ("x", i, "m") for i, a in enumerate("xyz")},
    **{f"{a}_d [m]": ("x_d", i, "m") for i, a in enumerate("xyz")},
    **{f"f_true {a} [N]": ("f_true", i, "N") for i, a in enumerate("xyz")},
    **{f"f_est {a} [N]": ("f_est", i, "N") for i, a in enumerate("xyz")},
    **{f"f_human {a} [N]": ("f_human", i, "N") for i, a in enumerate("xyz")},
}


def overlay_curves(a: RunLog, b: RunLog, quantity: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t since start [s], A's values, B's values at those times) of ``quantity`` (``QUANTITIES``)."""
    field, col, _ = QUANTITIES[choice(quantity, "overlay quantity", QUANTITIES)]
    for run in (a, b):
        if field not in run.fields:
            raise InvalidParameter(f"log {run.name} has no {field!r} field; it has {sorted(run.fields)}")
    ta, tb = a.t - a.start, b.t - b.start
    span = min(ta[-1], tb[-1])
    rows = np.flatnonzero(ta <= span + 1e-9)
    rows = rows[::max(1, int(np.ceil(rows.size / MAX_POINTS)))]
    width = col + 1
    ya = a.get(field, width)[rows, col]
    yb = np.interp(ta[rows], tb, b.get(field, width)[:, col])
    return ta[rows], ya, yb


class Overlay:
    """The overlay's state; made by :func:`build_overlay`."""

    def __init__(self, widgets, current: Callable[[], RunLog | None]) -> None:
        self.widgets = widgets
        self.current = current
        self.second: RunLog | None = None

    def open(self, source, name: str | None = None) -> RunLog:
        """Load log B (path or bytes) and redraw; ``InvalidParameter`` keeps the old B."""
        run = load_log(source, name)
        a = self.current()
        if a is not None:
            overlay_curves(a, run, self.widgets["overlay_quantity"].good)  # refuses before B changes
        self.second = run
        self.redraw()
        return run

    def redraw(self, quantity: str | None = None) -> None:
        """Draw A (the replayed log) and B for ``quantity`` (default: the chosen one);
        nothing without both."""
        a, b = self.current(), self.second
        if a is None or b is None:
            self.title.content = ("Overlay: open a second log." if b is None
                                  else f"Overlay: B = `{b.name}`; open a log to replay (A).")
            return
        quantity = quantity or self.widgets["overlay_quantity"].good
        t, ya, yb = overlay_curves(a, b, quantity)
        self.plot.series = ({"label": "t since start [s]"},
                            {"label": f"A {a.name}", "stroke": "rgb(31,119,180)", "width": 1.5},
                            {"label": f"B {b.name}", "stroke": "rgb(214,39,40)", "width": 1.5,
                             "dash": (6, 4)})
        self.plot.data = (t, ya, yb)
        self.plot.axes = ({"label": "t since start [s]"}, {"label": quantity})
        self.title.content = (f"Overlay of `{quantity}`: A = `{a.name}`, B = `{b.name}` over "
                              f"{t[-1]:.3f} s (B interpolated at A's ticks)")

    def _set_quantity(self, value) -> str:
        self.redraw(choice(value, "overlay quantity", QUANTITIES))
        return value

    def _open_path(self, client) -> None:
        path = self.widgets["overlay_path"].good.strip()
        try:
            if not path:
                raise VdcError("type the path of the second log first")
            self.open(path)
        except VdcError as exc:
            self.widgets.refuse(client, "Overlay refused", str(exc))

    def _open_upload(self, client) -> None:
        upload = self.upload.value
        try:
            self.open(bytes(upload.content), upload.name or "upload")
        except VdcError as exc:
            self.widgets.refuse(client, "Overlay refused", str(exc))


def build_overlay(gui, widgets, current: Callable[[], RunLog | None]) -> Overlay:
    """The overlay widgets and plot in the current GUI container; ``current()`` is log A."""
    overlay = Overlay(widgets, current)
    first = next(iter(QUANTITIES))
    with gui.add_folder("Overlay a second log", expand_by_default=False):
        overlay.title = gui.add_markdown("Overlay: open a second log.")
        widgets.add("overlay_path", gui.add_text("Second log (.npz) on this machine", initial_value=""),
                    "", lambda v: v if isinstance(v, str) else "")
        gui.add_button("Open second log").on_click(lambda event: overlay._open_path(event.client))
        overlay.upload = gui.add_upload_button("Upload a second log (.npz)", mime_type="*/*")
        overlay.upload.on_upload(lambda event: overlay._open_upload(event.client))
        widgets.add("overlay_quantity", gui.add_dropdown("Quantity", tuple(QUANTITIES), initial_value=first),
                    first, overlay._set_quantity)
        overlay.plot = gui.add_uplot(
            data=(np.zeros(2), np.zeros(2), np.zeros(2)),
            series=({"label": "t since start [s]"}, {"label": "A"}, {"label": "B"}),
            title="Replay overlay: A vs B", scales={"x": {"time": False, "auto": True}},
            legend={"show": True}, aspect=1.6, axes=({"label": "t since start [s]"}, {"label": first}))
    return overlay


__all__ = ["MAX_POINTS", "Overlay", "QUANTITIES", "build_overlay", "overlay_curves"]
