"""Scripted pushes: a known wrench on one axis of the human wrench at {E}.

Contract.  A :class:`PushProfile` is validated and frozen on construction
(bad values raise :class:`~controller.errors.InvalidParameter` naming the
valid range).  Called with the time since the push started, ``profile(t)``
[s] returns the human wrench at {E}, world axes (fx, fy, fz, nx, ny, nz)
[N, N m]: zero on every axis but ``axis``, and zero outside ``[0, duration)``,
so it can be given as ``Simulation.run(seconds, wrench=profile)``.

Shapes, with ``a`` the amplitude and ``T`` the duration (the push is zero
outside ``0 <= t < T``)::

    step       a
    ramp       a t / T                       (rises to a at the end)
    pulse      a for t < pulse_width, then 0 (the free response after it)
    chirp      a sin(2 pi (f_min tau + (f_max - f_min) tau^2 / (2 T_p))),
               tau = t mod T_p, T_p = T / periods (a linear sweep, repeated)
    multisine  sum over the lines k / T_p in [f_min, f_max] of sin(2 pi k t / T_p + phi_k),
               Schroeder phases phi_k = -pi k (k - 1) / n (a low crest factor),
               scaled so that its peak over one period is |a|

Chirp and multisine repeat every ``T_p``: their energy sits on the lines
``k / T_p``, where ``app.frf_analysis.estimate_frf`` reads the
frequency response (the first period is dropped as the start-up transient).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from controller.errors import InvalidParameter
from controller.validation import choice, finite_number, whole_number

from app.frf_analysis import Multisine

#: The axes of the human wrench, world axes at {E}: forces [N], then moments [N m].
PUSH_AXES = ("fx", "fy", "fz", "nx", "ny", "nz")
PUSH_SHAPES = ("step", "ramp", "pulse", "chirp", "multisine")
PERIODIC_SHAPES = ("chirp", "multisine")
#: Largest amplitude of a force [N] and of a moment [N m] (the drag spring's clip is 60 N).
MAX_FORCE = 100.0
MAX_MOMENT = 10.0
MAX_DURATION = 60.0  # [s]
MAX_FREQUENCY = 50.0  # [Hz]: a tenth of the 1 kHz loop's Nyquist frequency
_TICK = 1e-3  # [s]: the grid on which a period must fall and a multisine's peak is taken


@dataclass(frozen=True, eq=False)
class PushProfile:
    """One scripted push (module docstring).

    Attributes:
        axis: one of ``PUSH_AXES``: a force along world x, y, z [N] or a
            moment about them [N m].
        shape: one of ``PUSH_SHAPES``.
        amplitude: ``a`` [N] or [N m], non-zero, at most ``MAX_FORCE`` /
            ``MAX_MOMENT`` in magnitude; the sign gives the direction.
        duration: ``T`` [s] in [0.01, 60], a whole number of milliseconds.
        pulse_width: pulse only: how long the force is on [s], in (0, T].
        f_min, f_max: chirp and multisine: the band [Hz],
            0 < f_min < f_max <= 50; a multisine needs two lines ``k / T_p`` in it.
        periods: chirp and multisine: repetitions in ``T`` (>= 3: the first
            is dropped for the frequency response, two remain to average);
            ``T / periods`` must be a whole number of milliseconds.
    """

    axis: str
    shape: str
    amplitude: float
    duration: float
    pulse_width: float = 0.1
    f_min: float = 0.5
    f_max: float = 5.0
    periods: int = 4

    def __post_init__(self) -> None:
        choice(self.axis, "push axis", PUSH_AXES)
        choice(self.shape, "push shape", PUSH_SHAPES)
        limit, unit = (MAX_FORCE, "N") if self.axis[0] == "f" else (MAX_MOMENT, "N m")
        a = finite_number(self.amplitude, f"push amplitude [{unit}] on {self.axis}", -limit, limit)
        if a == 0.0:
            raise InvalidParameter(f"push amplitude [{unit}] must be non-zero "
                                   f"(within [-{limit:g}, {limit:g}])")
        duration = finite_number(self.duration, "push duration [s]", 0.01, MAX_DURATION)
        _whole_ticks(duration, "push duration [s]")
        width = finite_number(self.pulse_width, "pulse width [s]", 0.0,
                              duration if self.shape == "pulse" else None, low_open=True)
        f_min = finite_number(self.f_min, "f_min [Hz]", 0.0, MAX_FREQUENCY, low_open=True)
        f_max = finite_number(self.f_max, "f_max [Hz]", 0.0, MAX_FREQUENCY, low_open=True)
        if f_max <= f_min:
            raise InvalidParameter(f"f_max [Hz] must be above f_min = {f_min:g} Hz, got {f_max:g}")
        periods = whole_number(self.periods, "periods (chirp, multisine)", 3, 100)
        for name, value in (("amplitude", a), ("duration", duration), ("pulse_width", width),
                            ("f_min", f_min), ("f_max", f_max), ("periods", periods)):
            object.__setattr__(self, name, value)
        if self.shape in PERIODIC_SHAPES:
            _whole_ticks(self.period, f"the period duration / periods = {self.period:g} s")
            if self.shape == "multisine" and self.lines.size < 2:
                raise InvalidParameter(
                    f"a multisine needs at least 2 lines k / T_p in {f_min:g}-{f_max:g} Hz "
                    f"(T_p = {self.period:g} s: lines every {1 / self.period:g} Hz); "
                    "widen the band or lengthen the duration")
        object.__setattr__(self, "_multisine",
                           _peak_scaled_multisine(self) if self.shape == "multisine" else None)

    @property
    def axis_index(self) -> int:
        """Index of ``axis`` in the wrench (fx..nz: 0..5)."""
        return PUSH_AXES.index(self.axis)

    @property
    def unit(self) -> str:
        return "N" if self.axis[0] == "f" else "N m"

    @property
    def periodic(self) -> bool:
        """Chirp or multisine: repeated every ``period``, with a frequency response."""
        return self.shape in PERIODIC_SHAPES

    @property
    def period(self) -> float:
        """T_p = duration / periods [s] (chirp, multisine)."""
        return self.duration / self.periods

    @property
    def lines(self) -> np.ndarray:
        """Harmonic numbers k with k / T_p in [f_min, f_max] (chirp, multisine)."""
        tp = self.period
        return np.arange(math.ceil(self.f_min * tp - 1e-9), math.floor(self.f_max * tp + 1e-9) + 1)

    def value(self, t) -> np.ndarray:
        """The pushed axis' force [N] or moment [N m] at time(s) ``t`` [s] since the start."""
        t = np.asarray(t, dtype=float)
        on = (t >= 0.0) & (t < self.duration)
        a, shape = self.amplitude, self.shape
        if shape == "step":
            v = np.full(t.shape, a)
        elif shape == "ramp":
            v = a * t / self.duration
        elif shape == "pulse":
            v = np.where(t < self.pulse_width, a, 0.0)
        elif shape == "chirp":
            tau = np.mod(t, self.period)
            v = a * signal.chirp(tau, f0=self.f_min, t1=self.period, f1=self.f_max,
                                 method="linear", phi=-90.0)
        else:
            v = self._multisine.value(t)
        return np.where(on, v, 0.0)

    def samples(self, dt: float = _TICK) -> np.ndarray:
        """The pushed axis' value at ``0, dt, 2 dt, ...`` up to the end (the loop's per-tick table)."""
        return self.value(np.arange(int(round(self.duration / dt))) * dt)

    def __call__(self, t: float) -> np.ndarray:
        """The human wrench at {E} (6,) [N, N m] at ``t`` [s] since the start."""
        wrench = np.zeros(6)
        wrench[self.axis_index] = float(self.value(t))
        return wrench

    def describe(self) -> str:
        """One line: shape, axis, amplitude, duration (and band)."""
        text = f"{self.shape} of {self.amplitude:g} {self.unit} on {self.axis} for {self.duration:g} s"
        if self.shape == "pulse":
            text += f" (on for {self.pulse_width:g} s)"
        if self.periodic:
            text += (f", {self.f_min:g}-{self.f_max:g} Hz, {self.periods} periods "
                     f"of {self.period:g} s")
        return text


def _whole_ticks(seconds: float, what: str) -> None:
    if abs(seconds / _TICK - round(seconds / _TICK)) > 1e-6:
        raise InvalidParameter(f"{what} must be a whole number of milliseconds, got {seconds:g}")


def _peak_scaled_multisine(p: PushProfile) -> Multisine:
    """The multisine of ``p``: Schroeder phases, RMS set so that its peak over one period is |a|."""
    k = p.lines
    phases = -np.pi * k * (k - 1) / k.size
    unit = Multisine(p.period, k, 1.0, phases)
    peak = np.max(np.abs(unit.value(np.arange(int(round(p.period / _TICK))) * _TICK)))
    return Multisine(p.period, k, abs(p.amplitude) / peak, phases + (np.pi if p.amplitude < 0 else 0.0))


__all__ = ["MAX_DURATION", "MAX_FORCE", "MAX_FREQUENCY", "MAX_MOMENT", "PERIODIC_SHAPES",
           "PUSH_AXES", "PUSH_SHAPES", "PushProfile"]
