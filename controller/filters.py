"""Causal, sample-by-sample Butterworth low-pass filters (section 5.1).

The paper filters the measured joint torque (3 Hz) and the task-space
acceleration (5 Hz) with 4th-order Butterworth filters.  The design comes from
scipy; the state is kept here so that the filter runs one sample per control
tick.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import signal

from .errors import InvalidParameter


@dataclass(frozen=True)
class LowPassParameters:
    """A Butterworth low-pass design.

    Attributes:
        cutoff_hz: -3 dB frequency [Hz], below the Nyquist frequency.
        sample_rate_hz: sampling rate [Hz].
        order: filter order [-].
    """

    cutoff_hz: float
    sample_rate_hz: float = 1000.0
    order: int = 4

    def __post_init__(self) -> None:
        if not (np.isfinite(self.sample_rate_hz) and self.sample_rate_hz > 0):
            raise InvalidParameter(f"sample_rate_hz must be positive, got {self.sample_rate_hz}")
        if not (np.isfinite(self.cutoff_hz) and 0 < self.cutoff_hz < 0.5 * self.sample_rate_hz):
            raise InvalidParameter(
                f"cutoff_hz must be in (0, {0.5 * self.sample_rate_hz}) Hz, got {self.cutoff_hz}"
            )
        if int(self.order) != self.order or not 1 <= self.order <= 8:
            raise InvalidParameter(f"order must be an integer in [1, 8], got {self.order}")


@njit(cache=True)
def sos_step(b: np.ndarray, a: np.ndarray, z: np.ndarray, x: np.ndarray, y: np.ndarray) -> None:
    """One sample of every channel through cascaded second-order sections.

    Direct form II transposed, section ``k``::

        y_k    = b0 x_k + z0
        z0    <- b1 x_k - a1 y_k + z1
        z1    <- b2 x_k - a2 y_k

    and the output of section ``k`` is the input of section ``k + 1``.
    ``b`` (n_sections, 3), ``a`` (n_sections, 3) with ``a0 = 1``, state
    ``z`` (n_sections, 2, n_channels) updated in place, ``y = filtered x``.
    """
    for c in range(x.shape[0]):
        v = x[c]
        for k in range(b.shape[0]):
            out = b[k, 0] * v + z[k, 0, c]
            z[k, 0, c] = b[k, 1] * v - a[k, 1] * out + z[k, 1, c]
            z[k, 1, c] = b[k, 2] * v - a[k, 2] * out
            v = out
        y[c] = v


class ButterworthLowPass:
    """A vector of independent channels filtered by one Butterworth design.

    Uses second-order sections (numerically safe at low cut-offs) written as
    a direct-form-II-transposed recursion (``sos_step``, compiled: one
    sample costs ~1 us instead of ~12 us as numpy array operations).
    """

    def __init__(self, params: LowPassParameters, n_channels: int) -> None:
        self.params = params
        self._sos = signal.butter(
            params.order, params.cutoff_hz, btype="low", fs=params.sample_rate_hz, output="sos"
        )
        self._n = int(n_channels)
        self._zi_unit = signal.sosfilt_zi(self._sos)  # (n_sections, 2) for a unit step
        self._z = np.zeros((self._sos.shape[0], 2, self._n))
        self._b = self._sos[:, :3].copy()
        self._a = self._sos[:, 3:].copy()

    def reset(self, value: np.ndarray | float = 0.0) -> None:
        """Start in steady state at ``value`` (no start-up transient)."""
        v = np.broadcast_to(np.asarray(value, dtype=float), (self._n,))
        self._z[:] = self._zi_unit[:, :, None] * v[None, None, :]

    def update(self, x: np.ndarray) -> np.ndarray:
        """Filter one sample of every channel (n_channels,); returns a new array."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self._n,):
            raise InvalidParameter(f"expected {self._n} channels, got shape {x.shape}")
        y = np.empty(self._n)
        sos_step(self._b, self._a, self._z, x, y)
        return y

    def compiled_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(b, a, z)``, the arrays that ``sos_step(b, a, z, x, y)`` reads and
        advances: lets a compiled caller run this filter inside its own kernel."""
        return self._b, self._a, self._z
