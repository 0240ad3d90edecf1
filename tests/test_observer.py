"""The generalized-momentum observer (eqs. 11-17) against pinocchio and the plant."""

import numpy as np
import pinocchio as pin
import pytest

from controller.errors import VdcError
from controller.model import nominal_arm_model
from controller.gen3 import GEN3_HOME
from controller.observer import JointFriction, MomentumObserver, ObserverParameters

WRENCH = np.array([12.0, -7.0, 15.0, 1.5, -0.8, 0.6])


def _tool_jacobian(arm, data, q):
    return pin.computeFrameJacobian(arm.model, data, q, arm.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)


@pytest.mark.parametrize("cutoff", [None, 3.0])
def test_static_arm_with_perfect_model_estimates_the_applied_wrench_exactly(cutoff):
    # Eq. 9 at rest: tau_t + J^T F_e = G, so the sensors read tau_t = G - J^T F_e.
    arm = nominal_arm_model()
    data = arm.model.createData()
    q = GEN3_HOME + np.random.default_rng(0).uniform(-0.3, 0.3, 7)
    jac = _tool_jacobian(arm, data, q)
    tau_t = pin.computeGeneralizedGravity(arm.model, data, q) - jac.T @ WRENCH
    obs = MomentumObserver(arm, ObserverParameters(gain=100.0, torque_cutoff_hz=cutoff))
    obs.reset(q, np.zeros(7))
    for _ in range(3000):
        obs.update(q, np.zeros(7), tau_t)
    np.testing.assert_allclose(obs.estimate, WRENCH, rtol=1e-6, atol=1e-6 * np.abs(WRENCH).max())
    np.testing.assert_allclose(obs.wrench(q), obs.estimate, rtol=1e-12)


def _simulate_moving_arm(arm, wrench, n_ticks, dt=1e-3, substeps=8):
    key = (tuple(np.asarray(wrench, dtype=float)), n_ticks, dt, substeps)
    if key not in _SIMULATIONS:
        _SIMULATIONS[key] = _run_moving_arm(arm, wrench, n_ticks, dt, substeps)
    return _SIMULATIONS[key]


_SIMULATIONS: dict = {}


def _run_moving_arm(arm, wrench, n_ticks, dt, substeps):
    """Pinocchio forward dynamics (aba, RK4) of the arm tracking joint sines.

    The link-side torque is a PD on a sine trajectory plus gravity; the
    external wrench enters through J^T and friction opposes the motion
    (eq. 9).  Returns samples (q, dq, tau_t, J^T F_e) at the tick instants.
    """
    model, data = arm.model, arm.model.createData()
    # Smooth Coulomb sign so that RK4 resolves it within a sub-step.
    friction = JointFriction(np.full(7, 2.0), np.full(7, 0.8), 0.2)
    rng = np.random.default_rng(1)
    amp, freq = rng.uniform(0.1, 0.2, 7), rng.uniform(0.3, 0.8, 7)
    # PD gains scaled by the joint inertia: ~15 rad/s, well damped, so that
    # RK4 at 0.25 ms stays accurate on the light wrist joints.
    inertia = np.diag(pin.crba(model, data, GEN3_HOME)).copy()
    kp, kd = 225.0 * inertia, 30.0 * inertia

    def tau_t(t, q, dq):
        q_d = GEN3_HOME + amp * np.sin(2 * np.pi * freq * t)
        dq_d = amp * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t)
        return pin.computeGeneralizedGravity(model, data, q) + kp * (q_d - q) + kd * (dq_d - dq)

    def tau_ext(q):
        return _tool_jacobian(arm, data, q).T @ wrench

    def accel(t, q, dq):
        tau = tau_t(t, q, dq) + tau_ext(q) - friction.torque(dq)
        return pin.aba(model, data, q, dq, tau)

    q, dq, t = GEN3_HOME.copy(), np.zeros(7), 0.0
    h = dt / substeps
    out = []
    for _ in range(n_ticks + 1):
        out.append((q.copy(), dq.copy(), tau_t(t, q, dq).copy(), tau_ext(q).copy()))
        for _ in range(substeps):
            k1q, k1v = dq, accel(t, q, dq)
            k2q, k2v = dq + 0.5 * h * k1v, accel(t + 0.5 * h, q + 0.5 * h * k1q, dq + 0.5 * h * k1v)
            k3q, k3v = dq + 0.5 * h * k2v, accel(t + 0.5 * h, q + 0.5 * h * k2q, dq + 0.5 * h * k2v)
            k4q, k4v = dq + h * k3v, accel(t + h, q + h * k3q, dq + h * k3v)
            q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            dq = dq + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            t += h
    return out, friction


@pytest.mark.parametrize("cutoff", [None, 3.0])
def test_moving_arm_with_perfect_model_follows_eq_15(cutoff):
    # Independent reference: pinocchio's forward dynamics with the wrench
    # applied through J^T.  Whatever the motion, the residual is J^T F_e seen
    # through eq. 15 (a first-order lag K_I / (s + K_I), discretely
    # r_k = r_{k-1} + K_I T (mean tau_ext - r_{k-1})), and through the same
    # Butterworth filter when one is set (it filters every balance term).
    from controller.filters import ButterworthLowPass, LowPassParameters

    arm = nominal_arm_model()
    samples, friction = _simulate_moving_arm(arm, WRENCH, 1200)
    gain, dt = 200.0, 1e-3
    obs = MomentumObserver(arm, ObserverParameters(gain=gain, torque_cutoff_hz=cutoff), friction)
    q0, dq0, tau0, ext0 = samples[0]
    obs.reset(q0, dq0, tau0)
    lp = None if cutoff is None else ButterworthLowPass(LowPassParameters(cutoff), 7)
    if lp is not None:
        lp.reset(0.0)
    ref, ext_prev = np.zeros(7), ext0
    errors, speeds, peak = [], [], 0.0
    for k, (q, dq, tau, ext) in enumerate(samples[1:], start=1):
        r = obs.update(q, dq, tau)
        ref = ref + gain * dt * (0.5 * (ext_prev + ext) - ref)
        ext_prev = ext
        expected = ref if lp is None else lp.update(ref)
        if k > 50:  # past the start-up jerk, whose trapezoid error decays at K_I
            errors.append(r - expected)
        speeds.append(np.abs(dq).max())
        peak = max(peak, np.abs(expected).max())
    assert max(speeds) > 0.3  # the arm really moves
    # Exact up to the O(T^2) error of the trapezoidal rule.
    assert np.abs(errors).max() < 1e-3 * peak


def _gravity(arm, samples):
    data = arm.model.createData()
    return [pin.computeGeneralizedGravity(arm.model, data, s[0]).copy() for s in samples]


def test_moving_arm_without_contact_has_near_zero_residual():
    arm = nominal_arm_model()
    samples, friction = _simulate_moving_arm(arm, np.zeros(6), 800)
    obs = MomentumObserver(arm, ObserverParameters(torque_cutoff_hz=None), friction)
    obs.reset(*samples[0][:3])
    residuals = np.array([obs.update(q, dq, tau) for q, dq, tau, _ in samples[1:]])
    inertial = np.array([tau - g for (q, _, tau, _), g in zip(samples, _gravity(arm, samples))])
    # Past the start-up jerk the residual is a tiny fraction of the torque
    # that accelerates the arm.
    assert np.abs(residuals[50:]).max() < 1e-3 * np.abs(inertial).max()


def test_filtering_only_the_measured_torque_would_break_the_balance():
    # Why the filter sits on the residual: run the same motion through an
    # observer fed with a 3 Hz filtered tau_t and show a large phantom torque.
    from controller.filters import ButterworthLowPass, LowPassParameters

    arm = nominal_arm_model()
    samples, friction = _simulate_moving_arm(arm, np.zeros(6), 800)
    obs = MomentumObserver(arm, ObserverParameters(torque_cutoff_hz=None), friction)
    lp = ButterworthLowPass(LowPassParameters(3.0), 7)
    lp.reset(samples[0][2])
    obs.reset(*samples[0][:3])
    residuals = np.array([obs.update(q, dq, lp.update(tau)) for q, dq, tau, _ in samples[1:]])
    inertial = np.array([tau - g for (q, _, tau, _), g in zip(samples, _gravity(arm, samples))])
    assert np.abs(residuals[50:]).max() > 0.1 * np.abs(inertial).max()


def test_residual_follows_a_first_order_lag_with_bandwidth_k_i():
    # Eq. 15: dr/dt = K_I (J^T F_e - r); with K_I T small the step response is
    # 1 - exp(-K_I t).
    arm = nominal_arm_model()
    data = arm.model.createData()
    q = GEN3_HOME.copy()
    jac = _tool_jacobian(arm, data, q)
    tau_t = pin.computeGeneralizedGravity(arm.model, data, q) - jac.T @ WRENCH
    obs = MomentumObserver(arm, ObserverParameters(gain=50.0, torque_cutoff_hz=None))
    obs.reset(q, np.zeros(7), tau_t + jac.T @ WRENCH)  # contact starts after reset
    for _ in range(20):  # 20 ms = one time constant
        obs.update(q, np.zeros(7), tau_t)
    # The contact torque jumps between ticks 0 and 1: the trapezoid credits
    # half of it to the first step.
    a = 50.0 * 1e-3
    expected = 1.0 - (1.0 - a) ** 19 * (1.0 - 0.5 * a)
    np.testing.assert_allclose(obs.estimate, expected * WRENCH, rtol=1e-9)
    assert abs(expected - (1.0 - np.exp(-1.0))) < 0.02


@pytest.mark.parametrize(
    "kwargs",
    [
        {"gain": 1000.0},  # K_I T = 1
        {"gain": 2500.0},
        {"gain": float("nan")},
        {"gain": -10.0},
        {"gain": 0.0},
        {"dt": -1e-3},
        {"dt": float("inf")},
        {"torque_cutoff_hz": 0.0},
        {"torque_cutoff_hz": 600.0},
        {"torque_cutoff_hz": float("nan")},
        {"max_damping": -1.0},
    ],
)
def test_bad_observer_parameters_are_refused(kwargs):
    with pytest.raises(VdcError):
        ObserverParameters(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"viscous": -np.ones(7), "coulomb": np.ones(7)},
        {"viscous": np.ones(7), "coulomb": np.full(7, np.nan)},
        {"viscous": np.ones(6), "coulomb": np.ones(7)},
        {"viscous": np.ones(7), "coulomb": np.ones(7), "smoothing_velocity": 0.0},
    ],
)
def test_bad_friction_parameters_are_refused(kwargs):
    with pytest.raises(VdcError):
        JointFriction(**kwargs)


def test_friction_model_is_viscous_plus_smoothed_coulomb():
    fr = JointFriction(np.full(7, 3.0), np.full(7, 1.0), 0.01)
    dq = np.array([-1.0, -0.1, 0.0, 0.001, 0.1, 1.0, 2.0])
    np.testing.assert_allclose(fr.torque(dq), 3.0 * dq + np.tanh(dq / 0.01))
    np.testing.assert_allclose(fr.torque(np.array([1.0] * 7)), 4.0, rtol=1e-12)


def test_update_before_reset_is_refused():
    obs = MomentumObserver(nominal_arm_model())
    with pytest.raises(VdcError, match="reset"):
        obs.update(GEN3_HOME, np.zeros(7), np.zeros(7))


def test_wrench_near_a_singularity_stays_bounded():
    # Stretched arm (all joints zero is straight up): J J^T is singular.
    arm = nominal_arm_model()
    obs = MomentumObserver(arm, ObserverParameters(torque_cutoff_hz=None))
    f = obs.wrench(np.zeros(7), np.ones(7))
    assert np.all(np.isfinite(f)) and np.abs(f).max() < np.sqrt(7) / (2 * 0.03) * 1.01


# --------------------------------------------------------------------------
# On the simulated Gen3 (MuJoCo, flexible joints): model error and torque
# noise on, the observer running on the identified model of
# assets/observer_model.json (never the plant's true parameters).


def _plant_and_model():
    # The ideal plant (exact encoders, eq. 8 friction) and its own identified
    # model: the observer's accuracy as an algorithm. The realistic plant's
    # figures are in the README ("Six-axis interaction"); the drive-velocity
    # alignment is tested on it below.
    from app.observer_model import IDEAL_MODEL_PATH, load_observer_model
    from app.plant import Gen3Plant, load_ideal_plant_parameters

    params = load_ideal_plant_parameters()
    assert params.model_error.enabled and params.torque_sensors.noise > 0
    return params, Gen3Plant, load_observer_model(IDEAL_MODEL_PATH, recipe="identified")


def test_held_arm_under_a_constant_wrench_converges_within_2_percent_in_1_s():
    from app.identification import JointTracker

    params, Gen3Plant, (arm, friction) = _plant_and_model()
    plant = Gen3Plant(params, GEN3_HOME)
    hold = JointTracker()  # motor-side PD + gravity feedforward at the pose
    wrench = np.array([15.0, -10.0, 12.0, 2.0, 1.0, -1.0])
    meas = plant.reset(GEN3_HOME)
    obs = MomentumObserver(arm, ObserverParameters(gain=100.0), friction)
    obs.reset(meas.q, meas.dq)
    zero = np.zeros(7)
    estimates, truth = [], []
    for _ in range(1200):
        meas = plant.step(hold.torque(GEN3_HOME, zero, zero, meas.phi, meas.dphi), wrench)
        obs.update(meas.q, meas.dq, meas.tau_t)
        estimates.append(obs.estimate)
        truth.append(meas.f_ext_true)
    np.testing.assert_allclose(truth[-1], wrench)
    # From 1 s on (mean over 1.0-1.2 s, the sensor noise averaged out): the
    # force and the moment each within 2 % of their magnitude.
    error = np.mean(estimates[1000:], axis=0) - wrench
    assert np.linalg.norm(error[:3]) < 0.02 * np.linalg.norm(wrench[:3])
    assert np.linalg.norm(error[3:]) < 0.02 * np.linalg.norm(wrench[3:])
    # ... and no single sample off by more than 5 %.
    worst = np.abs(np.array(estimates[1000:]) - wrench).max(axis=0)
    assert np.all(worst[:3] < 0.05 * np.linalg.norm(wrench[:3]))
    assert np.all(worst[3:] < 0.05 * np.linalg.norm(wrench[3:]))


def test_moving_arm_without_contact_estimates_less_than_1_newton():
    from app.identification import ExcitationTrajectory, JointTracker

    params, Gen3Plant, (arm, friction) = _plant_and_model()
    # Other sines and noise than the identification run (seed 0) used.
    params = params.with_seed(11)
    trajectory = ExcitationTrajectory.random(6.0, seed=11)
    plant = Gen3Plant(params, trajectory.sample(0.0)[0])
    tracker = JointTracker()
    meas = plant.reset(trajectory.sample(0.0)[0])
    obs = MomentumObserver(arm, ObserverParameters(gain=100.0), friction)
    obs.reset(meas.q, meas.dq)
    forces, speed = [], 0.0
    for _ in range(6000):
        meas = plant.step(tracker.torque(*trajectory.sample(meas.t), meas.phi, meas.dphi))
        obs.update(meas.q, meas.dq, meas.tau_t)
        forces.append(obs.estimate[:3])
        speed = max(speed, np.abs(meas.dq).max())
        assert not meas.in_contact
    assert speed > 0.3  # [rad/s]: the arm really moves
    # Norm of the estimated force [N], every sample.
    assert np.linalg.norm(forces, axis=1).max() < 1.0



def _residual_on_drive_velocity(aligned: bool) -> float:
    """Largest |r| [N m] on an arm moving free (no external torque) when dq
    is what a drive reports: the one-tick difference of q, low-passed at
    200 Hz; tau_t is pinocchio's inverse dynamics at the true instants."""
    arm = nominal_arm_model()
    model, data = arm.model, arm.model.createData()
    dt, cutoff = 1e-3, 200.0
    drive = {"velocity_differenced": True, "velocity_cutoff_hz": cutoff} if aligned else {}
    obs = MomentumObserver(arm, ObserverParameters(gain=100.0, dt=dt, **drive))
    amp, omega = 0.1, 2 * np.pi * np.array([1.0, 1.3, 1.7, 2.1, 2.5, 2.9, 3.3])

    def state(t):
        return (GEN3_HOME + amp * np.sin(omega * t), amp * omega * np.cos(omega * t),
                -amp * omega**2 * np.sin(omega * t))

    alpha = 1.0 - np.exp(-2 * np.pi * cutoff * dt)
    q, dq, ddq = state(0.0)
    dq_drive = dq.copy()
    obs.reset(q, dq_drive, pin.rnea(model, data, q, dq, ddq))
    q_prev, worst = q, 0.0
    for k in range(1, 2000):
        q, dq, ddq = state(k * dt)
        dq_drive += alpha * ((q - q_prev) / dt - dq_drive)
        q_prev = q
        r = obs.update(q, dq_drive, pin.rnea(model, data, q, dq, ddq))
        if k > 200:
            worst = max(worst, float(np.abs(r).max()))
    return worst


def test_the_drive_matched_balance_sees_no_torque_on_a_free_arm_the_plain_one_does():
    aligned = _residual_on_drive_velocity(True)
    plain = _residual_on_drive_velocity(False)
    print(f"\nlargest |r| on a free arm: matched {aligned:.4f} N m, plain {plain:.4f} N m")
    # Measured: 0.021 against 0.118 N m. What is left is M(q) and C(q, dq)
    # taken at the current q with the late dq, which the filter cannot align.
    assert aligned < 0.25 * plain
