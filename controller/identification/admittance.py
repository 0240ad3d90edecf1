"""The rendered admittance M, D, K of one axis from a recorded motion (eq. 18, Table 3).

Wrenches are those applied to the robot, as in ``controller/admittance.py``.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from ..errors import InvalidParameter
from ._checks import _positive, _same_length, _samples


def identify_admittance(
    x: np.ndarray,
    dx: np.ndarray,
    ddx: np.ndarray,
    f: np.ndarray,
    *,
    fit_stiffness: bool = True,
    sample_rate_hz: float | None = None,
    cutoff_hz: float | None = None,
) -> tuple[float, float, float]:
    """M, D, K of one axis from ``f = M ddx + D dx + K x`` (eq. 18, Table 3).

    Here the inputs are already *errors* and ``f`` is the force that drives
    the admittance, ``f_e - f_d`` [N] with ``f_e, f_d`` applied *to the
    robot* at {E} (the project's convention, ``controller/admittance.py``;
    the paper's eq. 18 writes the same thing as ``f_d - f_e`` with the
    opposite sign of F_e).  ``identify_admittance_tracking`` forms the
    errors from desired and actual trajectories.

    Args:
        x: position error ``x - x_d`` (N,) [m] (or [rad] for a rotation axis).
        dx: velocity error (N,) [m/s].
        ddx: acceleration error (N,) [m/s^2].
        f: driving force ``f_e - f_d`` (N,) [N] (or [N m]); with ``f_d = 0``
            simply the external force on the robot (e.g. the F/T reading).
        fit_stiffness: False fixes K = 0 (free drag, Table 1).
        sample_rate_hz, cutoff_hz: when both are given, every signal (the
            regressors *and* f) goes through the same zero-phase 4th-order
            Butterworth low-pass first: the model is linear, so this keeps
            the equation exact while removing the differentiation noise that
            would otherwise bias M and D toward zero (errors in variables).
            The first and last ``3 / cutoff_hz`` seconds are then left out.

    Returns:
        (M [kg], D [N s/m], K [N/m]) (K = 0 when not fitted).
    """
    x = _samples("x", x)
    dx = _samples("dx", dx)
    ddx = _samples("ddx", ddx)
    f = _samples("f", f)
    _same_length(x=x, dx=dx, ddx=ddx, f=f)
    cols = [ddx, dx] + ([x] if fit_stiffness else [])
    a = np.column_stack(cols)
    b = f
    if (sample_rate_hz is None) != (cutoff_hz is None):
        raise InvalidParameter("give both sample_rate_hz and cutoff_hz, or neither")
    if cutoff_hz is not None:
        fs = _positive("sample_rate_hz", sample_rate_hz)
        fc = _positive("cutoff_hz", cutoff_hz)
        if fc >= 0.5 * fs:
            raise InvalidParameter(f"cutoff_hz must be below Nyquist ({0.5 * fs} Hz), got {fc}")
        sos = signal.butter(4, fc, fs=fs, output="sos")
        a = signal.sosfiltfilt(sos, a, axis=0)
        b = signal.sosfiltfilt(sos, b)
        # filtfilt pads each signal on its own, which breaks the relation
        # between x, dx and ddx near the ends: drop three filter time scales.
        edge = int(np.ceil(3.0 * fs / fc))
        if a.shape[0] <= 2 * edge + 3:
            raise InvalidParameter(
                f"need more than {2 * edge + 3} samples to filter at {fc} Hz, got {a.shape[0]}"
            )
        a, b = a[edge:-edge], b[edge:-edge]
    scale = np.maximum(np.linalg.norm(a, axis=0), 1e-300)
    sol, *_ = np.linalg.lstsq(a / scale, b, rcond=None)
    sol = sol / scale
    m, d = float(sol[0]), float(sol[1])
    k = float(sol[2]) if fit_stiffness else 0.0
    return m, d, k


def identify_admittance_tracking(
    x: np.ndarray,
    dx: np.ndarray,
    ddx: np.ndarray,
    f_e: np.ndarray,
    x_d: np.ndarray | None = None,
    dx_d: np.ndarray | None = None,
    ddx_d: np.ndarray | None = None,
    f_d: np.ndarray | None = None,
    **options,
) -> tuple[float, float, float]:
    """M, D, K of one axis from actual and desired trajectories (eq. 18).

    ``f_e - f_d = M (ddx - ddx_d) + D (dx - dx_d) + K (x - x_d)`` (eq. 18 in
    the project's sign convention: ``f_e, f_d`` [N] are applied to the robot,
    ``f_e`` estimated or measured); missing desired signals are zero (the
    Table 1 setting: ``x_d = 0, f_d = 0``).  ``options`` go to
    ``identify_admittance``.
    """
    x = _samples("x", x)

    def desired(name: str, value) -> np.ndarray:
        return np.zeros_like(x) if value is None else _samples(name, value)

    dx, ddx, f_e = _samples("dx", dx), _samples("ddx", ddx), _samples("f_e", f_e)
    x_d, dx_d, ddx_d, f_d = (
        desired("x_d", x_d),
        desired("dx_d", dx_d),
        desired("ddx_d", ddx_d),
        desired("f_d", f_d),
    )
    _same_length(x=x, dx=dx, ddx=ddx, f_e=f_e, x_d=x_d, dx_d=dx_d, ddx_d=ddx_d, f_d=f_d)
    return identify_admittance(x - x_d, dx - dx_d, ddx - ddx_d, f_e - f_d, **options)
