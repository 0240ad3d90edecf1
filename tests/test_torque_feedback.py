"""Joint-torque feedback: the apparent motor inertia, measured in the MuJoCo
plant from a torque step, is the configured fraction of the true one."""

from __future__ import annotations

import numpy as np
import pytest

from app.plant import Gen3Plant, load_ideal_plant_parameters
from controller.errors import InvalidParameter
from controller.gen3 import GEN3_HOME, GEN3_JOINT_STIFFNESS
from controller.gains import VdcGains
from controller.torque_feedback import JointTorqueFeedback, TorqueFeedbackSettings

#: The rotor inertia the law assumes by default: the VDC's prior [kg m^2].
ROTOR_PRIOR = VdcGains().priors.theta_b0[:, 0]

JOINT = 3  # the elbow
STEP_NM = 4.0
RATIO = 0.3
SPEED = 0.3  # rad/s


def apparent_inertia(ratio: float) -> float:
    """``B_th`` of the elbow's motor [kg m^2], fitted to 80 ms after a step of ``u``.

    The law's input ``u`` is the plant's gravity torque plus a soft motor-side
    PD that turns every motor at ``SPEED`` (so that its Coulomb friction is a
    constant, not a stick-slip), and steps by ``STEP_NM`` on the elbow. The
    plant's motor then obeys ``B_th th_ddot + tau_J + d tau_J_dot + c th_dot +
    f = u`` (``controller.torque_feedback``), fitted by least squares per tick
    on the ideal plant's exact encoders and its true spring torque. The law's
    damping term acts on the rate at the start of each tick, the plant on its
    mean over the tick: both rates are regressors (with the mean rate alone,
    ``D_J`` reads as an inertia of ``-(1 - B_th/B) D_J k dt / 2``, -0.024 kg m^2 here).
    """
    plant = Gen3Plant(load_ideal_plant_parameters(), np.array(GEN3_HOME))
    meas = plant.reset()
    feedback = JointTorqueFeedback(TorqueFeedbackSettings(inertia_ratio=ratio),
                                   GEN3_JOINT_STIFFNESS, ROTOR_PRIOR)
    hold, phi0 = plant.gravity_torque(), meas.phi.copy()
    rows, n_before, n_after = [], 300, 80
    for k in range(n_before + n_after):
        target = phi0 + SPEED * meas.t
        u = hold + 200.0 * (target - meas.phi) + 20.0 * (SPEED - meas.dphi)
        if k >= n_before:
            u[JOINT] += STEP_NM
        rate = GEN3_JOINT_STIFFNESS * (meas.dphi - meas.dq)
        after = plant.step(feedback.motor_torque(u, meas.tau_t, rate))
        if k >= n_before - 20:
            j = JOINT
            rows.append((u[j], 0.5 * (meas.tau_t_true[j] + after.tau_t_true[j]),
                         (after.dphi[j] - meas.dphi[j]) / plant.dt,
                         (after.tau_t_true[j] - meas.tau_t_true[j]) / plant.dt, rate[j],
                         0.5 * (meas.dphi[j] + after.dphi[j])))
        meas = after
    u, tau_j, acc, mean_rate, start_rate, speed = np.array(rows).T
    assert speed.min() > 0.0  # the motor never stopped: Coulomb friction stayed constant
    regressors = np.column_stack([acc, mean_rate, start_rate, speed, np.ones_like(acc)])
    coef, *_ = np.linalg.lstsq(regressors, u - tau_j, rcond=None)
    return float(coef[0])


def test_the_apparent_motor_inertia_is_the_configured_fraction_of_the_plants():
    plain = apparent_inertia(1.0)
    scaled = apparent_inertia(RATIO)
    print(f"\nelbow motor inertia: {plain:.4f} kg m^2 plain, {scaled:.4f} with B_th/B = {RATIO}")
    # Without feedback the fit finds the plant's rotor inertia (assets/plant.json: 0.3).
    assert plain == pytest.approx(0.3, rel=0.05)
    # Measured: 0.2991 and 0.0887 (0.296 of it; B_th/B = 0.5 gives 0.497).
    assert scaled / plain == pytest.approx(RATIO, rel=0.05)


def test_the_feedback_is_off_at_ratio_one_and_bad_settings_are_refused():
    fb = JointTorqueFeedback(TorqueFeedbackSettings(inertia_ratio=1.0), GEN3_JOINT_STIFFNESS,
                             ROTOR_PRIOR)
    u, tau = np.arange(7.0), np.full(7, 3.0)
    np.testing.assert_array_equal(fb.motor_torque(u, tau, tau), u)
    with pytest.raises(InvalidParameter, match="inertia_ratio"):
        TorqueFeedbackSettings(inertia_ratio=1.5)
    with pytest.raises(InvalidParameter, match="rotor_inertia"):
        TorqueFeedbackSettings(rotor_inertia=0.0)
    with pytest.raises(InvalidParameter, match="stiffness"):
        JointTorqueFeedback(TorqueFeedbackSettings(), np.zeros(7), ROTOR_PRIOR)
    with pytest.raises(InvalidParameter, match="rotor_inertia is None"):
        JointTorqueFeedback(TorqueFeedbackSettings(), GEN3_JOINT_STIFFNESS)
    with pytest.raises(InvalidParameter, match="rotor_inertia has 7 values, the stiffness 6"):
        JointTorqueFeedback(TorqueFeedbackSettings(), GEN3_JOINT_STIFFNESS[:6], ROTOR_PRIOR)
