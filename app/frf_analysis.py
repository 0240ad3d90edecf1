"""Frequency response of a rendered admittance from a periodic multisine (pure numpy/scipy).

Contract (see ``/work/shared/notes/measuring-admittance.md``):

* ``Multisine`` is a periodic excitation with energy only on the lines
  ``k / period`` it lists, each with a random phase; ``interleaved_lines``
  gives each axis its own lines (k mod n_axes), so one run yields every
  diagonal term.
* ``estimate_frf`` drops the first period(s), then computes, at the excited
  lines only, the H1 estimate ``H = S_fx / S_ff`` and the coherence from
  period-long boxcar segments (``scipy.signal.csd`` and ``welch``):
  with a periodic input and a window of exactly one period there is no
  leakage, and H1 equals the FFT of the period average divided by the force's.
* ``fit_mdk`` fits ``1 / H = K - M w^2 + j D w`` by linear least squares
  (real and imaginary parts stacked, each line weighted by ``|H|`` so that it
  counts as a relative error) over a stated band.
* ``compare`` gives, per line, the magnitude error [dB], the phase error
  [deg] of ``H / H_d`` against ``H_d = 1 / (K - M w^2 + j D w)``, and the
  frequency up to which both stay within given limits.
* ``response_to_force_error`` is the motion the desired admittance itself
  gives a force error (``scipy.signal.lsim`` from rest): taken off the
  measured motion, what is left is what the arm did with the true force,
  had the force estimate been exact.  Its slow part matters most where
  ``K_d = 0``: a bias of the estimate is integrated into a drift, which a
  period-long window sees at every line.

Nothing here knows about the robot: the same functions are checked on a
simulated mass-spring-damper in ``tests/test_frf_analysis.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy import signal

from controller.errors import InvalidParameter
from controller.validation import positive_number


def interleaved_lines(k_min: int, k_max: int, n_axes: int) -> list[np.ndarray]:
    """Harmonic numbers k_min..k_max dealt round-robin to ``n_axes`` axes.

    Axis a gets every k with ``(k - k_min) % n_axes == a``: neighbouring lines
    go to different axes, so each axis spans the whole band.
    """
    if not (isinstance(k_min, int) and isinstance(k_max, int) and 1 <= k_min <= k_max):
        raise InvalidParameter(f"need integers 1 <= k_min <= k_max, got {k_min!r}, {k_max!r}")
    if not (isinstance(n_axes, int) and n_axes >= 1):
        raise InvalidParameter(f"n_axes must be a positive integer, got {n_axes!r}")
    k = np.arange(k_min, k_max + 1)
    return [k[(k - k_min) % n_axes == a] for a in range(n_axes)]


@dataclass(frozen=True, eq=False)
class Multisine:
    """A periodic sum of sines on chosen lines of one period.

    ``value(t) = sum_k a sin(2 pi k t / period + phase_k)`` with the same
    amplitude ``a`` on every line, chosen so that the RMS is ``rms``.

    Attributes:
        period: T_p [s]; the lines are at k / T_p [Hz].
        lines: harmonic numbers k (positive integers).
        rms: RMS value of the whole signal [N] (or the signal's unit).
        phases: one phase per line [rad] (``random_phases``).
    """

    period: float
    lines: np.ndarray
    rms: float
    phases: np.ndarray

    def __post_init__(self) -> None:
        positive_number(self.period, "period")
        positive_number(self.rms, "rms")
        lines = np.asarray(self.lines)
        if lines.ndim != 1 or lines.size == 0 or np.any(lines < 1) or np.any(lines != np.round(lines)):
            raise InvalidParameter(f"lines must be positive integers, got {self.lines!r}")
        if np.asarray(self.phases).shape != lines.shape:
            raise InvalidParameter(f"need one phase per line ({lines.size}), got {np.shape(self.phases)}")

    @classmethod
    def random_phases(cls, period: float, lines, rms: float, rng: np.random.Generator) -> "Multisine":
        lines = np.asarray(lines, dtype=int)
        return cls(period, lines, rms, rng.uniform(0.0, 2.0 * np.pi, lines.size))

    @property
    def frequencies(self) -> np.ndarray:
        """The excited lines [Hz]."""
        return np.asarray(self.lines) / self.period

    @property
    def amplitude(self) -> float:
        """Amplitude of each sine [signal unit]."""
        return float(self.rms * np.sqrt(2.0 / np.asarray(self.lines).size))

    def value(self, t) -> np.ndarray:
        """The signal at time(s) ``t`` [s]."""
        w = 2.0 * np.pi * self.frequencies
        arg = np.multiply.outer(np.asarray(t, dtype=float), w) + self.phases
        return self.amplitude * np.sin(arg).sum(axis=-1)


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """An FRF at the excited lines.

    Attributes:
        frequency: the lines [Hz] (n,).
        response: H(j 2 pi f) [output / input] (n,) complex.
        coherence: squared coherence per line [-] (n,), 1 for a noise-free
            linear system.
        periods: number of periods averaged.
    """

    frequency: np.ndarray
    response: np.ndarray
    coherence: np.ndarray
    periods: int


def estimate_frf(force, position, dt: float, period: float, lines, skip_periods: int = 1) -> FrequencyResponse:
    """H1 estimate of ``position / force`` at the lines ``k / period`` (one axis).

    Args:
        force: input samples (N,), the force actually applied.
        position: output samples (N,), the same ticks.
        dt: sample period [s]; ``period / dt`` must be a whole number.
        period: the excitation's period [s].
        lines: harmonic numbers k at which to report H.
        skip_periods: leading periods dropped (start-up transient).

    Raises ``InvalidParameter`` when fewer than two periods remain.
    """
    f = np.asarray(force, dtype=float)
    x = np.asarray(position, dtype=float)
    if f.shape != x.shape or f.ndim != 1:
        raise InvalidParameter(f"force and position must be 1-D of equal length, got {f.shape}, {x.shape}")
    positive_number(dt, "dt")
    positive_number(period, "period")
    n_per = int(round(period / dt))
    if abs(n_per * dt - period) > 1e-9 * period:
        raise InvalidParameter(f"period {period} s is not a whole number of samples of {dt} s")
    n_periods = f.size // n_per - skip_periods
    if n_periods < 2:
        raise InvalidParameter(
            f"need at least 2 periods after skipping {skip_periods}, got {f.size / n_per - skip_periods:.2f}")
    start = skip_periods * n_per
    stop = start + n_periods * n_per
    f, x = f[start:stop], x[start:stop]
    opts = dict(fs=1.0 / dt, window="boxcar", nperseg=n_per, noverlap=0, detrend=False)
    freq, s_fx = signal.csd(f, x, **opts)  # conj(F) X averaged over periods
    _, s_ff = signal.welch(f, **opts)
    _, s_xx = signal.welch(x, **opts)
    k = np.asarray(lines, dtype=int)
    if np.any(k < 1) or np.any(k >= freq.size):
        raise InvalidParameter(f"lines must lie in 1..{freq.size - 1}, got {k.min()}..{k.max()}")
    # What scipy.signal.coherence computes, taken at the excited lines only
    # (elsewhere S_ff is zero and the ratio undefined).
    coh = np.abs(s_fx[k]) ** 2 / (s_ff[k] * s_xx[k])
    return FrequencyResponse(freq[k], s_fx[k] / s_ff[k], coh, n_periods)


def admittance_response(frequency, m: float, d: float, k: float) -> np.ndarray:
    """``H_d = 1 / (K - M w^2 + j D w)`` at ``frequency`` [Hz] [m/N]."""
    w = 2.0 * np.pi * np.asarray(frequency, dtype=float)
    return 1.0 / (k - m * w**2 + 1j * d * w)


@dataclass(frozen=True)
class MdkFit:
    """Rendered M [kg], D [N s/m], K [N/m] from an FRF, and the band used [Hz]."""

    M: float
    D: float
    K: float
    band_hz: tuple[float, float]


def fit_mdk(frf: FrequencyResponse, band_hz: tuple[float, float] | None = None) -> MdkFit:
    """Least squares of ``1 / H = K - M w^2 + j D w`` over ``band_hz`` (all lines if None).

    Each line's row is multiplied by ``|H|``, i.e. the misfit is relative
    (``|1 - H (K - M w^2 + j D w)|``), so low and high lines weigh alike.
    """
    f = frf.frequency
    lo, hi = (float(f.min()), float(f.max())) if band_hz is None else map(float, band_hz)
    sel = (f >= lo - 1e-9) & (f <= hi + 1e-9)
    if np.count_nonzero(sel) < 2:
        raise InvalidParameter(f"need at least 2 lines in the band {lo}-{hi} Hz, got {np.count_nonzero(sel)}")
    w = 2.0 * np.pi * f[sel]
    h = frf.response[sel]
    z = 1.0 / h
    weight = np.abs(h)
    zero = np.zeros_like(w)
    # Unknowns [M, D, K]: real part K - M w^2, imaginary part D w.
    a = np.vstack([np.column_stack([-w**2, zero, np.ones_like(w)]),
                   np.column_stack([zero, w, zero])])
    b = np.concatenate([z.real, z.imag])
    wt = np.concatenate([weight, weight])
    sol, *_ = scipy.linalg.lstsq(a * wt[:, None], b * wt)
    return MdkFit(float(sol[0]), float(sol[1]), float(sol[2]), (lo, hi))


@dataclass(frozen=True, eq=False)
class FrfComparison:
    """Rendered against desired, per line.

    Attributes:
        frequency: lines [Hz].
        magnitude_error_db: ``20 log10 |H / H_d|`` [dB].
        phase_error_deg: ``angle(H / H_d)`` [deg], in (-180, 180].
        coherence: squared coherence [-].
        valid_up_to_hz: the highest line f such that every line up to f is
            within both limits (0 if the first line is not).
    """

    frequency: np.ndarray
    magnitude_error_db: np.ndarray
    phase_error_deg: np.ndarray
    coherence: np.ndarray
    valid_up_to_hz: float


def compare(frf: FrequencyResponse, m: float, d: float, k: float,
            max_db: float = 1.0, max_deg: float = 5.0) -> FrfComparison:
    """``H`` against ``1 / (K - M w^2 + j D w)`` line by line; see ``FrfComparison``."""
    ratio = frf.response / admittance_response(frf.frequency, m, d, k)
    mag = 20.0 * np.log10(np.abs(ratio))
    phase = np.rad2deg(np.angle(ratio))
    ok = (np.abs(mag) <= max_db) & (np.abs(phase) <= max_deg)
    return FrfComparison(frf.frequency, mag, phase, frf.coherence, valid_up_to(frf.frequency, ok))


def response_to_force_error(error, dt: float, m: float, d: float, k: float) -> np.ndarray:
    """Position [m] (N,) of ``1 / (M s^2 + D s + K)`` driven by ``error`` [N] (N,)
    from rest, sampled every ``dt`` [s] (``M`` > 0, ``D`` > 0, ``K`` >= 0)."""
    e = np.asarray(error, dtype=float)
    t = np.arange(e.size) * positive_number(dt, "dt")
    _, x, _ = signal.lsim(signal.lti([1.0], [m, d, k]), e, t)
    return np.asarray(x, dtype=float)


def valid_up_to(frequency, ok) -> float:
    """The last frequency [Hz] before the first line where ``ok`` is False
    (0 if the first line fails, the last line if none does)."""
    bad = np.flatnonzero(~np.asarray(ok, dtype=bool))
    if bad.size == 0:
        return float(frequency[-1])
    return 0.0 if bad[0] == 0 else float(frequency[bad[0] - 1])
