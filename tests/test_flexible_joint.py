"""The flexible-joint layer (eqs. 38-41).

The closed-loop test integrates its own two-mass joint (eq. 6, with eq. 8
friction) at 0.1 ms, independent of the MuJoCo plant.
"""

import numpy as np
import pytest

from controller.adaptation import ParameterBounds
from controller.errors import VdcError
from controller.flexible_joint import FlexibleJointController, smooth_sign

K_TRUE = 16000.0


def _controller(n=1, flexible=True, kf0=K_TRUE, **overrides):
    args = dict(
        k_vq=np.full(n, 5.0), k_vphi=np.full(n, 60.0), k_pphi=np.full(n, 1000.0),
        theta_a0=np.zeros((n, 2)), theta_a_bounds=ParameterBounds(np.zeros((n, 2)), np.full((n, 2), 10.0)),
        rho_a=np.full((n, 2), 200.0),
        theta_b0=np.tile([0.25, 0.0, 0.0], (n, 1)),
        theta_b_bounds=ParameterBounds(np.tile([0.1, 0.0, 0.0], (n, 1)), np.tile([0.6, 15.0, 5.0], (n, 1))),
        rho_b=np.tile([2.0, 200.0, 100.0], (n, 1)),
        kf0=np.full(n, kf0), kf_bounds=ParameterBounds(np.full(n, 0.5 * K_TRUE), np.full(n, 1.5 * K_TRUE)),
        rho_kf=np.full(n, 3e8), dt=1e-3, flexible=flexible, kf_position_weight=5.0,
    )
    args.update(overrides)
    return FlexibleJointController(**args)


def test_smooth_sign_is_odd_bounded_and_a_sign_away_from_zero():
    v = np.linspace(-1.0, 1.0, 2001)
    s = smooth_sign(v, 0.01)
    np.testing.assert_allclose(s, -s[::-1])
    assert np.all(np.abs(s) <= 1.0)
    far = np.abs(v) > 0.05
    np.testing.assert_allclose(s[far], np.sign(v[far]), atol=1e-4)
    assert np.all(np.abs(np.diff(s)) < 0.11)  # no jump at zero


def test_motor_torque_at_rest_is_eq_38_term_by_term():
    ctrl = _controller(n=2, theta_a0=np.array([[2.0, 1.0], [1.5, 0.5]]),
                       theta_b0=np.array([[0.3, 4.0, 1.2], [0.2, 3.0, 0.8]]))
    q, phi = np.array([0.1, -0.2]), np.array([0.1012, -0.1995])
    dq, dphi = np.array([0.01, -0.02]), np.array([0.03, 0.0])
    tau_link = np.array([20.0, -3.0])
    zero = np.zeros(2)
    ctrl.reset(q, tau_tid0=zero)
    for _ in range(3000):  # let the tau_tid differentiator settle (constant input)
        tau = ctrl.torques(q, dq, phi, dphi, zero, zero, tau_link, adapt=False).copy()
    th_a, th_b, kf = ctrl.theta_a_hat, ctrl.theta_b_hat, ctrl.kf_hat
    tau_tid = th_a[:, 0] * 0.0 + th_a[:, 1] * np.tanh(0.0) + tau_link + 5.0 * (0.0 - dq)
    phi_r = tau_tid / kf + q  # q_r = q: nothing was integrated
    expected = (tau_tid + th_b[:, 0] * 0.0 + th_b[:, 1] * 0.0 + th_b[:, 2] * np.tanh(0.0)
                + 60.0 * (0.0 - dphi) + 1000.0 * (phi_r - phi))
    np.testing.assert_allclose(ctrl.tau_tid, tau_tid, atol=1e-12)
    np.testing.assert_allclose(ctrl.phi_r, phi_r, atol=1e-12)
    np.testing.assert_allclose(tau, expected, atol=1e-9)


def test_rigid_mode_commands_the_motor_as_if_phi_were_q():
    ctrl = _controller(flexible=False, kf0=0.8 * K_TRUE)
    ctrl.reset(np.zeros(1))
    rng = np.random.default_rng(0)
    for _ in range(200):
        dq_r, ddq_r = rng.normal(size=1), rng.normal(size=1)
        ctrl.torques(np.zeros(1), rng.normal(size=1), np.zeros(1), rng.normal(size=1), dq_r, ddq_r,
                     rng.normal(size=1))
        np.testing.assert_allclose(ctrl.dphi_r, dq_r)
        np.testing.assert_allclose(ctrl.ddphi_r, ddq_r)
    np.testing.assert_allclose(ctrl.kf_hat, 0.8 * K_TRUE)


def _two_mass_step(q, dq, phi, dphi, tau, load, j_link, i_m, h=1e-4, sub=10):
    """One 1 ms control period of the two-mass joint (eq. 6, eq. 8 friction), ``sub`` Euler steps."""
    fvq, fcq, fvm, fcm = 2.5, 1.0, 5.0, 1.5
    for _ in range(sub):
        tau_t = K_TRUE * (phi - q)
        ddq = (tau_t - load - fvq * dq - fcq * np.tanh(dq / 1e-3)) / j_link
        ddphi = (tau - tau_t - fvm * dphi - fcm * np.tanh(dphi / 1e-3)) / i_m
        dq += h * ddq
        dphi += h * ddphi
        q += h * dq
        phi += h * dphi
    return q, dq, phi, dphi


def _simulate_joint(ctrl, seconds, j_link=0.5, i_m=0.3, load=20.0, amplitude=0.2,
                    sensor_bias=None, sensor_noise=0.0, kf_trace=None):
    """A flexible joint with a constant load, tracking a sine in joint space.

    With ``sensor_bias`` [N m] the controller reads a torque sensor: the
    spring torque plus that bias plus white noise of std ``sensor_noise``
    (seeded); ``kf_trace`` (a list) collects ``kf_hat / K_TRUE`` every tick.
    """
    rng = np.random.default_rng(0)
    q = 0.0
    phi = load / K_TRUE  # springs pre-loaded, at rest
    dq = dphi = 0.0
    ctrl.reset(np.array([q]), tau_tid0=np.array([load]))
    w = 2 * np.pi / 5.0
    errors = []
    for k in range(int(seconds / 1e-3)):
        t = k * 1e-3
        q_d, dq_d, ddq_d = amplitude * np.sin(w * t), amplitude * w * np.cos(w * t), -amplitude * w * w * np.sin(w * t)
        dq_r = dq_d + 10.0 * (q_d - q)  # a position loop in the required velocity, as (19) does
        tau_link = np.array([j_link * ddq_d + load])
        tau_t = None if sensor_bias is None else np.array(
            [K_TRUE * (phi - q) + sensor_bias + sensor_noise * rng.normal()])
        tau = ctrl.torques(np.array([q]), np.array([dq]), np.array([phi]), np.array([dphi]),
                           np.array([dq_r]), np.array([ddq_d]), tau_link, tau_t=tau_t)[0]
        q, dq, phi, dphi = _two_mass_step(q, dq, phi, dphi, tau, load, j_link, i_m)
        errors.append(q - q_d)
        if kf_trace is not None:
            kf_trace.append(ctrl.kf_hat[0] / K_TRUE)
    return np.array(errors)


def test_two_mass_joint_tracks_and_kf_hat_moves_toward_the_true_stiffness():
    ctrl = _controller(kf0=0.8 * K_TRUE)
    err = _simulate_joint(ctrl, 10.0)
    assert np.sqrt(np.mean(err[5000:] ** 2)) < 2e-3  # rad
    assert abs(ctrl.kf_hat[0] - K_TRUE) < 0.5 * 0.2 * K_TRUE
    assert ctrl.within_bounds()
    assert ctrl.theta_b_bounds.contains(ctrl.theta_b_hat)


def test_kf_hat_with_the_papers_law_alone_does_not_converge_under_a_constant_load():
    # lambda = 0 is eq. (40): driven only by changes of the deflection error.
    ctrl = _controller(kf0=0.8 * K_TRUE, kf_position_weight=0.0)
    _simulate_joint(ctrl, 5.0, amplitude=0.0)
    assert abs(ctrl.kf_hat[0] - 0.8 * K_TRUE) < 0.02 * K_TRUE


#: The stiffness adaptation of the default gains (``AdaptationRates``): the
#: deflection term behind a dead zone sized for a 0.2 N m sensor bias, no eq. 40 term.
DEAD_ZONE_LAW = dict(kf_velocity_weight=0.0, kf_dead_zone=np.array([0.4]), kf_position_weight=20.0)
#: The law before it: eq. 40's velocity term plus the deflection term, no dead zone.
EQ40_LAW = dict(kf_velocity_weight=1.0, kf_dead_zone=np.array([0.0]), kf_position_weight=5.0)


def test_kf_hat_behind_its_dead_zone_converges_from_minus_20_percent_with_a_biased_noisy_sensor():
    trace = []
    _simulate_joint(_controller(kf0=0.8 * K_TRUE, **DEAD_ZONE_LAW), 20.0, sensor_bias=0.2,
                    sensor_noise=0.05, kf_trace=trace)
    trace = np.array(trace)
    # The bound of controller.stiffness_adaptation: within 2 D / |tau| = 4 % of k_f
    # under the 20 N m load; here 0.99 after 20 s.
    assert abs(trace[-1] - 1.0) < 0.015
    # Every step was toward the truth: no step down, and never past it.
    assert np.all(np.diff(trace) >= -1e-12)
    assert trace.max() <= 1.0 + 1e-3


def test_kf_hat_at_the_truth_holds_still_under_motion_a_light_load_and_a_biased_sensor():
    # A 0.5 rad sine under a 5 N m load, the sensor 0.2 N m low: eq. 40's term
    # (the lag of the measured torque behind tau_tid) and the undead-zoned
    # deflection term (the bias) walk the estimate off the truth; behind the
    # dead zone it does not move.
    kw = dict(load=5.0, amplitude=0.5, sensor_bias=-0.2, sensor_noise=0.05)
    eq40, dead_zone = [], []
    _simulate_joint(_controller(**EQ40_LAW), 20.0, kf_trace=eq40, **kw)
    _simulate_joint(_controller(**DEAD_ZONE_LAW), 20.0, kf_trace=dead_zone, **kw)
    assert np.max(np.abs(np.array(eq40) - 1.0)) > 0.01
    assert np.max(np.abs(np.array(dead_zone) - 1.0)) < 1e-9


@pytest.mark.parametrize(
    "field, value",
    [("k_vq", np.array([-1.0])), ("k_vphi", np.array([np.nan])), ("k_pphi", np.zeros(3)),
     ("kf0", np.array([0.0])), ("rho_b", -np.ones((1, 3))), ("dt", 0.0),
     ("sign_velocity_scale", 0.0), ("q_r_limit", -1.0), ("kf_position_weight", np.inf),
     ("kf_velocity_weight", -1.0), ("kf_dead_zone", np.array([-0.1])), ("kf_filter_hz", 600.0)],
)
def test_bad_joint_settings_are_refused(field, value):
    with pytest.raises(VdcError, match=field):
        _controller(**{field: value})


def test_leakage_pulls_an_idle_estimate_toward_its_reference_at_rate_sigma():
    # No velocity error (everything at rest): only the sigma-modification acts,
    # so theta - ref decays as exp(-sigma t) (up to the Euler step).
    sigma, ref, start = 0.5, 0.4, 2.0
    ctrl = _controller(theta_a0=np.full((1, 2), start), theta_a_ref=np.full((1, 2), ref),
                       leakage_a=np.full((1, 2), sigma))
    zero = np.zeros(1)
    ctrl.reset(zero, tau_tid0=zero)
    for _ in range(2000):
        ctrl.torques(zero, zero, zero, zero, zero, zero, zero)
    expected = ref + (start - ref) * np.exp(-sigma * 2.0)
    np.testing.assert_allclose(ctrl.theta_a_hat, expected, rtol=1e-3)


def test_friction_adaptation_with_leakage_still_learns_the_friction_in_free_motion():
    # The two-mass joint has link Coulomb 1.0 and motor Coulomb 1.5 N m; the
    # estimates start at 0 and kf_hat 20 % low.
    frozen = _controller(kf0=0.8 * K_TRUE, rho_a=np.zeros((1, 2)), rho_b=np.zeros((1, 3)))
    err_frozen = _simulate_joint(frozen, 20.0)
    ctrl = _controller(kf0=0.8 * K_TRUE, leakage_a=np.full((1, 2), 0.2))
    err = _simulate_joint(ctrl, 20.0)
    rms = lambda e: np.sqrt(np.mean(e[15000:] ** 2))  # noqa: E731
    assert rms(err) < 0.5 * rms(err_frozen)
    coulomb_total = ctrl.theta_a_hat[0, 1] + ctrl.theta_b_hat[0, 2]
    assert coulomb_total == pytest.approx(2.5, rel=0.3)
    assert abs(ctrl.kf_hat[0] - K_TRUE) < 0.03 * K_TRUE
    lo, hi = ctrl.theta_a_bounds.lower, ctrl.theta_a_bounds.upper
    assert np.all(ctrl.theta_a_hat[0, 1] > lo[0, 1] + 0.05 * (hi - lo)[0, 1])
    assert np.all(ctrl.theta_a_hat[0, 1] < hi[0, 1] - 0.05 * (hi - lo)[0, 1])


def test_paused_friction_adaptation_keeps_the_friction_but_still_adapts_kf():
    ctrl = _controller(kf0=0.8 * K_TRUE)
    q = np.zeros(1)
    ctrl.reset(q, tau_tid0=np.array([20.0]))
    args = (q, np.array([0.1]), np.array([1e-3]), np.array([0.3]), np.array([0.5]),
            np.array([1.0]), np.array([20.0]))
    a0, b0, k0 = ctrl.theta_a_hat.copy(), ctrl.theta_b_hat.copy(), ctrl.kf_hat.copy()
    ctrl.torques(*args, adapt_friction=False)
    np.testing.assert_array_equal(ctrl.theta_a_hat, a0)
    np.testing.assert_array_equal(ctrl.theta_b_hat, b0)
    assert ctrl.kf_hat[0] != k0[0]
    ctrl.torques(*args)
    assert not np.array_equal(ctrl.theta_a_hat, a0)


def _jitter_at_rest(ctrl, seconds=10.0, std=3e-4, seed=0):
    """The link held still (dq = 0) under a required velocity that only jitters
    around zero (std [rad/s], seeded); returns the link friction estimates."""
    rng = np.random.default_rng(seed)
    zero = np.zeros(1)
    ctrl.reset(zero, tau_tid0=zero)
    for dq_r in rng.normal(0.0, std, int(seconds / ctrl.dt)):
        ctrl.torques(zero, zero, zero, zero, np.array([dq_r]), zero, zero)
    return ctrl.theta_a_hat.copy()


def test_a_required_velocity_jittering_at_rest_winds_the_link_coulomb_estimate_up_one_sign_only():
    # sgn(dq_r) (dq_r - dq) holds tanh(dq_r / v_s) dq_r >= 0 whatever dq_r's sign.
    theta = _jitter_at_rest(_controller(leakage_a=np.full((1, 2), 0.2)))
    assert theta[0, 1] > 0.005


def test_below_the_coulomb_adaptation_speed_the_link_coulomb_estimate_does_not_move():
    free = _jitter_at_rest(_controller(leakage_a=np.full((1, 2), 0.2)))
    gated = _jitter_at_rest(_controller(leakage_a=np.full((1, 2), 0.2),
                                        coulomb_adaptation_speed=2e-3))
    assert gated[0, 1] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(gated[0, 0], free[0, 0], rtol=1e-9)  # the viscous column as before


def test_the_coulomb_adaptation_speed_still_learns_the_friction_in_free_motion():
    ctrl = _controller(kf0=0.8 * K_TRUE, leakage_a=np.full((1, 2), 0.2),
                       coulomb_adaptation_speed=2e-3)
    _simulate_joint(ctrl, 20.0)
    assert ctrl.theta_a_hat[0, 1] + ctrl.theta_b_hat[0, 2] == pytest.approx(2.5, rel=0.3)


@pytest.mark.parametrize("field, value", [
    ("leakage_a", -np.ones((1, 2))), ("leakage_b", np.full((1, 3), np.nan)),
    ("dead_zone_q", np.array([-1e-3])), ("friction_regressor", "estimated"),
    ("coulomb_adaptation_speed", -1e-3), ("coulomb_adaptation_speed", np.nan)])
def test_bad_robust_adaptation_settings_are_refused(field, value):
    with pytest.raises(VdcError, match=field):
        _controller(**{field: value})


def _random_use(ctrl, seconds, seed=0, kf_trace=None):
    """The two-mass joint under random use, read through realistic sensors.

    Every 0.5-3 s (seeded) a new link target (within +-0.6 rad, reached
    through a 1 s first-order filter, or the joint rests where it is) and a
    new external load (+-30 N m, often near zero); the torque sensor reads the
    spring plus a fixed bias in +-0.2 N m, a 0.02 N m Gauss-Markov drift
    (100 s) and 0.05 N m white noise; the encoders are quantised to the
    plant's steps. ``kf_trace`` collects ``kf_hat / K_TRUE`` every tick.
    """
    rng = np.random.default_rng(seed)
    dt = 1e-3
    link_step, motor_step = 2 * np.pi / 2**20, 2 * np.pi / (2**14 * 100)
    j_link, i_m = 0.5, 0.3
    bias, drift = rng.uniform(-0.2, 0.2), 0.0
    decay = np.exp(-dt / 100.0)
    q = dq = dphi = 0.0
    load = 0.0
    phi = 0.0
    target = q_d = 0.0
    ctrl.reset(np.array([q]), tau_tid0=np.array([0.0]))
    next_event = 0.0
    for k in range(int(seconds / dt)):
        t = k * dt
        if t >= next_event:
            next_event = t + rng.uniform(0.5, 3.0)
            target = q if rng.random() < 0.3 else rng.uniform(-0.6, 0.6)
            load = rng.choice([0.0, 1.0, rng.uniform(-30.0, 30.0)])
        dq_d = (target - q_d) / 1.0
        q_d += dt * dq_d
        dq_r = dq_d + 10.0 * (q_d - q)
        drift = decay * drift + 0.02 * np.sqrt(1.0 - decay**2) * rng.standard_normal()
        q_m = np.round(q / link_step) * link_step
        phi_m = np.round(phi / motor_step) * motor_step
        tau_t = np.array([K_TRUE * (phi - q) + bias + drift + 0.05 * rng.standard_normal()])
        tau = ctrl.torques(np.array([q_m]), np.array([dq]), np.array([phi_m]), np.array([dphi]),
                           np.array([dq_r]), np.zeros(1), np.array([load]), tau_t=tau_t)[0]
        q, dq, phi, dphi = _two_mass_step(q, dq, phi, dphi, tau, load, j_link, i_m)
        if kf_trace is not None:
            kf_trace.append(ctrl.kf_hat[0] / K_TRUE)


def test_kf_hat_under_random_use_only_moves_toward_the_truth_and_stays_within_15_percent():
    # The nominal k_f is 10 % below the true one (the plant's seeded error is
    # up to +-10 %); the bounds are +-50 % of the nominal.
    nominal = K_TRUE / 1.1
    bounds = ParameterBounds(np.full(1, 0.5 * nominal), np.full(1, 1.5 * nominal))
    dead_zone, eq40 = [], []
    _random_use(_controller(kf0=nominal, kf_bounds=bounds, **DEAD_ZONE_LAW), 40.0,
                kf_trace=dead_zone)
    _random_use(_controller(kf0=nominal, kf_bounds=bounds, **EQ40_LAW), 40.0, kf_trace=eq40)
    dead_zone, eq40 = np.abs(np.array(dead_zone) - 1.0), np.abs(np.array(eq40) - 1.0)
    start = abs(1 / 1.1 - 1.0)
    print(f"\nworst |kf_hat / k_f - 1|: dead zone {dead_zone.max():.4f} (end {dead_zone[-1]:.4f}), "
          f"eq. 40 {eq40.max():.4f} (end {eq40[-1]:.4f}); start {start:.4f}")
    assert dead_zone.max() <= 0.15
    assert np.all(np.diff(dead_zone) <= 1e-12)  # no step away from the truth
    assert dead_zone[-1] < 0.5 * start  # where the loads excited it, it converged
    assert eq40.max() > start + 0.01  # the same use walks the law before away from it
