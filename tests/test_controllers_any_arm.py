"""Every baseline law runs on an arm of any joint count: on the six-joint UR5
it is built from the arm's own gains (the rules of docs/controllers.md), holds
the arm still and settles a short constant push.

The push is the one of ``tests/test_controllers.py`` (8 N per axis against
K_d 200 N/m, ground-truth force), shortened to seconds: 1 s of hold, 2 s to
settle, the mean of the next 0.5 s. As on the Gen3, the two impedance laws
without integral action or force feedback stop short of f / K_d on the
realistic plant (static friction), and the tests say so with the measurement.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.experiments.push import hold_then_push, rendered_error
from app.simulation import Simulation, SimulationConfig
from controller.admittance import AdmittanceParameters
from controller.position_admittance import INTEGRAL_RATE, INTEGRAL_SHARE
from controller.robot import load_robot

SET = AdmittanceParameters(M_d=[2.0] * 3, D_d=[100.0] * 3, K_d=[200.0] * 3)
PUSH = np.array([8.0, -8.0, 8.0, 0.0, 0.0, 0.0])  # N at {E}: 40 mm per axis at K_d
HOLD_S, SETTLE_S, MEAN_S = 1.0, 2.0, 0.5
BASELINES = ("position_admittance", "torque_feedback_impedance", "operational_space_impedance")

#: Measured on the UR5 with this push (K_d x displacement / f - 1 per axis).
FRICTION_BOUND = {
    "torque_feedback_impedance": "static friction holds the push 74-88 % short of f / K_d on "
                                 "the UR5 (-0.86, -0.88, -0.74), as 71-81 % on the Gen3",
    "operational_space_impedance": "static friction holds the push 84-94 % short of f / K_d on "
                                   "the UR5 (-0.91, -0.94, -0.84), as 82-87 % on the Gen3",
}


@pytest.fixture(scope="module", params=BASELINES)
def ur5_run(request):
    name = request.param
    sim = Simulation(SimulationConfig(controller=name, admittance=SET, force_source="truth",
                                      robot="ur5"))
    return {"name": name, "sim": sim, **hold_then_push(sim, PUSH, HOLD_S, SETTLE_S, MEAN_S)}


def test_every_baseline_is_built_for_the_six_joints_of_the_ur5(ur5_run):
    sim = ur5_run["sim"]
    law = sim.controller
    assert law.n == 6 and law.kf_hat.shape == (6,)
    np.testing.assert_array_equal(law.kf_hat, load_robot("ur5").joint_stiffness)
    assert sim.tau.shape == (6,) and np.all(np.abs(sim.tau) <= sim.gains.torque_limit)
    if ur5_run["name"] == "position_admittance":
        loop, feedback = law.joint_loop, sim.gains.feedback
        np.testing.assert_array_equal(loop.k_p, feedback.k_pphi)
        np.testing.assert_array_equal(loop.k_d, feedback.k_vphi)
        np.testing.assert_allclose(loop.k_i, INTEGRAL_RATE * feedback.k_pphi)
        np.testing.assert_allclose(loop.integral_limit,
                                   INTEGRAL_SHARE * load_robot("ur5").hard_torque_limit)
    if ur5_run["name"] == "torque_feedback_impedance":
        np.testing.assert_array_equal(law.feedback.settings.rotor_inertia,
                                      sim.gains.priors.theta_b0[:, 0])


def test_every_baseline_holds_the_ur5_still_without_force(ur5_run):
    drift = ur5_run["drift"]
    print(f"\n{ur5_run['name']} on the ur5: largest drift over {HOLD_S:g} s {1e3 * drift:.3f} mm")
    assert drift < 1e-3


def test_every_baseline_settles_a_short_push_at_f_over_k_d_on_the_ur5(ur5_run, request):
    name = ur5_run["name"]
    if name in FRICTION_BOUND:
        request.applymarker(pytest.mark.xfail(strict=True, reason=FRICTION_BOUND[name]))
    error = rendered_error(ur5_run["pushed"], ur5_run["rest"], SET.K_d, PUSH)
    print(f"\n{name} on the ur5: K_d x displacement / f - 1 per axis {np.round(error, 4)}")
    assert np.all(np.abs(error) < 0.02), error


def test_a_joint_loop_given_for_another_joint_count_is_refused_naming_both():
    from controller.errors import InvalidParameter
    from controller.gains import VdcGains
    from controller.model import nominal_arm_model
    from controller.position_admittance import JointLoopSettings, PositionAdmittance

    with pytest.raises(InvalidParameter, match="joint_loop has gains for 7 joints, the ur5 has 6"):
        PositionAdmittance(nominal_arm_model("ur5"), VdcGains.for_robot("ur5"), SET,
                           joint_loop=JointLoopSettings(k_p=[1000.0] * 7))
    with pytest.raises(InvalidParameter, match="gains are for 7 joints, the arm has 6"):
        PositionAdmittance(nominal_arm_model("ur5"), VdcGains(), SET)
