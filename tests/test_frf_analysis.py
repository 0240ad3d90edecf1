"""The FRF estimator and fit recover a known linear system (app/frf_analysis.py).

The reference is independent of the estimator: a mass-spring-damper
``M x'' + D x' + K x = f`` integrated by ``scipy.signal.lsim`` (input
linearly interpolated between samples), driven by the same multisine the
experiment uses, with H_d = 1 / (K - M w^2 + j D w) in closed form.
"""

import numpy as np
import pytest
from scipy import signal

from app.frf_analysis import (Multisine, admittance_response, compare, estimate_frf,
                                          fit_mdk, interleaved_lines, response_to_force_error)
from controller.errors import InvalidParameter

DT = 1e-3
PERIOD = 10.0
M, D, K = 40.0, 200.0, 1200.0  # section 5.3, z


def _msd_run(m, d, k, periods=4, noise=0.0, seed=0):
    lines = interleaved_lines(1, 50, 3)[0]  # 0.1-4.9 Hz, every third line (x's share)
    ms = Multisine.random_phases(PERIOD, lines, rms=5.0, rng=np.random.default_rng(seed))
    t = np.arange(int(periods * PERIOD / DT)) * DT
    f = ms.value(t)
    _, x, _ = signal.lsim(signal.lti([1.0], [m, d, k]), f, t)
    x = x + noise * np.random.default_rng(seed + 1).standard_normal(x.size)
    return ms, t, f, x


@pytest.mark.parametrize("mdk", [(M, D, K), (25.0, 250.0, 0.0), (4.0, 80.0, 400.0), (40.0, 400.0, 16000.0)])
def test_the_estimate_of_a_simulated_mass_spring_damper_is_within_0p1_db_and_0p5_deg(mdk):
    ms, _, f, x = _msd_run(*mdk)
    frf = estimate_frf(f, x, DT, PERIOD, ms.lines)
    cmp = compare(frf, *mdk)
    assert frf.periods == 3
    assert np.max(np.abs(cmp.magnitude_error_db)) < 0.1
    assert np.max(np.abs(cmp.phase_error_deg)) < 0.5
    assert np.all(frf.coherence > 0.999)
    assert cmp.valid_up_to_hz == pytest.approx(4.9)


def test_the_least_squares_fit_recovers_m_d_and_k():
    ms, _, f, x = _msd_run(M, D, K)
    fit = fit_mdk(estimate_frf(f, x, DT, PERIOD, ms.lines), band_hz=(0.1, 3.0))
    assert fit.M == pytest.approx(M, rel=0.005)
    assert fit.D == pytest.approx(D, rel=0.005)
    assert fit.K == pytest.approx(K, rel=0.005)
    assert fit.band_hz == (0.1, 3.0)


def test_the_comparison_flags_a_delayed_response_from_the_frequency_where_it_exceeds_5_deg():
    ms, t, f, x = _msd_run(M, D, K)
    delay = 20  # samples: 20 ms, i.e. 7.2 deg per Hz
    late = np.concatenate([np.zeros(delay), x[:-delay]])
    cmp = compare(estimate_frf(f, late, DT, PERIOD, ms.lines), M, D, K)
    assert np.allclose(cmp.phase_error_deg, -360.0 * cmp.frequency * delay * DT, atol=0.5)
    # 5 deg is reached at 0.69 Hz: the last line within both limits is 0.4 Hz.
    assert cmp.valid_up_to_hz == pytest.approx(0.4)


def test_coherence_drops_where_output_noise_swamps_the_response():
    ms, _, f, x = _msd_run(M, D, K, periods=6, noise=2e-3)
    frf = estimate_frf(f, x, DT, PERIOD, ms.lines)
    # |H| falls as 1/(M w^2) above the resonance: the top lines carry least signal.
    assert frf.coherence[0] > 0.98
    assert frf.coherence[-1] < 0.9


def test_the_multisine_puts_energy_only_on_its_lines_with_the_stated_rms():
    lines = interleaved_lines(1, 50, 3)
    assert [a[:3].tolist() for a in lines] == [[1, 4, 7], [2, 5, 8], [3, 6, 9]]
    ms = Multisine.random_phases(PERIOD, lines[1], rms=3.0, rng=np.random.default_rng(1))
    t = np.arange(int(PERIOD / DT)) * DT
    v = ms.value(t)
    assert np.sqrt(np.mean(v**2)) == pytest.approx(3.0, rel=1e-9)
    spectrum = np.abs(np.fft.rfft(v))
    excited = np.zeros(spectrum.size, dtype=bool)
    excited[lines[1]] = True
    assert np.max(spectrum[~excited]) < 1e-9 * np.max(spectrum)


def test_admittance_response_is_the_closed_form_at_dc_and_resonance():
    assert admittance_response(0.0, M, D, K) == pytest.approx(1.0 / K)
    wn = np.sqrt(K / M)
    assert admittance_response(wn / (2 * np.pi), M, D, K) == pytest.approx(1.0 / (1j * D * wn))


def test_too_short_a_record_or_a_line_beyond_nyquist_is_refused():
    ms, _, f, x = _msd_run(M, D, K, periods=2)
    with pytest.raises(InvalidParameter, match="at least 2 periods"):
        estimate_frf(f, x, DT, PERIOD, ms.lines)
    ms, _, f, x = _msd_run(M, D, K, periods=3)
    with pytest.raises(InvalidParameter, match="lines must lie"):
        estimate_frf(f, x, DT, PERIOD, [10_000])
    with pytest.raises(InvalidParameter, match="period"):
        Multisine.random_phases(-1.0, [1], 1.0, np.random.default_rng(0))


def test_the_valid_band_ends_before_the_first_failing_line():
    from app.frf_analysis import valid_up_to

    f = np.array([0.1, 0.2, 0.3])
    assert valid_up_to(f, [True, True, True]) == pytest.approx(0.3)
    assert valid_up_to(f, [True, False, True]) == pytest.approx(0.1)
    assert valid_up_to(f, [False, True, True]) == 0.0


def test_the_response_to_a_constant_force_error_is_the_closed_form_spring_or_drift():
    t = np.arange(int(60.0 / DT)) * DT
    bias = np.full(t.size, 0.1)  # N
    # With a spring it settles at e / K; without one it drifts at e / D after M / D.
    assert response_to_force_error(bias, DT, M, D, K)[-1] == pytest.approx(0.1 / K, rel=1e-4)
    drift = response_to_force_error(bias, DT, 25.0, 250.0, 0.0)
    assert np.gradient(drift, DT)[-1] == pytest.approx(0.1 / 250.0, rel=1e-4)
    assert drift[-1] == pytest.approx(0.1 / 250.0 * (60.0 - 25.0 / 250.0), rel=1e-3)


def test_a_force_bias_ruins_a_free_drag_frf_and_taking_its_response_out_restores_it():
    """K_d = 0: an exact rendering of a force read 0.1 N off drifts, and the
    drift shows at every line; less the error's response it is exact again."""
    m, d, k = 25.0, 250.0, 0.0
    ms, t, f, _ = _msd_run(m, d, k)
    read = f + 0.1
    _, x, _ = signal.lsim(signal.lti([1.0], [m, d, k]), read, t)
    biased = compare(estimate_frf(f, x, DT, PERIOD, ms.lines), m, d, k)
    assert biased.valid_up_to_hz < 1.0
    fixed = compare(estimate_frf(f, x - response_to_force_error(read - f, DT, m, d, k), DT, PERIOD,
                                 ms.lines), m, d, k)
    assert np.max(np.abs(fixed.magnitude_error_db)) < 0.1
    assert np.max(np.abs(fixed.phase_error_deg)) < 0.5
