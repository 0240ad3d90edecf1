import numpy as np
import pytest
from scipy import signal

from controller.errors import VdcError
from controller.filters import ButterworthLowPass, LowPassParameters


def test_sample_by_sample_filter_matches_scipy_batch_filter():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((2000, 3))
    params = LowPassParameters(cutoff_hz=3.0)
    filt = ButterworthLowPass(params, 3)
    y = np.array([filt.update(row) for row in x])
    sos = signal.butter(4, 3.0, fs=1000.0, output="sos")
    np.testing.assert_allclose(y, signal.sosfilt(sos, x, axis=0), atol=1e-10)


def test_reset_starts_in_steady_state():
    filt = ButterworthLowPass(LowPassParameters(cutoff_hz=5.0), 2)
    filt.reset(np.array([1.5, -2.0]))
    for _ in range(10):
        y = filt.update(np.array([1.5, -2.0]))
    np.testing.assert_allclose(y, [1.5, -2.0], atol=1e-9)


@pytest.mark.parametrize("cutoff", [0.0, -1.0, 500.0, float("nan")])
def test_cutoff_outside_zero_to_nyquist_is_refused(cutoff):
    with pytest.raises(VdcError, match="cutoff_hz"):
        LowPassParameters(cutoff_hz=cutoff)
