"""The VDC rigid-body form (eq. 4) and its 13-parameter regressor (eq. 29).

References built independently here: M_A, C_A, G_A written out from
``shared/notes/vdc-formulas.md``, and pinocchio's spatial Newton-Euler
``I a + v x* I v``.
"""

import numpy as np
import pinocchio as pin
import pytest

from controller.errors import VdcError
from controller.model import RigidBodyParameters, nominal_arm_model
from controller.rigid_body import (
    coriolis_matrix,
    gravity_vector,
    mass_matrix,
    regressor,
    regressor_batch,
)


def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _note_matrices(m, r, ic, w, g):
    """M_A, C_A, G_A exactly as written in vdc-formulas.md."""
    s, ww, i3 = _skew(r), _skew(w), np.eye(3)
    big_m = np.block([[m * i3, -m * s], [m * s, ic - m * s @ s]])
    big_c = np.block([[m * ww, -m * ww @ s], [m * s @ ww, ww @ ic + ic @ ww - m * s @ ww @ s]])
    big_g = np.concatenate([m * g, m * s @ g])
    return big_m, big_c, big_g


def _random_body(rng):
    m = rng.uniform(0.2, 5.0)
    r = rng.normal(scale=0.1, size=3)
    a = rng.normal(size=(3, 3))
    ic = 0.01 * (a @ a.T) + 1e-3 * np.eye(3)
    return RigidBodyParameters(mass=m, com=r, inertia_com=ic)


def test_regressor_times_theta_equals_rigid_body_dynamics():
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(200):
        body = _random_body(rng)
        dv_r, v_r = rng.normal(size=6), rng.normal(size=6)
        w, g = rng.normal(size=3), rng.normal(scale=10.0, size=3)
        big_m, big_c, big_g = _note_matrices(body.mass, body.com, body.inertia_com, w, g)
        expected = big_m @ dv_r + big_c @ v_r + big_g
        got = regressor(dv_r, v_r, w, g) @ body.theta()
        worst = max(worst, np.abs(got - expected).max() / max(1.0, np.abs(expected).max()))
    assert worst < 1e-12


def test_module_matrices_equal_the_formulas_of_the_note():
    rng = np.random.default_rng(1)
    for _ in range(20):
        body = _random_body(rng)
        w, g = rng.normal(size=3), rng.normal(size=3)
        big_m, big_c, big_g = _note_matrices(body.mass, body.com, body.inertia_com, w, g)
        np.testing.assert_allclose(mass_matrix(body), big_m, atol=1e-14)
        np.testing.assert_allclose(coriolis_matrix(body, w), big_c, atol=1e-14)
        np.testing.assert_allclose(gravity_vector(body, g), big_g, atol=1e-14)


def test_coriolis_matrix_is_skew_symmetric():
    rng = np.random.default_rng(2)
    body = _random_body(rng)
    c = coriolis_matrix(body, rng.normal(size=3))
    np.testing.assert_allclose(c + c.T, 0.0, atol=1e-14)


def test_regressor_with_required_velocity_equal_to_measured_is_newton_euler():
    rng = np.random.default_rng(3)
    for _ in range(50):
        body = _random_body(rng)
        v, dv, g = rng.normal(size=6), rng.normal(size=6), rng.normal(scale=10.0, size=3)
        inertia = pin.Inertia(body.mass, body.com, body.inertia_com)
        # Gravity as an upward acceleration of the frame: F = I (a + [g; 0]) + v x* I v.
        acc = pin.Motion(dv + np.concatenate([g, np.zeros(3)]))
        vel = pin.Motion(v)
        expected = (inertia * acc + vel.cross(inertia * vel)).vector
        got = regressor(dv, v, v[3:], g) @ body.theta()
        np.testing.assert_allclose(got, expected, atol=1e-12)


def test_regressor_of_the_gen3_bodies_reproduces_their_gravity_wrench():
    arm = nominal_arm_model()
    g = np.array([0.3, -2.0, 9.5])
    for body in (*arm.links, arm.obj):
        y = regressor(np.zeros(6), np.zeros(6), np.zeros(3), g)
        expected = np.concatenate([body.mass * g, body.mass * np.cross(body.com, g)])
        np.testing.assert_allclose(y @ body.theta(), expected, atol=1e-12)


def test_batched_regressor_equals_one_body_at_a_time():
    rng = np.random.default_rng(4)
    dv, v = rng.normal(size=(5, 6)), rng.normal(size=(5, 6))
    w, g = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    batch = regressor_batch(dv, v, w, g)
    for k in range(5):
        np.testing.assert_allclose(batch[k], regressor(dv[k], v[k], w[k], g[k]), atol=1e-15)


@pytest.mark.parametrize("bad", ["dV_r", "V_r", "w", "g_up"])
def test_regressor_refuses_wrong_shapes(bad):
    args = {"dV_r": np.zeros(6), "V_r": np.zeros(6), "w": np.zeros(3), "g_up": np.zeros(3)}
    args[bad] = np.zeros(4)
    with pytest.raises(VdcError, match=bad):
        regressor(**args)
