"""The FRF of one run: per axis, the rendered X / F against the desired admittance."""

from __future__ import annotations

import numpy as np

from app.frf_analysis import (admittance_response, compare, estimate_frf, fit_mdk,
                              response_to_force_error, valid_up_to)

from ._protocol import (AXES, FIT_BAND_HZ, HELD, LIMIT_RATIO, PERIOD, TARGET_BAND_HZ,
                        axis_lines)
from ._sets import AdmittanceSet


def applied_force(logs: dict) -> np.ndarray:
    """The force that acted over each tick, aligned with the position at its end (N, 3).

    The human wrench logged at tick k acted over the tick that ends there; the
    plant's contact wrench is evaluated at the state of tick k and acts over
    the *next* tick, so it is shifted by one.
    """
    human = logs["f_human"][:, :3]
    contact = logs["f_true"][:, :3] - human
    shifted = np.vstack([contact[:1], contact[:-1]])
    return human + shifted


def used_force(logs: dict, source: str) -> np.ndarray:
    """The force the admittance read, per tick (N, 3): observer, sensor or truth."""
    return logs[{"observer": "f_est", "sensor": "f_sensor", "truth": "f_true"}[source]][:, :3]


def analyse(logs: dict, adm_set: AdmittanceSet, dt: float, condition: str = "free",
            source: str = "truth", lead_s: float | None = None, period: float = PERIOD) -> dict:
    """Per axis: lines, rendered and desired H, errors, coherence, fitted M/D/K,
    of a run of multisine period ``period`` [s] (``run_condition``'s).

    Also, per axis, the FRF of the force the admittance read over the true
    force (``force_read_*``: the estimate's lag and gain). In the ``held``
    condition the desired admittance is the set's own (not scaled): the
    ``limit_ratio`` per line is |X/F| / |H_d|, and ``limit_up_to_hz`` the
    frequency up to which it stays below ``LIMIT_RATIO``. With ``lead_s``
    (the virtual model's lead over the force path [s], a rendering that has
    one), observer-fed, ``given_force_read`` is the rendering with the force
    estimate's error taken out (``_given_force_read``).
    """
    force = applied_force(logs)
    read = used_force(logs, source) if "f_est" in logs else None
    result = {}
    for a, lines in enumerate(axis_lines(period)):
        frf = estimate_frf(force[:, a], logs["x"][:, a], dt, period, lines)
        m, d, k = adm_set.M_d[a], adm_set.D_d[a], adm_set.K_d[a]
        cmp = compare(frf, m, d, k)
        fit = fit_mdk(frf, FIT_BAND_HZ)
        band = (frf.frequency >= TARGET_BAND_HZ[0]) & (frf.frequency <= TARGET_BAND_HZ[1] + 1e-9)
        axis = result[AXES[a]] = {
            "frequency_hz": frf.frequency,
            "response_re": frf.response.real,
            "response_im": frf.response.imag,
            "magnitude_error_db": cmp.magnitude_error_db,
            "phase_error_deg": cmp.phase_error_deg,
            "coherence": frf.coherence,
            "valid_up_to_hz": cmp.valid_up_to_hz,
            "max_abs_db_to_3hz": float(np.max(np.abs(cmp.magnitude_error_db[band]))),
            "max_abs_deg_to_3hz": float(np.max(np.abs(cmp.phase_error_deg[band]))),
            "min_coherence_to_3hz": float(np.min(frf.coherence[band])),
            "fit": {"M": fit.M, "D": fit.D, "K": fit.K, "band_hz": list(fit.band_hz)},
            "desired": {"M": m, "D": d, "K": k},
            "periods_averaged": frf.periods,
        }
        if read is not None:
            est = estimate_frf(force[:, a], read[:, a], dt, period, lines)
            axis["force_read_db"] = 20 * np.log10(np.abs(est.response))
            axis["force_read_deg"] = np.degrees(np.angle(est.response))
            # Observer-fed only: the F/T reading carries the gripper's inertial
            # force, itself a response of the motion, so its "error" is not an input.
            if lead_s is not None and source == "observer" and condition != HELD:
                axis["given_force_read"] = _given_force_read(
                    force[:, a], read[:, a], logs["x"][:, a], dt, lines, (m, d, k), band, lead_s,
                    period)
        if condition == HELD:
            ratio = np.abs(frf.response) / np.abs(admittance_response(frf.frequency, m, d, k))
            axis["limit_ratio"] = ratio
            axis["limit_up_to_hz"] = valid_up_to(frf.frequency, ratio < LIMIT_RATIO)
    result["contact_fraction"] = float(np.mean(logs["contact"][int(period / dt):]))
    if "saturated" in logs:  # ticks with a motor at its peak torque
        result["saturated_tick_fraction"] = float(np.mean(logs["saturated"]))
    return result


def _given_force_read(force, read, x, dt, lines, mdk, band, lead_s: float,
                      period: float = PERIOD) -> dict:
    """The rendering with the force estimate's error taken out: ``x`` less the
    desired admittance's response to ``read`` advanced by ``lead_s`` (the
    virtual model is tracked that far ahead, so that is the force it renders)
    minus ``force`` (``response_to_force_error``), against the true force,
    compared with the desired admittance. Exact where the arm's own yield to
    the part of the push the estimate missed (the ``held`` condition) is
    small next to |H_d|."""
    n = int(round(lead_s / dt))
    led = np.concatenate([read[n:], np.repeat(read[-1:], n)]) if n > 0 else read
    error = led - force
    m, d, k = mdk
    frf = estimate_frf(force, x - response_to_force_error(error, dt, m, d, k), dt, period, lines)
    cmp = compare(frf, m, d, k)
    return {"magnitude_error_db": cmp.magnitude_error_db, "phase_error_deg": cmp.phase_error_deg,
            "valid_up_to_hz": cmp.valid_up_to_hz,
            "max_abs_db_to_3hz": float(np.max(np.abs(cmp.magnitude_error_db[band]))),
            "max_abs_deg_to_3hz": float(np.max(np.abs(cmp.phase_error_deg[band])))}
