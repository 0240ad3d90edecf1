"""The whole controller (Fig. 2), without a simulator: synthetic measurements."""

import numpy as np
import pinocchio as pin
import pytest

from controller.admittance import AdmittanceParameters
from controller.errors import VdcError
from controller.gains import FeedbackGains, FilterSettings, PriorsAndBounds
from controller.hierarchical import AdmittanceVdcController, VdcGains
from controller.model import nominal_arm_model
from controller.gen3 import GEN3_HOME, GEN3_TORQUE_LIMIT

ARM = nominal_arm_model()
TABLE1 = AdmittanceParameters(M_d=[25.0, 25.0, 12.5], D_d=[250.0, 250.0, 125.0], K_d=[0.0] * 3)
Z3, Z6, Z7 = np.zeros(3), np.zeros(6), np.zeros(7)


def _controller(gains=None, admittance=TABLE1, q=GEN3_HOME, flexible=True):
    c = AdmittanceVdcController(ARM, gains or VdcGains(), admittance, flexible=flexible)
    c.reset(q, Z7, q, Z7)
    return c


def _tool_jacobian(q):
    data = ARM.model.createData()
    pin.framesForwardKinematics(ARM.model, data, q)
    return pin.computeFrameJacobian(ARM.model, data, q, ARM.tool_frame_id, pin.LOCAL), data


def test_default_link_gains_are_proportional_to_the_link_inertia():
    from controller.rigid_body import mass_matrix

    c = _controller(VdcGains(feedback=FeedbackGains(velocity_bandwidth=20.0)))
    np.testing.assert_allclose(c.K_B[6], 20.0 * np.diag(mass_matrix(ARM.links[6])))
    np.testing.assert_allclose(c.K_O, 20.0 * np.diag(mass_matrix(ARM.obj)))


def test_update_checks_its_inputs():
    c = AdmittanceVdcController(ARM, VdcGains(), TABLE1)
    with pytest.raises(VdcError, match="reset"):
        c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, Z6, Z3, Z3, Z3)
    c.reset(GEN3_HOME, Z7, GEN3_HOME, Z7)
    with pytest.raises(VdcError, match="f_e"):
        c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, np.zeros(3), Z3, Z3, Z3)
    with pytest.raises(VdcError, match="dq"):
        c.update(GEN3_HOME, np.full(7, np.nan), GEN3_HOME, Z7, Z6, Z3, Z3, Z3)
    with pytest.raises(VdcError, match="x_d"):
        c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, Z6, np.zeros(2), Z3, Z3)


def test_required_joint_velocity_realises_the_required_tool_twist():
    c = _controller()
    jac, _ = _tool_jacobian(GEN3_HOME)
    push = np.array([10.0, -5.0, 3.0, 0.2, 0.0, 0.0])
    c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, push, c.tool_position.copy(), Z3, Z3)
    tw = np.asarray(c.required_tool_velocity)
    r = np.asarray(c.tool_rotation)
    ev_r = np.concatenate([r.T @ tw[:3], r.T @ tw[3:]])
    np.testing.assert_allclose(tw[:3], TABLE1.Lambda_c * push[:3], atol=1e-12)
    np.testing.assert_allclose(jac @ c.required_joint_velocity, ev_r, atol=1e-9)


def test_null_space_posture_term_does_not_move_the_tool():
    c = _controller()
    jac, _ = _tool_jacobian(GEN3_HOME)
    c.set_posture_reference(GEN3_HOME + np.array([0.3, 0, -0.3, 0, 0.2, 0, 0]))
    c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, Z6, c.tool_position.copy(), Z3, Z3)
    dq_r = np.asarray(c.required_joint_velocity)
    assert np.linalg.norm(dq_r) > 0.1  # the elbow is pulled ...
    np.testing.assert_allclose(jac @ dq_r, 0.0, atol=1e-9)  # ... but not the tool


def test_required_joint_velocity_stays_bounded_at_a_singularity():
    q = np.zeros(7)  # arm straight up: three task directions lost
    jac, _ = _tool_jacobian(q)
    assert np.linalg.svd(jac, compute_uv=False)[-1] < 1e-9
    g = VdcGains()
    c = _controller(g, q=q)
    push = np.array([20.0, 20.0, 20.0, 1.0, 1.0, 1.0])
    c.update(q, Z7, q, Z7, push, c.tool_position.copy(), Z3, Z3)
    tw = np.asarray(c.required_tool_velocity)
    bound = np.linalg.norm(tw) / (2 * g.feedback.pinv_damping)
    assert np.all(np.isfinite(c.required_joint_velocity))
    assert np.linalg.norm(c.required_joint_velocity) <= bound


def _torques_around_a_switch(blend_time):
    gains = VdcGains(filters=FilterSettings(admittance_blend_time=blend_time))
    c = _controller(gains)
    x_d = c.tool_position.copy()
    push = np.array([10.0, 0, 0, 0, 0, 0])
    # 250 -> 125 N s/m: the largest cut that keeps Lambda_b = M_d / D_d within the
    # realizable 0.2 s (check_admittance).
    new = TABLE1.replace(D_d=[125.0, 250.0, 125.0])
    taus = []
    for k in range(400):
        if k == 200:
            c.set_admittance(new)
        taus.append(c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, push, x_d, Z3, Z3))
    return np.array(taus)


def test_switching_the_damping_does_not_jump_the_commanded_torque():
    smooth = _torques_around_a_switch(0.08)
    instant = _torques_around_a_switch(0.0)
    # Largest tick-to-tick change of the commanded torque after the switch.
    step_smooth = np.abs(np.diff(smooth[195:], axis=0)).max()
    step_instant = np.abs(np.diff(instant[195:], axis=0)).max()
    before = np.abs(np.diff(smooth[100:200], axis=0)).max()
    # The measurements are frozen, so the position loops wind up steadily
    # (``before``); an unsmoothed switch adds a step far above that ramp.
    assert step_instant > 20 * before
    assert step_smooth < 0.05 * step_instant


def test_power_flows_are_exposed_for_every_cutting_point():
    c = _controller()
    rng = np.random.default_rng(0)
    c.update(GEN3_HOME, rng.normal(scale=0.01, size=7), GEN3_HOME, Z7, rng.normal(size=6),
             c.tool_position.copy(), Z3, Z3)
    flows = c.power_flows
    assert list(flows) == [f"B{i}" for i in range(1, 8)] + [f"T{i}" for i in range(2, 8)] + ["T_O", "E"]
    assert all(np.isfinite(v) for v in flows.values())
    np.testing.assert_allclose(c.power_flow_array, list(flows.values()))


def test_noisy_inputs_keep_estimates_and_torques_inside_their_limits():
    c = _controller()
    rng = np.random.default_rng(1)
    x_d = c.tool_position.copy()
    for _ in range(500):
        q = GEN3_HOME + rng.normal(scale=1e-3, size=7)
        tau = c.update(q, rng.normal(scale=0.05, size=7), q, rng.normal(scale=0.05, size=7),
                       rng.normal(scale=5.0, size=6), x_d, Z3, Z3)
        assert np.all(np.abs(tau) <= GEN3_TORQUE_LIMIT)
    assert c.parameters_within_bounds()
    with pytest.raises(ValueError):
        c.kf_hat[0] = 1.0  # read-only view


def test_reset_restores_the_initial_estimates():
    g = VdcGains(priors=PriorsAndBounds(kf_initial=0.8 * PriorsAndBounds().kf_nominal))
    c = _controller(g)
    rng = np.random.default_rng(2)
    for _ in range(200):
        c.update(GEN3_HOME, rng.normal(scale=0.1, size=7), GEN3_HOME, rng.normal(scale=0.1, size=7),
                 rng.normal(scale=5.0, size=6), c.tool_position.copy(), Z3, Z3)
    assert not np.allclose(c.theta_links_hat, c.theta_nominal[:7])
    c.reset(GEN3_HOME, Z7, GEN3_HOME, Z7)
    np.testing.assert_array_equal(c.theta_links_hat, c.theta_nominal[:7])
    np.testing.assert_array_equal(c.kf_hat, g.priors.kf_initial)


@pytest.mark.parametrize(
    "change, needle",
    [
        ({"D_d": [20.0, 250.0, 125.0]}, "D_d on x"),
        ({"M_d": [25.0, 100.0, 12.5]}, "M_d / D_d on y"),
        ({"K_d": [0.0, 0.0, 10000.0]}, "K_d / D_d on z"),
    ],
)
def test_an_admittance_outside_the_realizable_envelope_is_refused_and_changes_nothing(change, needle):
    ctrl = AdmittanceVdcController(nominal_arm_model(), VdcGains(), TABLE1)
    bad = TABLE1.replace(**change)
    with pytest.raises(VdcError, match=needle):
        ctrl.set_admittance(bad)
    assert ctrl.admittance.params is TABLE1


def test_virtual_model_form_requires_the_model_velocity_plus_its_tracking_term():
    virtual = TABLE1.replace(form="virtual_model", virtual_tracking_gain=20.0)
    c = _controller(admittance=virtual)
    x0 = c.tool_position.copy()
    push = np.array([10.0, -5.0, 3.0, 0.0, 0.0, 0.0])
    v_c = np.zeros(3)
    x_c = x0.copy()
    for _ in range(5):  # the arm does not move: x stays x0
        c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, push, x0, Z3, Z3)
        # Independent step of M x'' + D x' = f (K_d = 0 in Table 1).
        v_c = v_c + 1e-3 * (push[:3] - TABLE1.D_d * v_c) / TABLE1.M_d
        x_c = x_c + 1e-3 * v_c
    tw = np.asarray(c.required_tool_velocity)
    np.testing.assert_allclose(tw[:3], v_c + 20.0 * (x_c - x0), rtol=1e-9, atol=1e-12)
    # No measured acceleration, no Lc f_e term: a different eq. (19) result.
    assert not np.allclose(tw[:3], TABLE1.Lambda_c * push[:3])


def test_switching_to_the_virtual_model_form_starts_it_at_the_tool():
    c = _controller()
    c.set_admittance(TABLE1.replace(form="virtual_model"))
    np.testing.assert_allclose(c.admittance.virtual_state[0], c.tool_position)
    np.testing.assert_allclose(c.admittance.virtual_state[1], 0.0, atol=1e-12)


def _required_x_velocity(gains, wrench_at, ticks):
    """x of the required tool velocity [m/s], tick by tick, at rest at home."""
    c = _controller(gains)
    x = c.tool_position.copy()
    out = []
    for k in range(ticks):
        c.update(GEN3_HOME, Z7, GEN3_HOME, Z7, wrench_at(k), x, Z3, Z3)
        out.append(float(c.required_tool_velocity[0]))
    return np.array(out)


def test_the_admittance_reads_its_wrench_through_the_low_pass():
    alternating = lambda k: np.array([10.0 * (-1.0) ** k, 0, 0, 0, 0, 0])  # noqa: E731 (500 Hz)
    unfiltered = VdcGains(filters=FilterSettings(wrench_cutoff_hz=0.0))
    plain = _required_x_velocity(unfiltered, alternating, 400)
    filtered = _required_x_velocity(VdcGains(), alternating, 400)
    # 500 Hz through a 10 Hz 2nd-order Butterworth: about (10 / 500)^2, once
    # the start (primed at the first +10 N sample) has decayed.
    assert np.abs(filtered[300:]).max() < 0.01 * np.abs(plain[300:]).max()
    # A constant wrench from the first tick passes unchanged: the filter
    # starts in steady state at the first reading (no start-up transient).
    step = lambda k: np.array([10.0, 0, 0, 0, 0, 0])  # noqa: E731
    np.testing.assert_allclose(_required_x_velocity(VdcGains(), step, 5),
                               _required_x_velocity(unfiltered, step, 5),
                               rtol=1e-12)
