"""The Admittance folder: presets, one slider per M_d, D_d, K_d axis, rotation, derived gains.

Contract: every setter validates the value against its widget's range
(``controller.validation``), builds the new ``AdmittanceParameters`` from
what the widgets show and posts it with ``ControlLoop.set_admittance``.  The preset menu names the preset
whose values the widgets hold (at start too), "(custom)" when none matches.  A preset outside a slider's
range is refused as a whole.  The ζ boxes (one per axis) show
D_d / (2√(M_d K_d)) and, typed in, set D_d from ζ (``controller.damping``);
where M_d K_d = 0 they read "undefined" and refuse a ζ.  When the loop
refuses an admittance, ``on_refused`` gets it (the envelope panel shows why).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.damping import damping_from_ratio
from controller.errors import InvalidParameter, VdcError
from controller.validation import finite_number

from .parameters import (AXES, ORIENTATION_LABELS, PARAM_FIELDS, PARAMETER_SPECS, ParameterSpec,
                         damping_ratios, format_ratio, lambda_markdown, parameter_value, spec_for,
                         with_parameter)
from .presets import CUSTOM, Preset, matching_preset
from .widgets import Widgets


def zeta_key(axis: int) -> str:
    """The widget key of the damping-ratio box of ``axis``."""
    return f"zeta_{AXES[axis]}"


class AdmittancePanel:
    """Builds the Admittance folder in the current GUI container.

    Args:
        gui: ``server.gui``.
        loop: the control loop.
        widgets: where the widgets are registered.
        presets: the preset menu's entries.
        params: the loop's parameters at start.
        on_refused: called with every admittance the loop refused.
    """

    def __init__(self, gui, loop, widgets: Widgets, presets: tuple[Preset, ...],
                 params: AdmittanceParameters,
                 on_refused: Callable[[AdmittanceParameters], None] = lambda params: None) -> None:
        self.loop = loop
        self.on_refused = on_refused
        self.widgets = widgets
        self.presets = presets
        with gui.add_folder("Admittance"):
            names = (CUSTOM, *(p.name for p in presets))
            match = matching_preset(presets, params)
            name = CUSTOM if match is None else match.name
            preset = gui.add_dropdown("Preset", names, initial_value=name)
            self.preset_note = gui.add_markdown("" if match is None else match.note)
            widgets.add("preset", preset, name, self._apply_preset)
            self.lambdas = gui.add_markdown(lambda_markdown(params))
            with gui.add_folder("Translation (world x, y, z)"):
                for spec in PARAMETER_SPECS[:9]:
                    self._add_slider(gui, spec, params)
            with gui.add_folder("Damping ratio (instead of D_d)"):
                gui.add_markdown("Type ζ for an axis: D_d = 2 ζ √(M_d K_d) is set "
                                 "(needs M_d, K_d > 0 on that axis).")
                zeta = damping_ratios(params)[0]
                for axis, name in enumerate(AXES):
                    text = format_ratio(zeta[axis])
                    self.widgets.add(zeta_key(axis),
                                     gui.add_text(f"ζ {name} [-]", initial_value=text),
                                     text, lambda v, a=axis: self._set_ratio(a, v))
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
        """The loop's parameters changed elsewhere: new gains, the preset they match."""
        self._show_derived(params)
        self._name_preset(params)

    def _show_derived(self, params: AdmittanceParameters, keep: int | None = None) -> None:
        """Gains table and ζ boxes for ``params`` (``keep``: the axis being typed in)."""
        self.lambdas.content = lambda_markdown(params)
        zeta = damping_ratios(params)[0]
        for axis in range(3):
            if axis != keep:
                self.widgets.show(zeta_key(axis), format_ratio(zeta[axis]))

    def _name_preset(self, params: AdmittanceParameters) -> None:
        """The preset menu names the preset ``params`` match, else "(custom)"."""
        match = matching_preset(self.presets, params)
        name = CUSTOM if match is None else match.name
        if self.widgets["preset"].good != name:
            self.widgets.show("preset", name)
            self.preset_note.content = "" if match is None else match.note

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

    def _post(self, params: AdmittanceParameters) -> None:
        """Post ``params`` to the loop; a refusal goes to ``on_refused`` and is raised."""
        try:
            self.loop.set_admittance(params)
        except VdcError:
            self.on_refused(params)
            raise

    def _send(self, params: AdmittanceParameters, keep: int | None = None) -> None:
        """Post hand-edited parameters; the preset menu names the preset they
        match ("(custom)" for none)."""
        self._post(params)
        self._show_derived(params, keep)
        self._name_preset(params)

    def _set_ratio(self, axis: int, text) -> str:
        """ζ typed for ``axis``: set D_d = 2 ζ √(M_d K_d) on that axis."""
        try:
            zeta = float(str(text).strip())
        except ValueError:
            raise InvalidParameter(f"ζ {AXES[axis]} must be a number, got {text!r}") from None
        current = self.current()
        M = float(current.M_d[axis])
        K = float(current.K_d[axis])
        D = float(damping_from_ratio([zeta], [M], [K])[0])
        spec = spec_for("D_d", axis)
        if not spec.low <= D <= spec.high:
            raise InvalidParameter(
                f"ζ {AXES[axis]} = {zeta:g} needs D_d = {D:.6g} N s/m, outside the D_d range "
                f"[{spec.low:g}, {spec.high:g}]")
        self._send(with_parameter(current, spec, D), keep=axis)
        self.widgets.sent_by_us(spec.label, D)
        return format_ratio(damping_ratios(self.current())[0][axis])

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
        self._post(preset.params)
        for spec in PARAMETER_SPECS:
            self.widgets.sent_by_us(spec.label, parameter_value(preset.params, spec))
        self.widgets.sent_by_us("orientation", ORIENTATION_LABELS[preset.params.orientation])
        self._show_derived(preset.params)
        self.preset_note.content = preset.note
        return name


__all__ = ["AdmittancePanel", "zeta_key"]
