"""Contact measurements: intervals, Table 3 over many windows, chatter, adapted-parameter margins.

Pure numpy/scipy on logged arrays (``contact.py`` runs the closed loop).

* ``contact_intervals``: the index ranges where the tool touches the obstacle.
* ``table3_spread``: M, D, K in z identified by least squares (eq. 18) over
  every contact interval and over all of them together, at several trims of
  the make/break transients; min/median/max of the values and their errors.
  One window is fragile: while the tool rests on the surface, ``e`` and
  ``e_ddot`` are nearly collinear (``/work/shared/notes/measuring-admittance.md``).
* ``band_rms``: the chatter metric, the RMS of a zero-phase 20-80 Hz
  band-pass (``scipy.signal.sosfiltfilt``) of a force over each interval.
  A limit cycle of the spring and motor modes sits in that band; the
  admittance's own dynamics (< 5 Hz) and the sensor noise mostly do not.
* ``oscillation_rms``: the RMS of a zero-phase 10-40 Hz band-pass of the
  tool's position error ``x - x_d`` per axis over consecutive 1 s windows,
  in free space and in contact alike. The chatter metric looks at the
  contact force only; a limit cycle of the tool off the surface (Monte
  Carlo robot 3's 18 Hz one, README "Robustness") shows here instead.
* ``bound_margins``: how far each adapted parameter is from its lower and
  upper bound, as a fraction of the bound box's width (0 = at the bound).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from controller.identification import identify_admittance

TRIMS_S = (0.025, 0.05, 0.1, 0.15, 0.2)  # make/break transients left out [s]
CHATTER_BAND_HZ = (20.0, 80.0)
OSCILLATION_BAND_HZ = (10.0, 40.0)
MIN_CONTACT_TICKS = 50


def contact_intervals(contact: np.ndarray, min_ticks: int = MIN_CONTACT_TICKS) -> list[tuple[int, int]]:
    """Index ranges [start, end) where ``contact`` is True for more than ``min_ticks``."""
    edges = np.diff(np.concatenate([[0], np.asarray(contact).astype(int), [0]]))
    return [(int(a), int(b)) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))
            if b - a > min_ticks]


def filtered_errors(logs: dict, dt: float, cutoff_hz: float = 5.0) -> np.ndarray:
    """``[e, e_dot, e_ddot, f]`` in z, each through the same zero-phase 5 Hz low-pass (N, 4).

    ``e = x - x_d`` from the encoders' forward kinematics, its derivatives by
    differencing, ``f`` the F/T reading: what a real robot has.  Eq. (18) is
    linear, so filtering every signal alike keeps it exact while removing the
    differentiation noise (which would bias M and D toward zero); filtering
    the whole run keeps the filter's edge effects out of the intervals.
    """
    e = logs["x"][:, 2] - logs["x_d"][:, 2]
    de = np.gradient(e, dt)
    dde = np.gradient(de, dt)
    sos = signal.butter(4, cutoff_hz, fs=1.0 / dt, output="sos")
    return signal.sosfiltfilt(sos, np.column_stack([e, de, dde, logs["f_sensor"][:, 2]]), axis=0)


def _fit(z: np.ndarray, slices: list[slice]) -> dict[str, float]:
    rows = np.vstack([z[sl] for sl in slices])
    m, d, k = identify_admittance(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3])
    return {"M": m, "D": d, "K": k}


def _errors(fit: dict, desired: dict) -> dict[str, float]:
    return {p: 100.0 * abs(fit[p] - desired[p]) / desired[p] for p in ("M", "D", "K")}


def table3_spread(logs: dict, dt: float, desired: dict, trims_s=TRIMS_S) -> dict:
    """Table 3 over every window: each interval and all intervals, at every trim.

    Returns ``fits`` (one row per window: interval index or "all", trim [s],
    M, D, K and their % errors) and ``spread``: for M, D, K the min, median
    and max value and the max % error over every window.
    """
    z = filtered_errors(logs, dt)
    intervals = contact_intervals(logs["contact"])
    fits = []
    for trim in trims_s:
        n = int(round(trim / dt))
        slices = [slice(a + n, b - n) for a, b in intervals if b - a > 2 * n + 10]
        windows = [(i, [sl]) for i, sl in enumerate(slices)] + ([("all", slices)] if slices else [])
        for label, sls in windows:
            fit = _fit(z, sls)
            fits.append({"interval": label, "trim_s": trim, **fit,
                         "error_pct": _errors(fit, desired)})
    spread = {}
    for p in ("M", "D", "K"):
        values = np.array([f[p] for f in fits])
        errors = np.array([f["error_pct"][p] for f in fits])
        spread[p] = {"min": float(values.min()), "median": float(np.median(values)),
                     "max": float(values.max()), "max_error_pct": float(errors.max()),
                     "median_error_pct": float(np.median(errors))}
    return {"fits": fits, "spread": spread, "windows": len(fits), "intervals": len(intervals),
            "trims_s": list(trims_s)}


def band_rms(force: np.ndarray, intervals: list[tuple[int, int]], dt: float,
             band_hz: tuple[float, float] = CHATTER_BAND_HZ) -> np.ndarray:
    """RMS [N] of the zero-phase band-passed ``force`` over each interval (chatter metric)."""
    sos = signal.butter(4, band_hz, btype="bandpass", fs=1.0 / dt, output="sos")
    filtered = signal.sosfiltfilt(sos, np.asarray(force, dtype=float))
    return np.array([np.sqrt(np.mean(filtered[a:b] ** 2)) for a, b in intervals])


def oscillation_rms(error: np.ndarray, dt: float, window_s: float = 1.0,
                    band_hz: tuple[float, float] = OSCILLATION_BAND_HZ) -> np.ndarray:
    """RMS [m] of the zero-phase band-passed tool error ``error`` (N, 3) over
    consecutive ``window_s`` windows, per axis (n_windows, 3); a last partial
    window is dropped."""
    error = np.asarray(error, dtype=float)
    n = int(round(window_s / dt))
    windows = error.shape[0] // n
    sos = signal.butter(4, band_hz, btype="bandpass", fs=1.0 / dt, output="sos")
    filtered = signal.sosfiltfilt(sos, error, axis=0)[: windows * n]
    return np.sqrt(np.mean(filtered.reshape(windows, n, -1) ** 2, axis=1))


def oscillation_peak_hz(error: np.ndarray, dt: float,
                        band_hz: tuple[float, float] = OSCILLATION_BAND_HZ) -> float:
    """Frequency [Hz] of the largest Welch line of ``error`` (N,) inside ``band_hz``."""
    f, p = signal.welch(np.asarray(error, dtype=float), fs=1.0 / dt,
                        nperseg=min(4096, len(error)))
    inside = (f >= band_hz[0]) & (f <= band_hz[1])
    return float(f[inside][np.argmax(p[inside])])


def adapted_parameters(controller) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(value, lower, upper) of each family of adapted parameters of ``AdmittanceVdcController``."""
    joints = controller.joints
    theta = np.vstack([controller.theta_links_hat, controller.theta_object_hat])
    return {
        "link_object_inertia": (theta, controller.theta_bounds.lower, controller.theta_bounds.upper),
        "link_friction": (joints.theta_a_hat, joints.theta_a_bounds.lower, joints.theta_a_bounds.upper),
        "motor_side": (joints.theta_b_hat, joints.theta_b_bounds.lower, joints.theta_b_bounds.upper),
        "joint_stiffness": (joints.kf_hat, joints.kf_bounds.lower, joints.kf_bounds.upper),
    }


def bound_margins(value: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances of each entry to its lower and its upper bound, as fractions of the box width [-].

    Entries with a zero-width box (fixed parameters) get NaN.
    """
    value = np.asarray(value, dtype=float)
    width = np.asarray(upper, dtype=float) - np.asarray(lower, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        to_lower = np.where(width > 0, (value - lower) / width, np.nan)
        to_upper = np.where(width > 0, (upper - value) / width, np.nan)
    return to_lower, to_upper
