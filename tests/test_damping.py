"""Damping ratio and natural frequency (controller.damping), checked against
the roots of the characteristic polynomial M s^2 + D s + K (numpy.roots)."""

from __future__ import annotations

import numpy as np
import pytest

from controller.damping import (damping_from_ratio, damping_ratio, damping_ratio_or_nan,
                                natural_frequency)
from controller.errors import InvalidParameter

rng = np.random.default_rng(0)
M = rng.uniform(0.5, 500.0, 200)
K = rng.uniform(1.0, 20000.0, 200)
D = rng.uniform(1.0, 5000.0, 200)


def test_zeta_and_omega_n_are_those_of_the_characteristic_polynomials_roots():
    zeta, omega = damping_ratio(M, D, K), natural_frequency(M, K)
    for m, d, k, z, w in zip(M, D, K, zeta, omega):
        roots = np.roots([m, d, k])
        # |s1 s2| = K/M = omega_n^2 and s1 + s2 = -D/M = -2 zeta omega_n.
        assert np.prod(np.abs(roots)) == pytest.approx(w**2, rel=1e-9)
        assert -np.sum(roots).real == pytest.approx(2 * z * w, rel=1e-9)
        # Underdamped exactly when zeta < 1: complex roots.
        assert (abs(roots[0].imag) > 0) == (z < 1.0)


def test_d_to_zeta_to_d_round_trips_to_the_last_bit_and_back():
    zeta = damping_ratio(M, D, K)
    np.testing.assert_array_max_ulp(damping_from_ratio(zeta, M, K), D, maxulp=1)
    np.testing.assert_array_max_ulp(damping_ratio(M, damping_from_ratio(zeta, M, K), K), zeta, maxulp=2)
    # The paper's section 5.3 x axis: D 1000, M 200, K 15000 -> zeta = 1000 / (2 sqrt(3e6)).
    assert damping_ratio([200.0], [1000.0], [15000.0])[0] == pytest.approx(0.288675134594813, rel=1e-14)


@pytest.mark.parametrize("zeta, m, k, words", [
    ([0.7], [25.0], [0.0], "undefined where M_d K_d = 0"),
    ([0.7], [0.0], [100.0], "undefined where M_d K_d = 0"),
    ([0.0], [25.0], [100.0], "must be > 0"),
    ([-1.0], [25.0], [100.0], "must be > 0"),
    ([float("nan")], [25.0], [100.0], "finite"),
    ([float("inf")], [25.0], [100.0], "finite"),
    ([0.7], [-1.0], [100.0], "M_d must be >= 0"),
])
def test_a_ratio_that_cannot_give_a_damping_is_refused_with_the_reason(zeta, m, k, words):
    with pytest.raises(InvalidParameter, match=words.replace("(", r"\(")):
        damping_from_ratio(zeta, m, k)


def test_the_refusal_names_the_axis_and_the_display_shows_nan_there():
    with pytest.raises(InvalidParameter, match="axis z"):
        damping_from_ratio([1.0, 1.0, 1.0], [25.0, 25.0, 12.5], [100.0, 100.0, 0.0])
    with pytest.raises(InvalidParameter, match="axis x, y"):
        damping_ratio([25.0, 25.0, 12.5], [250.0, 250.0, 125.0], [0.0, 0.0, 3.0])
    shown = damping_ratio_or_nan([25.0, 25.0, 12.5], [250.0, 250.0, 125.0], [0.0, 100.0, 0.0])
    assert np.isnan(shown[0]) and np.isnan(shown[2]) and shown[1] == pytest.approx(2.5)
    assert np.isnan(natural_frequency([0.0], [1.0])[0]) and natural_frequency([2.0], [0.0])[0] == 0.0
