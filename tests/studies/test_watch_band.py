"""studies.watch_band: the studies' offline filter is the live watch's band."""

import numpy as np
from scipy import signal

from controller.oscillation import LIMIT_CYCLE_BAND_HZ, OscillationWatchParameters
from studies.watch_band import WATCH_BAND


def test_the_studies_band_passes_the_watchs_band_and_stops_outside_it():
    lo, hi = OscillationWatchParameters().band_hz
    assert (lo, hi) == LIMIT_CYCLE_BAND_HZ
    freqs = np.array([lo / 4, lo, np.sqrt(lo * hi), hi, hi * 4])
    _, h = signal.sosfreqz(WATCH_BAND, worN=freqs, fs=1000.0)
    gain = np.abs(h)
    assert gain[2] > 0.99                                   # the middle of the band passes
    np.testing.assert_allclose(gain[[1, 3]], 1 / np.sqrt(2), rtol=0.02)  # -3 dB at its edges
    assert gain[0] < 0.01 and gain[4] < 0.01                # two octaves out it is stopped
