"""Verdict of one sweep run: stable, limit cycle, diverged or saturated.

In this order (the first that applies wins):

diverged
    the run stopped early: the plant raised ``SimulationDiverged`` or the
    state went non-finite, a joint moved faster than the fault monitor's
    8 rad/s, or the tool ran more than 0.5 m from home (``scenario``).
saturated
    some motor torque at >= ``saturation_level`` (99 %) of its limit for at
    least ``saturation_fraction`` (2 %) of the run's ticks, or for longer than
    ``saturation_time`` (50 ms, the fault monitor's hold) in a row.
limit cycle
    sustained oscillation in the 20-80 Hz band of this arm's spring and motor
    modes (``/work/shared/notes/measuring-admittance.md``): the zero-phase
    band-passed (4th-order Butterworth) contact force or tool velocity has an
    RMS above its threshold in a window at the end of a quiet phase, i.e.
    after the impact and push transients have had 0.1 s to decay:
    ``force_threshold`` (1 N) for the surface force in the "contact hold"
    window, ``velocity_threshold`` (10 mm/s) for the tool velocity (vector
    norm) in every window.
stable
    none of these.

Every verdict comes with the figures it was made from (``RunVerdict.metrics``),
so that a map can show how far from a threshold a point is.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from controller.errors import InvalidParameter
from controller.oscillation import LIMIT_CYCLE_BAND_HZ, LIMIT_CYCLE_VELOCITY, SATURATION_LEVEL
from controller.validation import finite_number

from .scenario import RunSignals

VERDICTS = ("stable", "limit_cycle", "saturated", "diverged")


@dataclass(frozen=True)
class Thresholds:
    """Classifier thresholds (module docstring).

    Attributes:
        band_hz: oscillation band (low, high) [Hz].
        force_threshold: band RMS of the surface force for a limit cycle [N], > 0.
        velocity_threshold: band RMS of the tool velocity for a limit cycle [m/s], > 0.
        saturation_level: |tau| / limit counted as saturated [-], in (0, 1].
        saturation_fraction: share of saturated ticks that makes a run saturated [-], in (0, 1].
        saturation_time: saturated ticks in a row that make a run saturated [s], > 0.
    """

    band_hz: tuple[float, float] = LIMIT_CYCLE_BAND_HZ
    force_threshold: float = 1.0
    velocity_threshold: float = LIMIT_CYCLE_VELOCITY
    saturation_level: float = SATURATION_LEVEL
    saturation_fraction: float = 0.02
    saturation_time: float = 0.05

    def __post_init__(self) -> None:
        lo, hi = (finite_number(v, "band_hz", 0.0, 500.0, low_open=True) for v in self.band_hz)
        if lo >= hi:
            raise InvalidParameter(f"band_hz must be (low, high) with low < high, got {self.band_hz}")
        object.__setattr__(self, "band_hz", (lo, hi))
        for name, high in (("force_threshold", None), ("velocity_threshold", None),
                           ("saturation_level", 1.0), ("saturation_fraction", 1.0),
                           ("saturation_time", None)):
            object.__setattr__(self, name, finite_number(getattr(self, name), name, 0.0, high,
                                                         low_open=True))


@dataclass(frozen=True)
class RunVerdict:
    """One of ``VERDICTS`` and the figures behind it (JSON-ready floats)."""

    verdict: str
    metrics: dict = field(default_factory=dict)


def band_rms(x: np.ndarray, dt: float, band: tuple[float, float],
             window: tuple[int, int]) -> float:
    """RMS over ``window`` (tick indices) of ``x`` band-passed zero-phase [unit of x].

    ``x`` is (n,) or (n, k); for (n, k) the RMS is of the vector norm.
    """
    sos = signal.butter(4, band, btype="bandpass", fs=1.0 / dt, output="sos")
    y = signal.sosfiltfilt(sos, np.asarray(x, dtype=float), axis=0)
    a, b = window
    seg = y[a:b]
    if seg.ndim == 2:
        seg = np.linalg.norm(seg, axis=1)
    return float(np.sqrt(np.mean(seg**2)))


def sustained_from(x: np.ndarray, dt: float, band: tuple[float, float], window: float,
                   threshold: float) -> float | None:
    """When ``x``'s band RMS rose above ``threshold`` for good [s from the first sample].

    The RMS is ``band_rms``'s (zero-phase band-pass, vector norm for (n, k))
    over a trailing ``window`` [s], at every sample; the answer is the end of
    the first window from which it stays above ``threshold`` to the last
    sample, or None if the last window is not above it (what the classifier
    saw in a window has then ended).
    """
    x = np.asarray(x, dtype=float)
    w = int(round(window / dt))
    if len(x) < w or w < 1:
        return None
    sos = signal.butter(4, band, btype="bandpass", fs=1.0 / dt, output="sos")
    y = signal.sosfiltfilt(sos, x, axis=0)
    power = np.sum(y**2, axis=1) if y.ndim == 2 else y**2
    total = np.concatenate([[0.0], np.cumsum(power)])
    above = (total[w:] - total[:-w]) / w > threshold**2  # window ending at sample w-1+i
    if not above[-1]:
        return None
    first = len(above) - int(np.argmin(above[::-1])) if not above.all() else 0
    return (first + w) * dt


def _longest_run(mask: np.ndarray) -> int:
    if not mask.any():
        return 0
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return int((np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).max())


def classify(sig: RunSignals, th: Thresholds | None = None) -> RunVerdict:
    """The verdict of one run (module docstring)."""
    th = th or Thresholds()
    n = len(sig.tau)
    ratio = np.abs(sig.tau) / sig.torque_limit if n else np.zeros((0, len(sig.torque_limit)))
    saturated_ticks = (ratio >= th.saturation_level).any(axis=1) if n else np.zeros(0, bool)
    metrics = {
        "ticks": n,
        "peak_torque_ratio": float(ratio.max()) if n else 0.0,
        "saturated_fraction": float(saturated_ticks.mean()) if n else 0.0,
        "longest_saturation_s": _longest_run(saturated_ticks) * sig.dt,
        "peak_contact_force": float(np.abs(sig.contact_force).max()) if n else 0.0,
    }
    if sig.diverged is not None:
        metrics.update(diverged=sig.diverged, diverged_at=sig.diverged_at)
        return RunVerdict("diverged", metrics)
    if (metrics["saturated_fraction"] >= th.saturation_fraction
            or metrics["longest_saturation_s"] > th.saturation_time):
        return RunVerdict("saturated", metrics)
    cycle = False
    for name, win in sig.windows.items():
        v = band_rms(sig.tool_velocity, sig.dt, th.band_hz, win)
        metrics[f"velocity_band_rms[{name}]"] = v
        cycle |= v > th.velocity_threshold
        if sig.has_surface and name == "contact hold":
            f = band_rms(sig.contact_force, sig.dt, th.band_hz, win)
            metrics[f"force_band_rms[{name}]"] = f
            cycle |= f > th.force_threshold
    # How close to a limit cycle, as a share of the thresholds (1 = on it).
    metrics["oscillation_index"] = max(
        [metrics[k] / th.velocity_threshold for k in metrics if k.startswith("velocity_band")]
        + [metrics[k] / th.force_threshold for k in metrics if k.startswith("force_band")])
    return RunVerdict("limit_cycle" if cycle else "stable", metrics)
