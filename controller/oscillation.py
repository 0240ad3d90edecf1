"""A live detector of growing oscillation: band energy of the tool velocity.

The envelope sweep calls a run a limit cycle when the tool velocity,
band-passed to the 20-80 Hz band of this arm's spring and motor modes, has an
RMS above 10 mm/s (``app.sweep.classifier``, zero-phase, over a 0.4 s
window after the fact). The watch is the causal, incremental form of that
figure, cheap enough for every tick:

* the tool velocity (3,) [m/s] through a Butterworth band-pass of
  ``order`` in second-order sections (scipy's design, run by
  ``controller.filters.sos_step``);
* the squared norm of the band-passed vector averaged by a first-order
  (exponential) window of time constant ``window_s``: the band energy,
  whose square root is the band RMS [m/s];
* the same band energy of the wrench applied to the tool from outside the
  loop (the drag spring's, a scripted push's) [N], averaged over
  ``input_window_s``: what the user drives into the band;
* the watch *fires* once the velocity's RMS has been above
  ``velocity_threshold``, while the applied force's stayed below
  ``input_threshold``, for ``sustain_s`` counted by a leaky integrator: a
  tick above adds one tick, a tick below (or driven) takes ``leak`` ticks
  away, down to zero. An intermittent limit cycle, whose bursts are broken by
  short dips below the threshold, so accumulates; a ring-down does not: and
  it fires only while the RMS is at least ``ringdown_share`` of its peak
  since the count last started from zero, so a decaying ringing (an impact,
  a contact's chatter, the release of a push) that spends its sustain above
  the threshold while falling is not taken for an oscillation the loop
  makes itself;
* and it fires at once, ring-down or not, when within one such count (from
  the tick it leaves zero to the tick it falls back to zero) the motor torque
  command has been at its limit in ``saturation_s`` of the ticks whose RMS
  was above the threshold, undriven: an oscillation that takes the actuators
  to their limit, which a short burst can do before the sustain fills (the
  caller says whether a tick saturated; the envelope's classifier calls such
  a run saturated).

The reasons for each figure are measurements, on ``docs/dashboard.md``
("Stability watch").

Per tick this is one compiled call on preallocated arrays and two float
comparisons: no allocation, O(1) in the window length (the window is
exponential, not a buffer). The idea of watching band energy to see an
instability coming is that of the stability observer proposed for the FZI
cartesian controllers (their pull request #84), there on the F/T signal by
an FFT; here the signal is the one the envelope's verdicts are made of.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import signal

from .errors import InvalidParameter
from .filters import sos_step
from .validation import finite_number, whole_number

#: The band [Hz] of this arm's spring and motor modes, and the tool-velocity
#: RMS in it [m/s] above which a run oscillates: the envelope sweep's
#: limit-cycle definition (``app.sweep.classifier``), shared by the live watch.
LIMIT_CYCLE_BAND_HZ = (20.0, 80.0)
LIMIT_CYCLE_VELOCITY = 0.01
#: A motor torque command at or above this share of the actuator's limit is
#: saturated [-]: the envelope sweep's definition, shared by the watch's second cue.
SATURATION_LEVEL = 0.99


@dataclass(frozen=True)
class OscillationWatchParameters:
    """Settings of ``OscillationWatch``.

    Attributes:
        band_hz: (low, high) edges of the band-pass [Hz], 0 < low < high < Nyquist.
        order: Butterworth order of each edge [-], in [1, 6].
        window_s: time constant of the energy average [s], > 0.
        velocity_threshold: band RMS of the tool velocity above which the
            band counts as oscillating [m/s], > 0 (the sweep's limit-cycle
            threshold by default).
        sustain_s: how long (leakily counted) the RMS must be above the
            threshold to fire [s], >= dt.
        leak: ticks taken off the count per tick below the threshold [-], >= 0
            (0: gaps are forgiven; large: the sustain must be unbroken).
        ringdown_share: the RMS must be at least this share of its peak
            since the count started to fire [-], in [0, 1] (0: off).
        input_window_s: time constant of the applied force's energy average [s], > 0.
        input_threshold: band RMS of the applied force above which the band
            counts as driven, not self-excited [N], > 0.
        saturation_s: saturated ticks, counted within one count of the
            sustain while the RMS is above the threshold and undriven, that
            fire the watch at once [s], >= 0 (0: off).
        dt: the tick [s], > 0.
    """

    band_hz: tuple[float, float] = LIMIT_CYCLE_BAND_HZ
    order: int = 4
    window_s: float = 0.05
    velocity_threshold: float = LIMIT_CYCLE_VELOCITY
    sustain_s: float = 0.4
    leak: float = 2.0
    ringdown_share: float = 0.7
    input_window_s: float = 0.25
    input_threshold: float = 1.0
    saturation_s: float = 0.05
    dt: float = 1e-3

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "dt", finite_number(self.dt, "dt [s]", 0.0, 0.1, low_open=True))
        nyquist = 0.5 / self.dt
        try:
            lo, hi = self.band_hz
        except (TypeError, ValueError):
            raise InvalidParameter(f"band_hz must be (low, high) [Hz], got {self.band_hz!r}") from None
        lo = finite_number(lo, "band_hz low [Hz]", 0.0, nyquist, low_open=True)
        hi = finite_number(hi, "band_hz high [Hz]", 0.0, nyquist, low_open=True)
        if not lo < hi < nyquist:
            raise InvalidParameter(f"band_hz must be (low, high) with low < high < {nyquist:g} Hz, "
                                   f"got {self.band_hz!r}")
        put(self, "band_hz", (lo, hi))
        put(self, "order", whole_number(self.order, "order", 1, 6))
        put(self, "window_s", finite_number(self.window_s, "window_s [s]", 0.0, 10.0, low_open=True))
        put(self, "velocity_threshold", finite_number(
            self.velocity_threshold, "velocity_threshold [m/s]", 0.0, 10.0, low_open=True))
        put(self, "sustain_s", finite_number(self.sustain_s, "sustain_s [s]", self.dt, 10.0))
        put(self, "leak", finite_number(self.leak, "leak [-]", 0.0, 1e3))
        put(self, "ringdown_share", finite_number(self.ringdown_share, "ringdown_share [-]", 0.0, 1.0))
        put(self, "input_window_s", finite_number(self.input_window_s, "input_window_s [s]", 0.0,
                                                  10.0, low_open=True))
        put(self, "input_threshold", finite_number(self.input_threshold, "input_threshold [N]",
                                                   0.0, 1e4, low_open=True))
        put(self, "saturation_s", finite_number(self.saturation_s, "saturation_s [s]", 0.0, 10.0))


@njit(cache=True)
def band_energy_step(b, a, z, x, y, energy, alpha) -> float:
    """Band-pass ``x`` into ``y`` (``sos_step``), average ``|y|^2`` into
    ``energy[0]`` with gain ``alpha``; returns the band RMS."""
    sos_step(b, a, z, x, y)
    sq = 0.0
    for c in range(y.shape[0]):
        sq += y[c] * y[c]
    energy[0] += alpha * (sq - energy[0])
    return math.sqrt(energy[0])


class OscillationWatch:
    """The detector of the module docstring, one 3-vector per tick.

    Attributes:
        params: the settings.
        rms: the band RMS of the tool velocity of the last tick [m/s].
        input_rms: the band RMS of the applied force [N].
        peak_ratio: the largest ``rms / velocity_threshold`` since ``reset``.
        fired: whether the watch has fired since ``reset`` (it latches).
        fired_at: the tick count (since ``reset``) at which it fired, or None.
        cause: why it fired: "sustained" (the RMS's sustain, not ringing
            down) or "saturation" (the torque at its limit while oscillating),
            or None.
    """

    def __init__(self, params: OscillationWatchParameters | None = None) -> None:
        p = self.params = params if params is not None else OscillationWatchParameters()
        if not isinstance(p, OscillationWatchParameters):
            raise InvalidParameter(f"params must be OscillationWatchParameters, got {type(p).__name__}")
        sos = signal.butter(p.order, p.band_hz, btype="bandpass", fs=1.0 / p.dt, output="sos")
        self._b = np.ascontiguousarray(sos[:, :3])
        self._a = np.ascontiguousarray(sos[:, 3:])
        self._z = np.zeros((len(sos), 2, 3))
        self._y = np.zeros(3)
        self._energy = np.zeros(1)
        self._alpha = 1.0 - math.exp(-p.dt / p.window_s)
        self._zf = np.zeros((len(sos), 2, 3))
        self._yf = np.zeros(3)
        self._energy_f = np.zeros(1)
        self._alpha_f = 1.0 - math.exp(-p.dt / p.input_window_s)
        self._input_threshold = p.input_threshold
        self._threshold = p.velocity_threshold
        self._sustain = int(round(p.sustain_s / p.dt))
        self._leak = p.leak
        self._share = p.ringdown_share
        # Off: a count never reaches an unbounded target.
        self._saturation = max(1, int(round(p.saturation_s / p.dt))) if p.saturation_s > 0 else math.inf
        self.reset()

    def reset(self) -> None:
        """Forget the signal: filters empty, nothing fired."""
        self._z[:] = 0.0
        self._energy[0] = 0.0
        self._zf[:] = 0.0
        self._energy_f[0] = 0.0
        self.input_rms = 0.0
        self._above = 0.0
        self._episode_peak = 0.0
        self._saturated = 0
        self._ticks = 0
        self.rms = 0.0
        self.peak_ratio = 0.0
        self.fired = False
        self.fired_at: int | None = None
        self.cause: str | None = None

    def rearm(self) -> None:
        """Keep the filters, count the sustain from zero and fire again."""
        self._above = 0.0
        self._episode_peak = 0.0
        self._saturated = 0
        self.fired = False
        self.fired_at = None
        self.cause = None

    @property
    def ratio(self) -> float:
        """``rms / velocity_threshold`` of the last tick [-] (1 = on the threshold)."""
        return self.rms / self._threshold

    def update(self, velocity: np.ndarray, force: np.ndarray, saturated: bool = False) -> bool:
        """Take one tick's tool velocity (3,) [m/s] and applied force (3,) [N],
        and whether some motor torque command was at its limit in it; True in
        the tick it fires."""
        rms = self.rms = band_energy_step(self._b, self._a, self._z, velocity, self._y,
                                          self._energy, self._alpha)
        driven = self.input_rms = band_energy_step(self._b, self._a, self._zf, force, self._yf,
                                                   self._energy_f, self._alpha_f)
        self._ticks += 1
        ratio = rms / self._threshold
        if ratio > self.peak_ratio:
            self.peak_ratio = ratio
        if ratio > 1.0 and driven < self._input_threshold:
            self._above += 1.0
            if ratio > self._episode_peak:
                self._episode_peak = ratio
            if saturated:
                self._saturated += 1
        else:
            self._above = max(0.0, self._above - self._leak)
            if self._above == 0.0:
                self._episode_peak = 0.0
                self._saturated = 0
        if self.fired:
            return False
        if self._saturated >= self._saturation:
            self.cause = "saturation"
        elif self._above >= self._sustain and ratio >= self._share * self._episode_peak:
            self.cause = "sustained"
        else:
            return False
        self.fired = True
        self.fired_at = self._ticks
        return True


__all__ = ["LIMIT_CYCLE_BAND_HZ", "LIMIT_CYCLE_VELOCITY", "SATURATION_LEVEL", "OscillationWatch", "OscillationWatchParameters", "band_energy_step"]
