"""The compiled (numba) kernels of the 1 kHz tick on the paths the module tests do not reach.

References are written out here from the formulas (``shared/notes/vdc-formulas.md``
and the module docstrings) or taken from numpy/LAPACK, never from the kernels.
"""

import numpy as np
import pytest

from controller.adaptation import ParameterBounds
from controller.flexible_joint import FlexibleJointController
from controller.hierarchical_kernels import _damped_pseudo_inverse, _orientation_error
from controller.observer import _damped_wrench
from controller.rigid_body import _net_wrench_into
from controller.small_linalg import cholesky_det, cholesky_factor, cholesky_solve
from controller.spatial import orientation_error


def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _theta(m, r, ic):
    """theta of eq. (29) in the order of vdc-formulas.md."""
    return np.array([m, *(m * r), m * r[0] ** 2, m * r[1] ** 2, m * r[2] ** 2,
                     m * r[0] * r[1] - ic[0, 1], m * r[0] * r[2] - ic[0, 2],
                     m * r[1] * r[2] - ic[1, 2], ic[0, 0], ic[1, 1], ic[2, 2]])


def test_net_wrench_without_the_regressor_is_the_rigid_body_dynamics_of_eq_4():
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(200):
        m, r = rng.uniform(0.2, 5.0), rng.normal(scale=0.1, size=3)
        a = rng.normal(size=(3, 3))
        ic = 0.01 * (a @ a.T) + 1e-3 * np.eye(3)
        dv, v, w, g = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
        s, ww = _skew(r), _skew(w)
        big_m = np.block([[m * np.eye(3), -m * s], [m * s, ic - m * s @ s]])
        big_c = np.block([[m * ww, -m * ww @ s], [m * s @ ww, ww @ ic + ic @ ww - m * s @ ww @ s]])
        expected = big_m @ dv + big_c @ v + np.concatenate([m * g, m * s @ g])
        got = np.zeros(6)
        _net_wrench_into(_theta(m, r, ic), dv, v, w, g, got)
        worst = max(worst, np.abs(got - expected).max() / max(1.0, np.abs(expected).max()))
    assert worst < 1e-12


def test_cholesky_kernels_solve_like_lapack_and_refuse_indefinite_matrices():
    rng = np.random.default_rng(1)
    for _ in range(50):
        j = rng.normal(size=(6, 7))
        a = j @ j.T + 1e-3 * np.eye(6)
        b = rng.normal(size=6)
        low, x = np.zeros((6, 6)), np.zeros(6)
        assert cholesky_factor(a, low)
        cholesky_solve(low, b, x)
        np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-9, atol=1e-12)
        assert cholesky_det(low) == pytest.approx(np.linalg.det(a), rel=1e-9)
        in_place = a.copy()
        assert cholesky_factor(in_place, in_place)
        np.testing.assert_allclose(np.tril(in_place), low, atol=1e-14)
    indefinite = np.diag([1.0, 2.0, -1e-9, 3.0, 1.0, 1.0])
    assert not cholesky_factor(indefinite, np.zeros((6, 6)))


def _rotation(rng, angle):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    k = _skew(axis)
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.mark.parametrize("angle", [0.0, 1e-10, 1e-4, 0.5, 2.0, np.pi - 1e-6])
def test_compiled_orientation_error_equals_the_spatial_helper(angle):
    rng = np.random.default_rng(2)
    for _ in range(10):
        r_actual = _rotation(rng, rng.uniform(0, np.pi))
        r_desired = _rotation(rng, angle) @ r_actual
        out = np.zeros(3)
        _orientation_error(r_desired, r_actual, out)
        np.testing.assert_allclose(out, orientation_error(r_desired, r_actual), atol=1e-12)


def _eq35_reference(jac, rhs, threshold, max_damping):
    """Eq. (35)'s damping from the smallest eigenvalue of J J^T, then LU."""
    a = jac @ jac.T
    s_min2 = np.linalg.eigvalsh(a)[0]
    damping2 = 0.0
    if s_min2 < threshold ** 2:
        damping2 = max_damping ** 2 * (1.0 - max(s_min2, 0.0) / threshold ** 2)
    return np.linalg.solve(a + damping2 * np.eye(6), rhs), damping2


@pytest.mark.parametrize("s_min", [1.0, 0.06, 0.05, 0.03, 1e-3, 0.0])
def test_damped_pseudo_inverse_follows_the_smallest_singular_value_of_eq_35(s_min):
    rng = np.random.default_rng(3)
    u, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    v, _ = np.linalg.qr(rng.normal(size=(7, 7)))
    sv = np.array([1.2, 0.9, 0.7, 0.5, 0.3, s_min])
    jac = u @ np.hstack([np.diag(sv), np.zeros((6, 1))]) @ v.T
    rhs = rng.normal(size=(6, 2))
    sol, work = np.zeros((6, 2)), np.zeros((2, 6, 6))
    damping2 = _damped_pseudo_inverse(jac, rhs, 0.05 ** 2, 0.05 ** 2, work[0], work[1], sol)
    ref, ref_damping2 = _eq35_reference(jac, rhs, 0.05, 0.05)
    assert damping2 == pytest.approx(ref_damping2, abs=1e-15)
    np.testing.assert_allclose(sol, ref, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("scale", [1.0, 0.05, 1e-4, 0.0])
def test_observer_wrench_kernel_is_damped_least_squares_below_the_manipulability_threshold(scale):
    rng = np.random.default_rng(4)
    jac = rng.normal(scale=0.3, size=(6, 7))
    jac[5] = scale * jac[5] + (1.0 - scale) * jac[4]  # toward a lost direction
    r = rng.normal(size=7)
    a = jac @ jac.T
    w0_sq, lambda_sq = 5e-3 ** 2, 0.03 ** 2
    det = max(np.linalg.det(a), 0.0)
    if det < w0_sq:
        a = a + lambda_sq * (1.0 - det / w0_sq) * np.eye(6)
    expected = np.linalg.solve(a, jac @ r)
    got = np.zeros(6)
    _damped_wrench(jac, r, w0_sq, lambda_sq, got)
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-9 * np.abs(expected).max())


def _joint_reference(c, svf, q, dq, phi, dphi, dq_r, ddq_r, tau_link, tau_t):
    """Eqs. (38)-(41) of ``controller.flexible_joint``'s docstring, one tick after
    ``reset`` (``kf_hat`` not moving yet), in numpy; ``svf`` differentiates tau_tid."""
    vs, dt = c.sign_velocity_scale, c.dt
    ta, tb, kf, q_r = c.theta_a_hat.copy(), c.theta_b_hat.copy(), c.kf_hat.copy(), c.q_r.copy()
    ya = np.stack([dq_r, np.tanh(dq_r / vs)], axis=1)
    e_q = dq_r - dq
    tau_tid = (ya * ta).sum(axis=1) + tau_link + c.k_vq * e_q
    if c.flexible:
        _, dtau, ddtau = svf.update(tau_tid)
        phi_r, dphi_r, ddphi_r = tau_tid / kf + q_r, dtau / kf + dq_r, ddtau / kf + ddq_r
    else:
        phi_r, dphi_r, ddphi_r = q_r, dq_r, ddq_r
    yb = np.stack([ddphi_r, dphi_r, np.tanh(dphi_r / vs)], axis=1)
    e_phi = dphi_r - dphi
    tau = (yb * tb).sum(axis=1) + tau_tid + c.k_vphi * e_phi + c.k_pphi * (phi_r - phi)
    # s_d one tick after reset: the filters start at this tick's readings.
    spring, defl = (tau_tid if tau_t is None else tau_t), phi - q
    e_tau = spring - kf * defl
    s_d = defl * np.sign(e_tau) * np.maximum(np.abs(e_tau) - c.kf_dead_zone, 0.0) / kf
    a, b, k = c.theta_a_bounds, c.theta_b_bounds, c.kf_bounds
    ta = np.clip(ta + dt * c.rho_a * ya * e_q[:, None], a.lower, a.upper)
    tb = np.clip(tb + dt * c.rho_b * yb * e_phi[:, None], b.lower, b.upper)
    s_kf = c.kf_velocity_weight * (tau_tid / kf) * (e_phi - e_q) + c.kf_position_weight * s_d
    kf_new = np.clip(kf + dt * c.rho_kf * s_kf, k.lower, k.upper) if c.flexible else kf
    q_r_new = q + np.clip(q_r + dt * dq_r - q, -c.q_r_limit, c.q_r_limit)
    return tau, tau_tid, phi_r, ta, tb, kf_new, q_r_new


@pytest.mark.parametrize("flexible", [True, False])
@pytest.mark.parametrize("with_torque_sensor", [True, False])
def test_joint_kernel_is_eqs_38_to_41_term_by_term(flexible, with_torque_sensor):
    from controller.state_filter import StateVariableFilter

    rng = np.random.default_rng(5)
    n = 4
    c = FlexibleJointController(
        k_vq=rng.uniform(1, 5, n), k_vphi=rng.uniform(20, 60, n), k_pphi=rng.uniform(500, 1500, n),
        theta_a0=rng.uniform(0, 1, (n, 2)),
        theta_a_bounds=ParameterBounds(np.zeros((n, 2)), np.full((n, 2), 10.0)),
        rho_a=rng.uniform(50, 200, (n, 2)),
        theta_b0=np.tile([0.25, 1.0, 0.5], (n, 1)),
        theta_b_bounds=ParameterBounds(np.tile([0.1, 0.0, 0.0], (n, 1)),
                                       np.tile([0.6, 15.0, 5.0], (n, 1))),
        rho_b=np.tile([2.0, 200.0, 100.0], (n, 1)), kf0=np.full(n, 15000.0),
        kf_bounds=ParameterBounds(np.full(n, 8000.0), np.full(n, 24000.0)),
        rho_kf=np.full(n, 3e8), dt=1e-3, flexible=flexible, kf_position_weight=5.0,
        derivative_cutoff_hz=25.0, kf_velocity_weight=0.7,
        kf_dead_zone=np.array([0.0, 0.5, 2.0, 50.0]),  # none, some, some, all of e_tau
    )
    q, tau0 = rng.uniform(-1, 1, n), rng.normal(size=n)
    c.reset(q, tau0)
    svf = StateVariableFilter(n, 25.0, 1e-3)
    svf.reset(tau0)
    args = (q, rng.normal(size=n), q + 1e-3 * rng.normal(size=n), rng.normal(size=n),
            rng.normal(size=n), rng.normal(size=n), rng.normal(scale=10, size=n))
    tau_t = rng.normal(scale=10, size=n) if with_torque_sensor else None
    expected = _joint_reference(c, svf, *args, tau_t)
    tau = c.torques(*args, tau_t=tau_t).copy()
    got = (tau, c.tau_tid, c.phi_r, c.theta_a_hat, c.theta_b_hat, c.kf_hat, c.q_r)
    for name, value, ref in zip(("tau", "tau_tid", "phi_r", "theta_a", "theta_b", "kf", "q_r"),
                                got, expected):
        np.testing.assert_allclose(value, ref, rtol=1e-12, atol=1e-12, err_msg=name)
    # The adaptation really moved something (the comparison is not vacuous).
    assert not np.allclose(c.theta_b_hat, np.tile([0.25, 1.0, 0.5], (n, 1)))


def test_wrong_shapes_are_refused_before_a_kernel_could_read_past_an_array():
    # numba does not bounds-check: every public entry of a kernel checks shapes.
    from controller.admittance import AdmittanceLaw, AdmittanceParameters
    from controller.errors import VdcError
    from controller.model import nominal_arm_model
    from controller.gen3 import GEN3_HOME
    from controller.observer import MomentumObserver
    from controller.rigid_body import regressor_batch
    from controller.vdc import VdcChain

    arm = nominal_arm_model()
    chain = VdcChain.from_arm(arm)
    z6, z7 = np.zeros(6), np.zeros(7)
    with pytest.raises(VdcError):
        chain.kinematics(np.zeros(6))
    chain.kinematics(GEN3_HOME)
    with pytest.raises(VdcError):
        chain.forward(z7, z7, np.zeros(8), z7)
    chain.forward(z7, z7, z7, z7)
    theta = np.stack([link.theta() for link in arm.links])
    with pytest.raises(VdcError):
        chain.backward(theta[:6], arm.obj.theta(), np.zeros((7, 6)), z6, z6, z6)
    with pytest.raises(VdcError):
        chain.backward(theta, arm.obj.theta(), np.zeros((7, 6)), z6, z6, np.zeros(3))
    chain.backward(theta, arm.obj.theta(), np.zeros((7, 6)), z6, z6, z6)
    with pytest.raises(VdcError):
        chain.power_flows(np.zeros(3))
    with pytest.raises(VdcError):
        regressor_batch(np.zeros((2, 6)), np.zeros((3, 6)), np.zeros((2, 3)), np.zeros((2, 3)))
    law = AdmittanceLaw(AdmittanceParameters(M_d=[1, 1, 1], D_d=[1, 1, 1], K_d=[0, 0, 0]))
    with pytest.raises(VdcError):
        law.required_velocity(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), z6, z6,
                              np.zeros(3))
    obs = MomentumObserver(arm)
    obs.reset(GEN3_HOME, z7)
    with pytest.raises(VdcError):
        obs.update(GEN3_HOME, z7, np.zeros(6))
    joints = FlexibleJointController(
        k_vq=np.ones(2), k_vphi=np.ones(2), k_pphi=np.ones(2), theta_a0=np.zeros((2, 2)),
        theta_a_bounds=ParameterBounds(np.zeros((2, 2)), np.ones((2, 2))), rho_a=np.ones((2, 2)),
        theta_b0=np.full((2, 3), 0.5), theta_b_bounds=ParameterBounds(np.zeros((2, 3)),
                                                                       np.ones((2, 3))),
        rho_b=np.ones((2, 3)), kf0=np.ones(2), kf_bounds=ParameterBounds(np.full(2, 0.5),
                                                                          np.full(2, 2.0)),
        rho_kf=np.ones(2),
    )
    z2 = np.zeros(2)
    with pytest.raises(VdcError):
        joints.torques(z2, z2, z2, z2, z2, z2, z2, tau_t=np.zeros(1))
    with pytest.raises(VdcError):
        joints.torques(z2, z2, z2, z2, np.zeros(3), z2, z2)
    assert np.all(np.isfinite(joints.torques(z2, z2, z2, z2, z2, z2, z2, tau_t=z2)))
