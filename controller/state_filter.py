"""A critically damped 2nd-order filter that also returns derivatives.

Used to differentiate required velocities and torques (``ddq_r``,
``dtau_tid``, ``ddtau_tid`` of eqs. 36, 39) without amplifying the 1 kHz
sample noise. ``state_filter_step`` is the compiled kernel, so that other
kernels can run the filter inside their own tick.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.linalg import expm

from .errors import InvalidParameter


def _f64(x) -> np.ndarray:
    """``x`` itself if it is an array (the kernels take any dtype), else as floats."""
    return x if type(x) is np.ndarray else np.asarray(x, dtype=float)


@njit(cache=True)
def state_filter_channel(coef, c, inv_dt, y, dy, u):
    """One exact step of ``y'' = w^2 (u - y) - 2 zeta w y'`` on channel ``c``.

    ``coef`` rows ``a11, a12, a21, a22, b1, b2`` (the discrete state
    matrix and input vector); ``y[c]``, ``dy[c]`` advance in place with the
    input ``u`` held.  Returns the new ``y``, ``dy`` and the mean second
    derivative over the step ``(dy_{k+1} - dy_k) / dt``.
    """
    y0, dy0 = y[c], dy[c]
    y1 = coef[0, c] * y0 + coef[1, c] * dy0 + coef[4, c] * u
    dy1 = coef[3, c] * dy0 + coef[2, c] * y0 + coef[5, c] * u
    y[c], dy[c] = y1, dy1
    return y1, dy1, dy1 * inv_dt - dy0 * inv_dt


@njit(cache=True)
def state_filter_step(u, coef, inv_dt, y, dy, out_y, out_dy, out_ddy) -> None:
    """``state_filter_channel`` on every channel with input ``u``, outputs into ``out_*``."""
    for c in range(y.shape[0]):
        out_y[c], out_dy[c], out_ddy[c] = state_filter_channel(coef, c, inv_dt, y, dy, u[c])


class StateVariableFilter:
    """Critically damped 2nd-order filter that also returns derivatives.

    ``y'' = w^2 (u - y) - 2 zeta w y'`` per channel, discretised exactly for a
    sample-and-hold input.  ``update(u)`` returns the filtered value, its
    first and second time derivative.  Used to differentiate required
    velocities and torques (``ddq_r``, ``dtau_tid``, ``ddtau_tid``) without
    amplifying the 1 kHz sample noise: a finite difference of a 1 ms signal
    multiplies noise by 1000 per derivative, this filter rolls it off above
    ``cutoff_hz`` at the price of a lag of about ``2 / (2 pi cutoff_hz)``.

    Args:
        n_channels: number of independent channels.
        cutoff_hz: natural frequency ``w / (2 pi)`` [Hz], one for all
            channels or one per channel.
        dt: sample period [s].
        zeta: damping ratio [-] (1 = critically damped, no overshoot).
    """

    def __init__(self, n_channels: int, cutoff_hz, dt: float, zeta: float = 1.0) -> None:
        cutoffs = np.broadcast_to(np.asarray(cutoff_hz, dtype=float), (n_channels,))
        if not (np.all(np.isfinite(cutoffs)) and np.all(cutoffs > 0) and np.all(cutoffs < 0.5 / dt)):
            raise InvalidParameter(f"cutoff_hz must be in (0, {0.5 / dt}) Hz, got {cutoff_hz}")
        coef = np.zeros((6, n_channels))  # rows a11, a12, a21, a22, b1, b2
        for k, fc in enumerate(cutoffs):
            w = 2.0 * np.pi * fc
            a = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
            b = np.array([0.0, w * w])
            ad = expm(a * dt)
            bd = np.linalg.solve(a, (ad - np.eye(2)) @ b)
            coef[:4, k] = ad.ravel()
            coef[4:, k] = bd
        self._coef = coef
        self._dt = float(dt)
        self._n = int(n_channels)
        self.y = np.zeros(n_channels)
        self.dy = np.zeros(n_channels)
        self._out = (np.zeros(n_channels), np.zeros(n_channels), np.zeros(n_channels))

    def reset(self, value: np.ndarray | float = 0.0) -> None:
        """At rest at ``value`` (zero derivatives)."""
        self.y[:] = value
        self.dy[:] = 0.0
        for a in self._out:
            a[:] = 0.0
        self._out[0][:] = value

    def compiled_state(self) -> tuple:
        """``(coef, 1 / dt, y, dy, out_y, out_dy, out_ddy)``: the arguments of
        ``state_filter_step`` after the input, so that a compiled caller can
        run this filter inside its own kernel (the outputs are ``update``'s views)."""
        return (self._coef, 1.0 / self._dt, self.y, self.dy, *self._out)

    def update(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One sample ``u_k``; returns views ``(y, dy/dt, d2y/dt2)``.

        The state advances with ``u_k`` held for one step; ``y`` and ``dy/dt``
        are the state after the step and ``d2y/dt2`` is the mean second
        derivative over the step, ``(dy_{k+1} - dy_k) / dt`` (exact for the
        sampled filter).  Evaluating ``w^2 (u - y) - 2 zeta w dy`` instead
        would mix ``u_k`` with a state half a sample away, an error of order
        ``w^2 dt du/dt`` that dominates at these cut-offs.  The views stay
        valid until the next call.
        """
        u = _f64(u)
        if u.shape != (self._n,):
            u = np.broadcast_to(u, (self._n,))
        out_y, out_dy, out_ddy = self._out
        state_filter_step(u, self._coef, 1.0 / self._dt, self.y, self.dy, out_y, out_dy, out_ddy)
        return self._out


__all__ = ["StateVariableFilter", "state_filter_channel", "state_filter_step"]
