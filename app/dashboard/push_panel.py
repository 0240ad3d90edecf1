"""The "Scripted push" folder: a known wrench on one axis, and the motion against the desired one.

Contract.  :func:`build_push_panel` builds the folder in the current GUI
container.  "Start push" makes a :class:`~app.push.PushProfile` of the
boxes (refused with the reason, visibly, if a value is bad or a push already
runs) and posts it with ``loop.start_push``: the 1 kHz thread adds it to the
human wrench each tick, so a mouse drag still adds its own.  ``show``
(called by the publisher at the plot rate) redraws, while the push runs and
after it, the measured motion on the axis over the analytic response of the
admittance in force at its start (``app.push.compare_push``), the error in
words, and for chirp and multisine the measured frequency response over the
desired one.
"""

from __future__ import annotations

import threading

import numpy as np

from controller.errors import VdcError
from controller.validation import choice, finite_number, whole_number

from app.push import PUSH_AXES, PUSH_SHAPES, PushProfile, compare_push

from .widgets import Widgets

#: Most points sent per curve (the CSV export holds exactly these).
MAX_POINTS = 2000
MEASURED, DESIRED = "rgb(31,119,180)", "rgb(214,39,40)"
_DEFAULTS = {"push_axis": "fz", "push_shape": "step", "push_amplitude": 10.0,
             "push_duration": 2.0, "push_pulse_width": 0.1, "push_f_min": 0.5,
             "push_f_max": 5.0, "push_periods": 4}


class PushPanel:
    """The folder's state and actions (module docstring); made by :func:`build_push_panel`."""

    def __init__(self, loop, widgets: Widgets) -> None:
        self.loop = loop
        self.widgets = widgets
        self.comparison = None
        self._shown = None
        # The publisher thread and a direct ``update_plots`` may both redraw:
        # the key must never be seen before the comparison it stands for.
        self._lock = threading.Lock()

    def profile(self) -> PushProfile:
        """The push the boxes describe (``InvalidParameter`` if they do not make one)."""
        g = {k: self.widgets[k].good for k in _DEFAULTS}
        return PushProfile(axis=g["push_axis"], shape=g["push_shape"], amplitude=g["push_amplitude"],
                           duration=g["push_duration"], pulse_width=g["push_pulse_width"],
                           f_min=g["push_f_min"], f_max=g["push_f_max"], periods=g["push_periods"])

    def start(self, client=None) -> bool:
        """Post the boxes' push to the loop; False (and a visible refusal) if it is refused."""
        try:
            self.loop.start_push(self.profile())
        except VdcError as exc:
            self.widgets.refuse(client, "Push refused", str(exc))
            return False
        self.result.content = "Push posted: starts at the next tick."
        return True

    def show(self) -> None:
        """Redraw the plots and the error from the loop's push trace (if it changed)."""
        with self._lock:
            trace = self.loop.push_trace()
            if trace is None or len(trace.t) == 0:
                return
            key = (id(trace.profile), len(trace.t), trace.state, float(trace.motion[-1]))
            if key == self._shown:
                return
            c = self.comparison = compare_push(trace)
            self.motion_plot.series, self.motion_plot.data = motion_curves(c)
            if c.frf is not None:
                self.frf_plot.series, self.frf_plot.data = frf_curves(c)
                self.frf_plot.visible = True
            self.result.content = c.summary()
            self._shown = key


def motion_curves(c) -> tuple[tuple, tuple]:
    """(series, data) of the motion plot of a ``PushComparison``: measured and
    desired against t, every n-th row (at most ``MAX_POINTS``)."""
    every = max(1, int(np.ceil(len(c.t) / MAX_POINTS)))
    rows = slice(None, None, every)
    unit = "m" if c.trace.profile.axis[0] == "f" else "rad"
    series = ({"label": "t [s]"},
              {"label": f"measured [{unit}]", "stroke": MEASURED, "width": 1.5},
              {"label": f"desired [{unit}]", "stroke": DESIRED, "width": 1.5, "dash": (6, 4)})
    return series, (c.t[rows], c.measured[rows], c.desired[rows])


def frf_curves(c) -> tuple[tuple, tuple]:
    """(series, data) of the frequency-response plot: |H| measured and desired [dB] at the lines."""
    series = ({"label": "f [Hz]"},
              {"label": "|H| measured [dB]", "stroke": MEASURED, "width": 1.5},
              {"label": "|H_d| desired [dB]", "stroke": DESIRED, "width": 1.5, "dash": (6, 4)})
    return series, (c.frf.frequency, 20 * np.log10(np.abs(c.frf.response)),
                    20 * np.log10(np.abs(c.desired_frf)))


def build_push_panel(gui, loop, widgets: Widgets) -> PushPanel:
    """The "Scripted push" folder in the current GUI container (module docstring)."""
    panel = PushPanel(loop, widgets)
    add, d = widgets.add, _DEFAULTS
    with gui.add_folder("Scripted push", expand_by_default=False):
        gui.add_markdown("A known wrench on one axis of the human wrench at {E} (world axes), added "
                         "to the drag's; the plot lays the tool's motion over the desired "
                         "admittance's response 1/(M s² + D s + K) to the same force.")
        add("push_axis", gui.add_dropdown("Push axis", PUSH_AXES, initial_value=d["push_axis"]),
            d["push_axis"], lambda v: choice(v, "push axis", PUSH_AXES))
        add("push_shape", gui.add_dropdown("Push shape", PUSH_SHAPES, initial_value=d["push_shape"]),
            d["push_shape"], lambda v: choice(v, "push shape", PUSH_SHAPES))
        for key, label, step in (("push_amplitude", "Amplitude [N or N m]", 0.5),
                                 ("push_duration", "Duration [s]", 0.1),
                                 ("push_pulse_width", "Pulse width [s]", 0.01),
                                 ("push_f_min", "f_min [Hz] (chirp, multisine)", 0.1),
                                 ("push_f_max", "f_max [Hz] (chirp, multisine)", 0.1)):
            add(key, gui.add_number(label, initial_value=d[key], step=step), d[key],
                lambda v, label=label: finite_number(v, label))
        add("push_periods", gui.add_number("Periods (chirp, multisine)", initial_value=d["push_periods"],
                                           min=3, max=100, step=1),
            d["push_periods"], lambda v: whole_number(v, "periods", 3, 100))
        gui.add_button("Start push").on_click(lambda event: panel.start(event.client))
        gui.add_button("Stop push").on_click(lambda event: loop.stop_push())
        panel.result = gui.add_markdown("No push yet.")
        panel.motion_plot = gui.add_uplot(
            data=(np.zeros(2), np.zeros(2), np.zeros(2)),
            series=({"label": "t [s]"}, {"label": "measured"}, {"label": "desired"}),
            title="Push: measured vs desired motion", scales={"x": {"time": False, "auto": True}},
            legend={"show": True}, aspect=1.6, axes=({"label": "t [s]"}, {"label": "[m] or [rad]"}))
        panel.frf_plot = gui.add_uplot(
            data=(np.array([1.0, 2.0]), np.zeros(2), np.zeros(2)),
            series=({"label": "f [Hz]"}, {"label": "measured"}, {"label": "desired"}),
            title="Push: frequency response, measured vs desired",
            scales={"x": {"time": False, "auto": True}}, legend={"show": True}, aspect=1.6,
            axes=({"label": "f [Hz]"}, {"label": "[dB re 1 m/N or 1 rad/(N m)]"}), visible=False)
    return panel


__all__ = ["PushPanel", "build_push_panel"]
