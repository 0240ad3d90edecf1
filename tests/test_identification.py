"""Least-squares identification of friction, inertial parameters and admittance."""

import numpy as np
import pinocchio as pin
import pytest
from scipy import integrate, signal

from controller.errors import VdcError
from controller.identification import (
    identify_admittance,
    identify_admittance_tracking,
    identify_dynamics,
    identify_friction,
    model_with_parameters,
    nominal_parameters,
)
from controller.model import InertialPerturbation, build_arm_model, nominal_arm_model
from controller.gen3 import GEN3_HOME, LINK_NAMES, rigid_gen3_urdf
from controller.observer import JointFriction

VISCOUS = np.array([8.0, 7.5, 6.0, 5.5, 2.5, 2.0, 1.5])
COULOMB = np.array([1.2, 1.0, 0.9, 1.1, 0.5, 0.4, 0.6])


def _joint_sines(n_samples, dt, rng, amplitude=0.3):
    """Sum-of-sines joint trajectory around home: q, dq, ddq (analytic)."""
    t = np.arange(n_samples) * dt
    w = rng.uniform(0.3, 1.5, (3, 7))
    phase = rng.uniform(0, 2 * np.pi, (3, 7))
    arg = w[:, None, :] * t[None, :, None] + phase[:, None, :]
    a = amplitude / 3
    q = GEN3_HOME + a * np.sin(arg).sum(0)
    dq = a * (w[:, None, :] * np.cos(arg)).sum(0)
    ddq = -a * (w[:, None, :] ** 2 * np.sin(arg)).sum(0)
    return q, dq, ddq


def test_friction_identification_recovers_known_viscous_and_coulomb_values():
    rng = np.random.default_rng(0)
    q, dq, ddq = _joint_sines(20000, 1e-3 * 2, rng)
    arm = nominal_arm_model()
    data = arm.model.createData()
    rigid = np.array([pin.rnea(arm.model, data, *s) for s in zip(q, dq, ddq)])
    # Synthetic measurement: exact sign(dq) Coulomb friction + sensor noise.
    tau = rigid + VISCOUS * dq + COULOMB * np.sign(dq) + 0.05 * rng.standard_normal(q.shape)
    # A near-exact sign: the fit must use the friction shape of the data.
    fit = identify_friction(q, dq, tau, rigid, smoothing_velocity=1e-6)
    np.testing.assert_allclose(fit.viscous, VISCOUS, rtol=0.02)
    np.testing.assert_allclose(fit.coulomb, COULOMB, rtol=0.03)


def test_joint_fit_recovers_friction_and_the_true_gravity_of_a_perturbed_arm():
    # Truth: the Gen3 with +-5 % mass and 3 mm centre-of-mass errors (the
    # plant's kind of model error), seen through pinocchio's RNEA.
    rng = np.random.default_rng(1)
    perturbations = {
        name: InertialPerturbation(1 + rng.uniform(-0.05, 0.05), tuple(rng.uniform(-3e-3, 3e-3, 3)))
        for name in LINK_NAMES
    }
    truth = build_arm_model(rigid_gen3_urdf(perturbations, keep_geometry=False))
    arm = nominal_arm_model()
    q, dq, ddq = _joint_sines(3000, 0.01, rng, amplitude=0.6)
    data = truth.model.createData()
    friction = JointFriction(VISCOUS, COULOMB, 0.01)
    tau = np.array([pin.rnea(truth.model, data, *s) for s in zip(q, dq, ddq)])
    tau += friction.torque(dq) + 0.05 * rng.standard_normal(q.shape)
    fit = identify_dynamics(arm, q, dq, ddq, tau, smoothing_velocity=0.01)
    np.testing.assert_allclose(fit.friction.viscous, VISCOUS, rtol=0.03)
    np.testing.assert_allclose(fit.friction.coulomb, COULOMB, rtol=0.05)
    assert np.all(fit.residual_rms < 0.06)
    identified = model_with_parameters(arm, fit.inertial)
    # Gravity at fresh poses: the identified model is >10x closer to truth.
    d_id, d_nom = identified.model.createData(), arm.model.createData()
    err_id, err_nom = [], []
    for _ in range(30):
        qq = GEN3_HOME + rng.uniform(-0.5, 0.5, 7)
        g = pin.computeGeneralizedGravity(truth.model, data, qq).copy()
        err_id.append(pin.computeGeneralizedGravity(identified.model, d_id, qq) - g)
        err_nom.append(pin.computeGeneralizedGravity(arm.model, d_nom, qq) - g)
    assert np.abs(err_id).max() < 0.1 * np.abs(err_nom).max()
    assert np.abs(err_id).max() < 0.02


def test_model_with_parameters_reproduces_the_regressor_prediction():
    arm = nominal_arm_model()
    rng = np.random.default_rng(2)
    pi = nominal_parameters(arm) * (1 + 0.03 * rng.standard_normal((7, 10)))
    pi[:, 0] = np.abs(pi[:, 0])
    new = model_with_parameters(arm, pi)
    q, dq, ddq = GEN3_HOME + 0.2, rng.standard_normal(7), rng.standard_normal(7)
    y = pin.computeJointTorqueRegressor(arm.model, arm.model.createData(), q, dq, ddq)
    tau = pin.rnea(new.model, new.model.createData(), q, dq, ddq)
    np.testing.assert_allclose(tau, y @ pi.reshape(-1), atol=1e-10)
    # The original model is untouched.
    np.testing.assert_allclose(nominal_parameters(arm), nominal_parameters(nominal_arm_model()))
    assert new.links[0].mass == pytest.approx(pi[0, 0])


def _simulate_admittance(m, d, k, dt, duration, rng):
    """Exact response of m x'' + d x' + k x = f to a smooth random force."""
    t = np.arange(0.0, duration, dt)
    freqs = rng.uniform(0.1, 2.0, 6)
    phases = rng.uniform(0, 2 * np.pi, 6)
    force = lambda tt: 20.0 * np.sum(np.sin(2 * np.pi * freqs * tt + phases)) / 6  # noqa: E731

    def rhs(tt, y):
        return [y[1], (force(tt) - d * y[1] - k * y[0]) / m]

    sol = integrate.solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12)
    x = sol.y[0]
    f = np.array([force(tt) for tt in t])
    return t, x, f


@pytest.mark.parametrize("m, d, k", [(25.0, 250.0, 0.0), (12.5, 125.0, 300.0), (0.15, 1.5, 2.0)])
def test_admittance_identification_recovers_m_d_k_from_noisy_derivatives(m, d, k):
    # Like a robot: the position is measured with encoder-level noise and the
    # velocity and acceleration come from finite differences of it.
    rng = np.random.default_rng(3)
    dt = 1e-3
    t, x, f = _simulate_admittance(m, d, k, dt, 20.0, rng)
    x_meas = x + 1e-5 * rng.standard_normal(x.shape)  # [m] or [rad]
    dx = np.gradient(x_meas, dt)
    ddx = np.gradient(dx, dt)  # noise std ~6e4 x the position noise
    f_meas = f + 0.1 * rng.standard_normal(f.shape)  # [N] or [N m]
    fit = identify_admittance(x_meas, dx, ddx, f_meas, sample_rate_hz=1000.0, cutoff_hz=5.0,
                              fit_stiffness=k > 0)
    np.testing.assert_allclose(fit[:2], (m, d), rtol=0.03)
    if k > 0:
        assert fit[2] == pytest.approx(k, rel=0.03)
    else:
        assert fit[2] == 0.0


def test_unfiltered_fit_on_noisy_acceleration_is_biased_which_is_why_the_filter_exists():
    rng = np.random.default_rng(4)
    dt = 1e-3
    t, x, f = _simulate_admittance(25.0, 250.0, 0.0, dt, 20.0, rng)
    x_meas = x + 1e-5 * rng.standard_normal(x.shape)
    dx = np.gradient(x_meas, dt)
    ddx = np.gradient(dx, dt)
    m_raw, _, _ = identify_admittance(x_meas, dx, ddx, f, fit_stiffness=False)
    m_filt, _, _ = identify_admittance(
        x_meas, dx, ddx, f, fit_stiffness=False, sample_rate_hz=1000.0, cutoff_hz=5.0
    )
    assert abs(m_filt - 25.0) < 0.03 * 25.0
    assert abs(m_raw - 25.0) > 0.3 * 25.0


def test_tracking_helper_uses_errors_and_the_project_sign_of_eq_18():
    # f_e - f_d = M (x'' - x_d'') + D (x' - x_d') + K (x - x_d), wrenches on
    # the robot (controller/admittance.py's convention), with a moving x_d.
    rng = np.random.default_rng(5)
    dt = 1e-3
    t, e, f = _simulate_admittance(2.0, 20.0, 50.0, dt, 10.0, rng)
    x_d = 0.1 * np.sin(t)
    dx_d, ddx_d = 0.1 * np.cos(t), -0.1 * np.sin(t)
    x = x_d + e
    de = np.gradient(e, dt)
    dde = np.gradient(de, dt)
    f_d = 3.0 * np.ones_like(t)
    f_e = f_d + f
    m, d, k = identify_admittance_tracking(x, dx_d + de, ddx_d + dde, f_e, x_d, dx_d, ddx_d, f_d)
    np.testing.assert_allclose((m, d, k), (2.0, 20.0, 50.0), rtol=0.01)


@pytest.mark.parametrize(
    "bad",
    [
        dict(dq=np.full((10, 7), np.nan)),
        dict(dq=np.zeros((10, 6))),
        dict(tau=np.zeros((9, 7))),
    ],
)
def test_friction_identification_refuses_malformed_input(bad):
    args = dict(q=np.zeros((10, 7)), dq=np.ones((10, 7)), tau=np.zeros((10, 7)))
    args.update(bad)
    with pytest.raises(VdcError):
        identify_friction(**args)


def test_admittance_identification_refuses_mismatched_lengths():
    with pytest.raises(VdcError):
        identify_admittance(np.zeros(10), np.zeros(10), np.zeros(9), np.zeros(10))
    with pytest.raises(VdcError):
        identify_admittance(np.zeros(10), np.zeros(10), np.zeros(10), np.zeros(10), cutoff_hz=5.0)


def test_filtered_differentiation_noise_does_not_leak_into_the_fit_as_bias():
    # Zero-phase filtering all regressors and f keeps the equation exact.
    rng = np.random.default_rng(6)
    t, x, f = _simulate_admittance(10.0, 80.0, 0.0, 1e-3, 10.0, rng)
    dx = np.gradient(x, 1e-3)
    ddx = np.gradient(dx, 1e-3)
    sos = signal.butter(4, 5.0, fs=1000.0, output="sos")
    assert np.abs(signal.sosfiltfilt(sos, ddx) - ddx)[500:-500].max() < 0.05 * np.abs(ddx).max()
    m, d, _ = identify_admittance(
        x, dx, ddx, f, fit_stiffness=False, sample_rate_hz=1e3, cutoff_hz=5.0
    )
    np.testing.assert_allclose((m, d), (10.0, 80.0), rtol=0.01)


# --------------------------------------------------------------------------
# The footnote-2 experiment on the simulated Gen3 (app/identification/).


def test_identification_on_the_plant_recovers_its_friction_and_gravity(tmp_path):
    from app.observer_model import load_observer_model, save_observer_model
    from app.identification import run_identification
    from app.plant import LEGACY_PLANT, PlantParameters

    # The plant before realistic sensing (eq. 8 friction, ideal sensors): the fit must
    # find the true values. The realistic plant is tests/test_friction_model.py's.
    truth = PlantParameters.from_dict(LEGACY_PLANT)  # read here only to grade the fit
    result = run_identification(duration_s=14.0, seed=3, plant_parameters=truth)
    fr = result.friction
    np.testing.assert_allclose(fr.viscous, truth.friction.link_viscous, rtol=0.1)
    np.testing.assert_allclose(fr.coulomb, truth.friction.link_coulomb, rtol=0.05)
    val = result.document["validation"]
    # The 5 % mass / 3 mm COM error shows as a gravity bias of up to ~0.2 N m;
    # the identified model removes most of it.
    identified = max(val["gravity_error_rms_identified_Nm"])
    assert identified < 0.2 * max(val["gravity_error_rms_nominal_Nm"])
    path = save_observer_model(result, tmp_path / "model.json")
    arm, friction = load_observer_model(path, recipe="identified")
    np.testing.assert_allclose(friction.coulomb, fr.coulomb, rtol=1e-10)
    assert friction.sign_shape == fr.sign_shape
    q = GEN3_HOME + 0.1
    np.testing.assert_allclose(
        pin.computeGeneralizedGravity(arm.model, arm.model.createData(), q),
        pin.computeGeneralizedGravity(result.arm.model, result.arm.model.createData(), q),
        rtol=1e-9,
    )
    assert result.document["provenance"]["seed"] == 3


def test_shipped_observer_model_loads_and_records_its_provenance():
    import json

    from app.observer_model import DEFAULT_MODEL_PATH, FORMAT, load_observer_model

    doc = json.loads(DEFAULT_MODEL_PATH.read_text())
    assert doc["format"] == FORMAT
    assert doc["provenance"]["command"].startswith("vdc-lab identify")
    arm, friction = load_observer_model()
    assert np.all(friction.coulomb > 0) and arm.nv == 7


def test_loading_a_missing_or_foreign_observer_model_is_refused(tmp_path):
    from app.observer_model import load_observer_model

    with pytest.raises(VdcError, match="identify"):
        load_observer_model(tmp_path / "nope.json")
    (tmp_path / "other.json").write_text('{"format": "something else"}')
    with pytest.raises(VdcError):
        load_observer_model(tmp_path / "other.json")
