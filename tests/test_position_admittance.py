"""The position-based admittance: its virtual model against the analytic
mass-spring-damper, and its joint loop on the flexible plant."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from app.plant import CONTROL_PERIOD, Gen3Plant, load_default_plant_parameters
from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter, RefusedCommand
from controller.gains import VdcGains
from controller.model import nominal_arm_model
from controller.gen3 import GEN3_HOME
from controller.position_admittance import JointLoopSettings, PositionAdmittance

#: An underdamped set (omega_n = 10 rad/s, zeta = 0.375) no other test uses.
VIRTUAL = AdmittanceParameters(M_d=[4.0, 6.0, 3.0], D_d=[30.0, 40.0, 25.0],
                               K_d=[400.0, 300.0, 500.0])


def _law(admittance=VIRTUAL):
    law = PositionAdmittance(nominal_arm_model(), VdcGains(), admittance)
    q = np.array(GEN3_HOME)
    zero = np.zeros(7)
    law.reset(q, zero, q, zero)
    return law


def test_the_virtual_model_follows_the_analytic_mass_spring_damper_step_response():
    law = _law()
    x0 = law.x_a.copy()
    force = np.array([5.0, -8.0, 3.0, 0.0, 0.0, 0.0])
    n = 3000
    x = np.empty((n, 3))
    zero = np.zeros(3)
    for k in range(n):
        law.virtual_model_step(force, x0, zero, zero)
        x[k] = law.x_a - x0
    t = CONTROL_PERIOD * np.arange(n + 1)  # scipy starts the step at T[0]
    for i in range(3):
        m, d, k = VIRTUAL.M_d[i], VIRTUAL.D_d[i], VIRTUAL.K_d[i]
        _, analytic = signal.step(signal.lti([force[i]], [m, d, k]), T=t)
        analytic = analytic[1:]  # x[k] is the state after k + 1 ticks
        peak = np.max(np.abs(analytic))
        # Semi-implicit Euler at 1 ms: within 1 % of the peak at every tick
        # (measured: 0.25-0.43 %).
        assert np.max(np.abs(x[:, i] - analytic)) < 0.01 * peak, i
        assert x[-1, i] == pytest.approx(force[i] / k, rel=1e-3)


def test_an_axis_without_mass_is_first_order():
    law = _law(VIRTUAL.replace(M_d=np.zeros(3)))
    x0 = law.x_a.copy()
    zero = np.zeros(3)
    force = np.array([0.0, 0.0, 6.0, 0.0, 0.0, 0.0])
    n = 200
    for _ in range(n):
        law.virtual_model_step(force, x0, zero, zero)
    d, k = VIRTUAL.D_d[2], VIRTUAL.K_d[2]
    assert law.x_a[2] - x0[2] == pytest.approx(6.0 / k * (1 - np.exp(-k / d * n * CONTROL_PERIOD)),
                                               rel=0.02)


def test_the_joint_loop_tracks_a_moving_reference_on_the_flexible_plant():
    # The default plant: joint springs, friction, model error, encoder noise.
    plant = Gen3Plant(load_default_plant_parameters(), np.array(GEN3_HOME))
    meas = plant.reset()
    law = PositionAdmittance(nominal_arm_model(), VdcGains(torque_limit=np.array(
        plant.params.joints.torque_limit)), VIRTUAL)
    law.reset(meas.q, meas.dq, meas.phi, meas.dphi)
    x0 = meas.tool_position.copy()
    tau = plant.gravity_torque()
    zero3, zero6 = np.zeros(3), np.zeros(6)
    n, w = 3000, np.pi
    q_r, q, x_a, x = (np.empty((n, 7)), np.empty((n, 7)), np.empty((n, 3)), np.empty((n, 3)))
    for k in range(n):
        meas = plant.step(tau)
        # x_d: 3 cm along y at 0.5 Hz; with f = 0 the virtual model follows it.
        x_d = x0 + [0.0, 0.03 * np.sin(w * meas.t), 0.0]
        v_d = np.array([0.0, 0.03 * w * np.cos(w * meas.t), 0.0])
        tau = law.update(meas.q, meas.dq, meas.phi, meas.dphi, zero6, x_d, v_d, zero3)
        q_r[k], q[k], x_a[k], x[k] = law.q_r, meas.q, law.x_a, meas.tool_position
    settled = slice(1000, None)
    joint_rms = np.sqrt(np.mean((q - q_r)[settled] ** 2, axis=0))
    motion_rms = np.std(q_r[settled], axis=0)
    tool_rms = np.sqrt(np.mean((x - x_a)[settled] ** 2, axis=0))
    print(f"\njoint error / motion RMS [mrad]: {np.round(1e3 * joint_rms, 2)} / "
          f"{np.round(1e3 * motion_rms, 2)}; tool error RMS [mm] {np.round(1e3 * tool_rms, 2)}")
    # Measured: joints 1 and 7 (about 50 and 60 mrad RMS of motion) within
    # 4.4 % and 3.6 %; the tool within 0.5-1.2 mm of the reference pose on a +-30 mm path
    # (a PID without the arm's dynamics: friction and the coupling torques
    # at 0.5-1.5 Hz are what is left).
    moving = motion_rms > 0.02
    assert moving.sum() >= 2
    assert np.all(joint_rms[moving] < 0.05 * motion_rms[moving])
    assert np.all(tool_rms < 1.5e-3), tool_rms


def test_bad_settings_and_an_update_before_reset_are_refused():
    with pytest.raises(InvalidParameter, match="joint_loop.k_p"):
        JointLoopSettings(k_p=-1.0)
    law = PositionAdmittance(nominal_arm_model(), VdcGains(), VIRTUAL)
    z7, z6, z3 = np.zeros(7), np.zeros(6), np.zeros(3)
    with pytest.raises(RefusedCommand):
        law.update(z7, z7, z7, z7, z6, z3, z3, z3)
