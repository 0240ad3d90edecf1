"""The Admittance folder: presets, one slider per M_d, D_d, K_d axis, rotation, derived gains.

Contract: every setter validates the value against its widget's range
(``controller.validation``), builds the new ``AdmittanceParameters`` from
what the widgets show and posts it with ``ControlLoop.set_admittance``; a
hand edit turns the preset menu to "(custom)".  A preset outside a slider's
range is refused as a whole.
"""

from __future__ import annotations

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter
from controller.validation import finite_number

from .parameters import (ORIENTATION_LABELS, PARAM_FIELDS, PARAMETER_SPECS, ParameterSpec,
                         lambda_markdown, parameter_value, with_parameter)
from .presets import CUSTOM, Preset
from .widgets import Widgets


class AdmittancePanel:
    """Builds the Admittance folder in the current GUI container.

    Args:
        gui: ``server.gui``.
        loop: the control loop.
        widgets: where the widgets are registered.
        presets: the preset menu's entries.
        params: the loop's parameters at start.
    """

    def __init__(self, gui, loop, widgets: Widgets, presets: tuple[Preset, ...],
                 params: AdmittanceParameters) -> None:
        self.loop = loop
        self.widgets = widgets
        self.presets = presets
        with gui.add_folder("Admittance"):
            names = (CUSTOM, *(p.name for p in presets))
            preset = gui.add_dropdown("Preset", names, initial_value=CUSTOM)
            self.preset_note = gui.add_markdown("")
            widgets.add("preset", preset, CUSTOM, self._apply_preset)
            self.lambdas = gui.add_markdown(lambda_markdown(params))
            with gui.add_folder("Translation (world x, y, z)"):
                for spec in PARAMETER_SPECS[:9]:
                    self._add_slider(gui, spec, params)
            with gui.add_folder("Rotation (all axes)"):
                label = ORIENTATION_LABELS.get(params.orientation, ORIENTATION_LABELS["hold"])
                widgets.add("orientation",
                            gui.add_dropdown("Orientation", tuple(ORIENTATION_LABELS.values()),
                                             initial_value=label),
                            label, self._set_orientation)
                for spec in PARAMETER_SPECS[9:]:
                    self._add_slider(gui, spec, params)

    def _add_slider(self, gui, spec: ParameterSpec, params: AdmittanceParameters) -> None:
        value = parameter_value(params, spec)
        handle = gui.add_slider(spec.label, min=spec.low, max=spec.high, step=spec.step,
                                initial_value=min(max(value, spec.low), spec.high))
        self.widgets.add(spec.label, handle, value, lambda v, s=spec: self._set_parameter(s, v))

    def observed(self, params: AdmittanceParameters) -> dict:
        """Widget values for the loop's ``params`` (for ``Widgets.sync``)."""
        values = {spec.label: parameter_value(params, spec) for spec in PARAMETER_SPECS}
        values["orientation"] = ORIENTATION_LABELS.get(params.orientation)
        return values

    def changed_behind_our_back(self, params: AdmittanceParameters) -> None:
        """The loop's parameters changed elsewhere: new gains, preset "(custom)"."""
        self.lambdas.content = lambda_markdown(params)
        self._mark_custom()

    def _mark_custom(self) -> None:
        if self.widgets["preset"].good != CUSTOM:
            self.widgets.show("preset", CUSTOM)
            self.preset_note.content = ""

    # Each setter validates, posts to the loop and returns the accepted value,
    # or raises VdcError (then the widget is reverted).
    def current(self) -> AdmittanceParameters:
        """What the widgets show (accepted values), as AdmittanceParameters."""
        base = self.loop.snapshot().admittance
        values = {k: np.array(getattr(base, k), float).reshape(3) for k in PARAM_FIELDS}
        for spec in PARAMETER_SPECS:
            good = self.widgets[spec.label].good
            if spec.axis is None:
                values[spec.field][:] = good
            else:
                values[spec.field][spec.axis] = good
        orientation = {v: k for k, v in ORIENTATION_LABELS.items()}.get(
            self.widgets["orientation"].good, base.orientation)
        return base.replace(orientation=orientation, **values)

    def _send(self, params: AdmittanceParameters) -> None:
        """Post hand-edited parameters; the preset menu then reads "(custom)"."""
        self.loop.set_admittance(params)
        self.lambdas.content = lambda_markdown(params)
        self._mark_custom()

    def _set_parameter(self, spec: ParameterSpec, value) -> float:
        x = finite_number(value, spec.label, spec.low, spec.high)
        self._send(with_parameter(self.current(), spec, x))
        return x

    def _set_orientation(self, label) -> str:
        mode = {v: k for k, v in ORIENTATION_LABELS.items()}.get(label)
        if mode is None:
            raise InvalidParameter(f"unknown orientation mode {label!r}; "
                                   f"choose one of {list(ORIENTATION_LABELS.values())}")
        self._send(self.current().replace(orientation=mode))
        return label

    def _apply_preset(self, name) -> str:
        if name == CUSTOM:
            self.preset_note.content = ""
            return name
        preset = next((p for p in self.presets if p.name == name), None)
        if preset is None:
            raise InvalidParameter(f"unknown preset {name!r}; choose one of "
                                   f"{[p.name for p in self.presets]}")
        for spec in PARAMETER_SPECS:
            v = parameter_value(preset.params, spec)
            if not spec.low <= v <= spec.high:
                raise InvalidParameter(f"preset {name!r}: {spec.label} = {v:g} is outside the "
                                       f"slider range [{spec.low:g}, {spec.high:g}]")
        self.loop.set_admittance(preset.params)
        for spec in PARAMETER_SPECS:
            self.widgets.sent_by_us(spec.label, parameter_value(preset.params, spec))
        self.widgets.sent_by_us("orientation", ORIENTATION_LABELS[preset.params.orientation])
        self.lambdas.content = lambda_markdown(preset.params)
        self.preset_note.content = preset.note
        return name


__all__ = ["AdmittancePanel"]
