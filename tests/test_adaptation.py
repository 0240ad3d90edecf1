"""The projection function of eqs. (30)-(33)."""

import numpy as np
import pytest

from controller.adaptation import (
    AdaptationGains,
    ParameterBounds,
    project_update,
    projection_rate,
    property_31,
)
from controller.errors import VdcError


def test_projection_never_leaves_its_bounds():
    rng = np.random.default_rng(0)
    lower, upper = -rng.uniform(0.1, 2.0, 50), rng.uniform(0.1, 2.0, 50)
    theta = np.zeros(50)
    for _ in range(2000):
        s = rng.normal(scale=100.0, size=50)  # steps far larger than the box
        theta = project_update(theta, s, 1.0, lower, upper, 1e-3)
        assert np.all(theta >= lower) and np.all(theta <= upper)


def test_projection_satisfies_property_31_for_every_admissible_constant():
    rng = np.random.default_rng(1)
    worst = -np.inf
    for _ in range(500):
        lower = rng.uniform(-1.0, 0.0, 20)
        upper = lower + rng.uniform(0.0, 2.0, 20)
        p = rng.uniform(lower, upper)
        # Half of the cases start on a bound, where the projection acts.
        on_bound = rng.random(20) < 0.5
        p[on_bound] = np.where(rng.random(20) < 0.5, lower, upper)[on_bound]
        s = rng.normal(scale=rng.choice([0.01, 1.0, 1e3]), size=20)
        rho = rng.uniform(0.1, 10.0, 20)
        dt = 1e-3
        p_new = project_update(p, s, rho, lower, upper, dt)
        for _ in range(5):
            p_c = rng.uniform(lower, upper)
            worst = max(worst, property_31(p_c, p, p_new, s, rho, dt).max())
    assert worst <= 1e-9


def test_continuous_projection_rate_satisfies_property_31():
    rng = np.random.default_rng(2)
    lower, upper = np.zeros(1000), np.ones(1000)
    p = rng.choice([0.0, 0.5, 1.0], size=1000)
    s = rng.normal(size=1000)
    k = 3.0
    rate = projection_rate(p, s, k, lower, upper)
    p_c = rng.uniform(lower, upper)
    assert np.all((p_c - p) * (s - rate / k) <= 1e-15)
    # Off the bounds, or pointing inward, the rate is the plain gradient k s.
    free = (p == 0.5) | ((p == 0.0) & (s > 0)) | ((p == 1.0) & (s < 0))
    np.testing.assert_allclose(rate[free], k * s[free])
    np.testing.assert_array_equal(rate[~free], 0.0)


def test_update_inside_the_box_is_an_euler_step_of_eq_30():
    theta = np.array([0.2, -0.3])
    new = project_update(theta, np.array([1.0, -2.0]), np.array([0.5, 2.0]), -1.0, 1.0, 1e-3)
    np.testing.assert_allclose(new, theta + 1e-3 * np.array([0.5, -4.0]))


def test_update_in_place_uses_the_old_value():
    theta = np.array([0.2, -0.3])
    project_update(theta, np.array([1.0, 1.0]), 1.0, -1.0, 1.0, 0.1, out=theta)
    np.testing.assert_allclose(theta, [0.3, -0.2])


def test_bounds_around_a_nominal_value_are_symmetric_with_a_floor():
    b = ParameterBounds.around(np.array([2.0, 0.0, -1.0]), 0.25, 0.1)
    np.testing.assert_allclose(b.lower, [1.4, -0.1, -1.35])
    np.testing.assert_allclose(b.upper, [2.6, 0.1, -0.65])
    assert b.contains(np.array([2.0, 0.0, -1.0]))
    assert not b.contains(np.array([2.7, 0.0, -1.0]))


@pytest.mark.parametrize(
    "lower, upper, field",
    [
        ([0.0, 1.0], [1.0, 0.5], "upper"),
        ([0.0, np.nan], [1.0, 1.0], "lower"),
        ([0.0, 0.0], [1.0, np.inf], "upper"),
        ([0.0, 0.0], [1.0, 1.0, 1.0], "upper"),
    ],
)
def test_bad_bounds_are_refused(lower, upper, field):
    with pytest.raises(VdcError, match=field):
        ParameterBounds(np.array(lower), np.array(upper))


def test_negative_or_nan_gains_are_refused():
    with pytest.raises(VdcError, match="rho"):
        AdaptationGains(np.array([1.0, -1.0]))
    with pytest.raises(VdcError, match="rho"):
        AdaptationGains(np.array([np.nan]))
    with pytest.raises(VdcError, match="fraction"):
        ParameterBounds.around(np.ones(2), -0.1)
