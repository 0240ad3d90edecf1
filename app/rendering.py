"""How the admittance is rendered: the paper's structure, or the compensated one.

``"paper"`` is the controller as the paper builds it: the admittance of
eq. (19) gives the required velocity, and the object's required wrench at
{E} is the *desired* one, ``E F_r = T f_d`` (eq. 28).  The measured wrench
then reaches the arm only through the admittance; the human's push itself is
a disturbance that the VDC's velocity feedback must reject.  The frequency
response (README, "Rendered admittance") measured what that costs: with the
desired tool motion frozen, the arm still gives 2e-5 to 7e-5 m per newton
over 0.4-3 Hz, more than the section 5.3 set's desired 200 kg / 15 kN/m
allows, so the desired mass is barely rendered.

``"compensated"`` changes five things, each measured in the README:

* the virtual mass-spring-damper form of the admittance
  (``AdmittanceParameters.form = "virtual_model"``) instead of eq. (19): no
  measured acceleration is fed back, and the force noise is integrated by
  the virtual mass rather than passed on;
* the measured wrench is compensated: ``E F_r = -(f_e - f_d) - f_d`` instead
  of eq. (28) (``FeedbackGains.wrench_feedforward = 1``), so the motors hold the
  human's push and the arm moves only as the admittance asks;
* the wrench reaches the admittance unfiltered (``wrench_cutoff_hz = 0``):
  the 10 Hz low-pass alone is 8° of phase at 1 Hz.  Fed by the wrist F/T
  sensor it is low-passed at 30 Hz instead: the sensor also reads the
  gripper's inertial force, and compensating that unfiltered put a motor at
  its peak torque in 98 % of the ticks of every FRF run;
* the momentum observer runs at ``K_I = 200 1/s`` (its first-order lag is
  ``atan(w / K_I)``: 5° at 2.8 Hz instead of 1.4 Hz at 100 1/s);
* the virtual model is tracked ahead by the force path's known delay at low
  frequency (``AdmittanceParameters.virtual_lead``, ``force_delay``):
  ``1 / K_I`` fed by the observer, the 30 Hz Butterworth's group delay
  ``sqrt(2) / (2 pi 30 Hz)`` fed by the sensor, 0 by the ground truth.

The paper's rendering stays the default: the paper's experiments reproduce
the paper's controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter
from controller.gains import VdcGains
from controller.observer import DEFAULT_OBSERVER_GAIN
from controller.validation import choice
from controller.wrench_dead_band import WrenchDeadBandParameters

from app.choices import DEFAULT_FORCE_SOURCE, RENDERING_NAMES


@dataclass(frozen=True, kw_only=True)
class Rendering:
    """One way of rendering the admittance (module docstring).

    Every setting but ``name`` defaults to "leave the controller as it is".
    A setting the rendering gives is a default for the loop: a value the
    configuration gives explicitly wins (``SimulationConfig``, "Precedence").

    Attributes:
        name: one of ``app.choices.RENDERING_NAMES``; it picks the measured
            envelope (``app.envelope_assets``), so a study's variant of a
            rendering keeps its name.
        form: ``AdmittanceParameters.form`` imposed on every admittance, or
            None to keep the one given.
        virtual_tracking_gain: ``k_t`` of the virtual-model form [1/s].
        wrench_feedforward: ``FeedbackGains.wrench_feedforward`` [-], or None to keep.
        wrench_cutoff_hz: ``FilterSettings.wrench_cutoff_hz`` [Hz], or None to keep.
        sensor_wrench_cutoff_hz: the same when the F/T sensor feeds the
            admittance [Hz], or None for ``wrench_cutoff_hz``. A rendering
            that sets it keeps the force source a loop was built for
            (``pins_force_source``).
        observer_gain: the momentum observer's ``K_I`` [1/s] when the
            configuration gives none.
        lead_force_delay: track the virtual model ahead by ``force_delay``.
        sensor_min_mass: the smallest M_d [kg] on any axis this rendering
            accepts when the F/T sensor feeds it, or None for no limit
            (``refusal``).
    """

    name: str
    form: str | None = None
    virtual_tracking_gain: float | None = None
    wrench_feedforward: float | None = None
    wrench_cutoff_hz: float | None = None
    sensor_wrench_cutoff_hz: float | None = None
    observer_gain: float = DEFAULT_OBSERVER_GAIN
    lead_force_delay: bool = False
    sensor_min_mass: float | None = None

    def __post_init__(self) -> None:
        choice(self.name, "Rendering.name", RENDERING_NAMES)

    @property
    def pins_force_source(self) -> bool:
        """True if a loop keeps the force source it was built for: the
        sensor's wrench is filtered apart (``sensor_wrench_cutoff_hz``)."""
        return self.sensor_wrench_cutoff_hz is not None

    def refusal(self, params: AdmittanceParameters, source: str,
                measured_axes: tuple[str, ...] = ()) -> str | None:
        """Why this rendering cannot render ``params`` fed by ``source``, or None.

        Compensated and fed by the F/T sensor, a light virtual mass lets the
        gripper's inertial force in the reading drive the loop: measured
        (one-off probes, light set's D_d / K_d, README) a motor sat at its
        peak torque in 57-96 % of the ticks at M_d = 5 kg and in none at 7.5 kg.
        ``measured_axes`` are those a sensor-fed envelope sweep measured
        (``Simulation`` passes them): there the envelope decides, not this limit.
        """
        if source != "sensor" or self.sensor_min_mass is None:
            return None
        for axis, mass in zip("xyz", np.asarray(params.M_d, dtype=float)):
            if axis not in measured_axes and mass < self.sensor_min_mass:
                return (f"M_d = {mass:g} kg on {axis} is below the {self.sensor_min_mass:g} kg "
                        f"the {self.name} rendering needs when the F/T sensor feeds it "
                        f"(use the observer, or a heavier M_d"
                        + (f"; {', '.join(measured_axes)} follow the measured envelope"
                           if measured_axes else "") + ")")
        return None

    def admittance(self, params: AdmittanceParameters, lead: float = 0.0) -> AdmittanceParameters:
        """``params`` in this rendering's form, tracked ``lead`` [s] ahead
        (``force_delay``); unchanged for the paper's."""
        if self.form is None:
            return params
        return params.replace(form=self.form, virtual_tracking_gain=self.virtual_tracking_gain,
                              virtual_lead=lead if self.lead_force_delay else 0.0)

    def own_wrench_cutoff(self, source: str) -> float | None:
        """The wrench low-pass [Hz] this rendering sets for ``source``, or None if it sets none."""
        if source == "sensor" and self.sensor_wrench_cutoff_hz is not None:
            return self.sensor_wrench_cutoff_hz
        return self.wrench_cutoff_hz

    def wrench_cutoff(self, gains: VdcGains, source: str) -> float:
        """The wrench low-pass [Hz] a loop built on ``gains`` applies for ``source`` (0: none)."""
        return self.gains(gains, source).filters.effective_wrench_cutoff_hz

    def force_delay(self, source: str, observer_gain: float, wrench_cutoff_hz: float) -> float:
        """Low-frequency delay [s] of the force the admittance reads from ``source``:
        the observer's first-order lag ``1 / K_I`` (``observer_gain`` [1/s]), plus the
        2nd-order Butterworth's group delay ``sqrt(2) / (2 pi f_c)`` when filtered."""
        delay = 1.0 / observer_gain if source == "observer" else 0.0
        if wrench_cutoff_hz > 0:
            delay += math.sqrt(2.0) / (2.0 * math.pi * wrench_cutoff_hz)
        return delay

    def gains(self, gains: VdcGains, source: str = DEFAULT_FORCE_SOURCE) -> VdcGains:
        """``gains`` with this rendering's wrench settings for the force ``source``
        filled in where ``gains`` leaves them unset (None); a setting ``gains``
        gives explicitly is kept. Unchanged for the paper's rendering."""
        if gains.feedback.wrench_feedforward is None and self.wrench_feedforward is not None:
            gains = gains.replace(feedback=gains.feedback.replace(
                wrench_feedforward=self.wrench_feedforward))
        cutoff = self.own_wrench_cutoff(source)
        if gains.filters.wrench_cutoff_hz is None and cutoff is not None:
            gains = gains.replace(filters=gains.filters.replace(wrench_cutoff_hz=cutoff))
        return gains


RENDERINGS = {
    r.name: r for r in (
        Rendering(name="paper"),
        Rendering(name="compensated", form="virtual_model", virtual_tracking_gain=45.0,
                  wrench_feedforward=1.0, wrench_cutoff_hz=0.0, sensor_wrench_cutoff_hz=30.0,
                  observer_gain=200.0, lead_force_delay=True, sensor_min_mass=7.5),
    )
}

#: The dead band on the observer's wrench of the dashboard's compensated loop
#: (``SimulationConfig.observer_dead_band``): about twice the observer's
#: filtered error at rest, measured by ``python -m benchmarks.rest_motion``
#: (docs/dashboard.md, "Tare"), on the Gen3. The experiments, the envelope and
#: the other arms run without.
COMPENSATED_OBSERVER_DEAD_BAND = WrenchDeadBandParameters(force=1.5, moment=0.5, cutoff_hz=2.0)


def rendering(name: "str | Rendering") -> Rendering:
    """The rendering called ``name`` (a ``Rendering`` itself, e.g. a study's
    variant of one, is returned as it is); ``InvalidParameter`` lists the
    valid names."""
    if isinstance(name, Rendering):
        return name
    try:
        return RENDERINGS[name]
    except (KeyError, TypeError):
        raise InvalidParameter(f"rendering must be one of {RENDERING_NAMES}, got {name!r}") from None
