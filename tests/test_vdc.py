"""The VDC recursions (eqs. 2, 3, 5, 36, 37, 42) against pinocchio."""

import numpy as np
import pinocchio as pin
import pytest

from controller.errors import VdcError
from controller.model import nominal_arm_model
from controller.spatial import force_transform, rot_z
from controller.state_filter import StateVariableFilter
from controller.synthetic_chain import synthetic_chain, synthetic_chain_benchmark
from controller.vdc import VdcChain, power_flow_names, vdc_inverse_dynamics

ARM = nominal_arm_model()
V, VR, DV, DVR, G = range(5)


def _random_state(rng):
    return rng.uniform(-np.pi, np.pi, 7), rng.uniform(-2, 2, 7), rng.uniform(-10, 10, 7)


def test_vdc_inverse_dynamics_equals_pinocchio_rnea():
    rng = np.random.default_rng(0)
    data = ARM.model.createData()
    worst = 0.0
    for _ in range(50):
        q, dq, ddq = _random_state(rng)
        tau = vdc_inverse_dynamics(ARM, q, dq, ddq)
        worst = max(worst, np.abs(tau - pin.rnea(ARM.model, data, q, dq, ddq)).max())
    assert worst < 1e-8


def test_inverse_dynamics_refuses_bad_states():
    with pytest.raises(VdcError, match="dq"):
        vdc_inverse_dynamics(ARM, np.zeros(7), np.zeros(6), np.zeros(7))
    with pytest.raises(VdcError, match="ddq"):
        vdc_inverse_dynamics(ARM, np.zeros(7), np.zeros(7), np.full(7, np.nan))


def test_jacobian_of_eq_3_equals_pinocchio_local_frame_jacobian():
    rng = np.random.default_rng(1)
    chain = VdcChain.from_arm(ARM)
    data = ARM.model.createData()
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 7)
        chain.kinematics(q)
        pin.framesForwardKinematics(ARM.model, data, q)
        ref = pin.computeFrameJacobian(ARM.model, data, q, ARM.tool_frame_id, pin.LOCAL)
        np.testing.assert_allclose(chain.J, ref, atol=1e-12)
        pose = data.oMf[ARM.tool_frame_id]
        np.testing.assert_allclose(chain.tool_position, pose.translation, atol=1e-12)
        np.testing.assert_allclose(chain.tool_rotation, pose.rotation, atol=1e-12)


def test_velocity_and_acceleration_recursions_equal_pinocchio_frame_motion():
    rng = np.random.default_rng(2)
    chain = VdcChain.from_arm(ARM)
    model, data = ARM.model, ARM.model.createData()
    for _ in range(20):
        q, dq, ddq = _random_state(rng)
        chain.kinematics(q)
        chain.forward(dq, ddq, dq, ddq)
        pin.forwardKinematics(model, data, q, dq, ddq)
        pin.updateFramePlacements(model, data)
        for i in range(7):  # {B_i} is the frame of joint i
            np.testing.assert_allclose(chain.cols[i, :, V], data.v[i + 1].vector, atol=1e-12)
            np.testing.assert_allclose(chain.cols[i, :, DV], data.a[i + 1].vector, atol=1e-11)
        for frame, col in ((ARM.flange_frame_id, chain.obj_cols), (ARM.tool_frame_id, None)):
            v_ref = pin.getFrameVelocity(model, data, frame, pin.LOCAL).vector
            a_ref = pin.getFrameAcceleration(model, data, frame, pin.LOCAL).vector
            if col is None:
                np.testing.assert_allclose(chain.E_V, v_ref, atol=1e-12)
            else:
                np.testing.assert_allclose(col[:, V], v_ref, atol=1e-12)
                np.testing.assert_allclose(col[:, DV], a_ref, atol=1e-11)
        # Gravity column: the upward gravity in every link frame.
        for i in range(7):
            g_ref = data.oMi[i + 1].rotation.T @ np.array([0.0, 0.0, 9.81])
            np.testing.assert_allclose(chain.cols[i, :3, G], g_ref, atol=1e-12)


def test_required_acceleration_is_the_time_derivative_of_the_required_velocity():
    # Along q(t) = q0 + v t + a t^2 / 2 with dq_r(t) = c0 + c1 t, the
    # recursion's dV_r must be d/dt of the recursion's V_r (eq. 36).
    rng = np.random.default_rng(3)
    chain = VdcChain.from_arm(ARM)
    q0, v, a = _random_state(rng)
    c0, c1 = rng.normal(size=7), rng.normal(size=7)

    def required(t):
        chain.kinematics(q0 + v * t + 0.5 * a * t * t)
        chain.forward(v + a * t, a, c0 + c1 * t, c1)
        return chain.cols[:, :, VR].copy(), chain.cols[:, :, DVR].copy(), chain.obj_cols.copy()

    t, h = 0.3, 1e-5
    vr_plus, _, obj_plus = required(t + h)
    vr_minus, _, obj_minus = required(t - h)
    _, dvr, obj = required(t)
    np.testing.assert_allclose(dvr, (vr_plus - vr_minus) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(obj[:, DVR], (obj_plus[:, VR] - obj_minus[:, VR]) / (2 * h),
                               atol=1e-6)


def test_external_wrench_at_E_enters_the_torques_through_the_jacobian_transpose():
    rng = np.random.default_rng(4)
    chain = VdcChain.from_arm(ARM)
    model, data = ARM.model, ARM.model.createData()
    theta = np.stack([link.theta() for link in ARM.links])
    for _ in range(10):
        q, dq, ddq = _random_state(rng)
        f_env = rng.normal(scale=10.0, size=6)  # wrench the object exerts on the environment, {E}
        chain.kinematics(q)
        chain.forward(dq, ddq, dq, ddq)
        chain.backward(theta, ARM.obj.theta(), np.zeros((7, 6)), np.zeros(6), f_env, f_env)
        jac = pin.computeFrameJacobian(model, data, q, ARM.tool_frame_id, pin.LOCAL)
        expected = pin.rnea(model, data, q, dq, ddq) + jac.T @ f_env
        np.testing.assert_allclose(chain.tau_required, expected, atol=1e-9)
        np.testing.assert_allclose(chain.tau_actual, expected, atol=1e-9)


def _chain_with_errors(rng):
    chain = VdcChain.from_arm(ARM)
    q, dq, ddq = _random_state(rng)
    dq_r, ddq_r = dq + rng.normal(scale=0.1, size=7), ddq + rng.normal(size=7)
    theta = np.stack([link.theta() for link in ARM.links])
    chain.kinematics(q)
    chain.forward(dq, ddq, dq_r, ddq_r)
    chain.backward(theta * 1.1, ARM.obj.theta() * 0.9, np.full((7, 6), 5.0), np.full(6, 3.0),
                   rng.normal(size=6), rng.normal(size=6))
    flows = chain.power_flows(rng.normal(size=6))
    return chain, q, dq, dq_r, flows


def test_power_flows_at_T_i_equal_the_transformed_vectors():
    rng = np.random.default_rng(5)
    chain, q, dq, dq_r, flows = _chain_with_errors(rng)
    names = power_flow_names(7)
    base_u = ARM.frames.base_U_T
    for i in range(1, 7):  # T_{i+1} sits on link i
        dv_prev = chain.cols[i - 1, :, VR] - chain.cols[i - 1, :, V]
        df = chain.F[i, :, 0] - chain.F[i, :, 1]
        dv_t = base_u[i].T @ dv_prev                      # B_i U_T_{i+1}^T  B_i dV
        df_t = force_transform(rot_z(q[i]), np.zeros(3)) @ df  # T_{i+1} U_B_{i+1} B_{i+1} dF
        assert flows[names.index(f"T{i + 1}")] == pytest.approx(dv_t @ df_t, rel=1e-10, abs=1e-10)
    for i in range(7):
        dv = chain.cols[i, :, VR] - chain.cols[i, :, V]
        df = chain.F[i, :, 0] - chain.F[i, :, 1]
        assert flows[i] == pytest.approx(dv @ df, rel=1e-12, abs=1e-12)


def test_power_flows_balance_over_every_link():
    # p_B_i - p_T_{i+1} = (V_r - V)^T (F_r* - F*) of link i (eq. 51): what
    # enters a link at its driven cutting point minus what leaves at its
    # driving one is the link's own net power.
    rng = np.random.default_rng(6)
    chain, q, dq, dq_r, flows = _chain_with_errors(rng)
    names = power_flow_names(7)
    for i in range(7):
        dv = chain.cols[i, :, VR] - chain.cols[i, :, V]
        net = (chain.net_required[i] - chain.net_actual[i]) @ dv
        leaving = flows[names.index(f"T{i + 2}")] if i < 6 else flows[names.index("T_O")]
        assert flows[i] - leaving == pytest.approx(net, rel=1e-9, abs=1e-9)


def test_one_step_call_gives_what_forward_backward_and_power_flows_give():
    rng = np.random.default_rng(7)
    q, dq, ddq = _random_state(rng)
    dq_r, ddq_r = dq + rng.normal(scale=0.1, size=7), ddq + rng.normal(size=7)
    theta = np.stack([link.theta() for link in ARM.links]) * 1.1
    theta_obj, k_links, k_obj = ARM.obj.theta() * 0.9, np.full((7, 6), 5.0), np.full(6, 3.0)
    ef_r, ef, ev_r = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    separate, fused = VdcChain.from_arm(ARM), VdcChain.from_arm(ARM)
    separate.kinematics(q)
    separate.forward(dq, ddq, dq_r, ddq_r)
    separate.backward(theta, theta_obj, k_links, k_obj, ef_r, ef)
    flows = separate.power_flows(ev_r)
    fused.kinematics(q)
    fused_flows = np.zeros_like(flows)
    fused.step(dq, ddq, dq_r, ddq_r, theta, theta_obj, k_links, k_obj, ef_r, ef, ev_r, fused_flows)
    for name in ("cols", "obj_cols", "E_V", "F", "obj_F", "s", "tau_required", "tau_actual"):
        np.testing.assert_allclose(getattr(fused, name), getattr(separate, name),
                                   rtol=1e-12, atol=1e-12, err_msg=name)
    np.testing.assert_allclose(fused_flows, flows, rtol=1e-12, atol=1e-12)


def test_one_step_call_refuses_a_wrong_shape_naming_the_stage():
    chain = VdcChain.from_arm(ARM)
    chain.kinematics(np.zeros(7))
    theta = np.stack([link.theta() for link in ARM.links])
    z7, z6 = np.zeros(7), np.zeros(6)
    with pytest.raises(VdcError, match="forward"):
        chain.step(np.zeros(6), z7, z7, z7, theta, ARM.obj.theta(), np.ones((7, 6)), np.ones(6),
                   z6, z6, z6, np.zeros(15))
    with pytest.raises(VdcError, match="backward"):
        chain.step(z7, z7, z7, z7, theta[:6], ARM.obj.theta(), np.ones((7, 6)), np.ones(6),
                   z6, z6, z6, np.zeros(15))


def test_power_flow_names_cover_every_cutting_point():
    names = power_flow_names(7)
    assert names[:7] == tuple(f"B{i}" for i in range(1, 8))
    assert names[7:13] == tuple(f"T{i}" for i in range(2, 8))
    assert names[13:] == ("T_O", "E")


def test_state_variable_filter_differentiates_a_smooth_signal():
    dt, w = 1e-3, 2 * np.pi * 1.0
    filt = StateVariableFilter(1, 25.0, dt)
    t = np.arange(3000) * dt
    out = np.array([[v.copy()[0] for v in filt.update(np.array([np.sin(w * tk)]))] for tk in t])
    late = t > 1.0
    lag = 2.0 / (2 * np.pi * 25.0)  # group delay of the critically damped filter
    np.testing.assert_allclose(out[late, 1], w * np.cos(w * (t[late] - lag)), atol=0.03 * w)
    np.testing.assert_allclose(out[late, 2], -w * w * np.sin(w * (t[late] - lag)), atol=0.05 * w * w)


def test_synthetic_chain_of_seven_links_is_the_gen3():
    chain, theta, theta_obj = synthetic_chain(7, ARM)
    rng = np.random.default_rng(7)
    q, dq, ddq = _random_state(rng)
    tau = chain.inverse_dynamics(q, dq, ddq, theta, theta_obj)
    np.testing.assert_allclose(tau, pin.rnea(ARM.model, ARM.model.createData(), q, dq, ddq),
                               atol=1e-9)
    assert synthetic_chain_benchmark(14, ticks=5) > 0.0
