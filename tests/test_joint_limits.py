"""Soft joint limits in the controller (``controller.joint_limits``): the
required joint velocity slows down and stops before a limit, the null-space
barrier turns the elbow away without moving the tool, and a drag into a limit
in the real loop stops short of it without a fault."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from app.runtime import ControlLoop
from app.simulation import table1_admittance
from controller.errors import VdcError
from controller.joint_limits import JointLimitParameters, clamp_to_limits, limit_barrier
from controller.model import nominal_arm_model

P = JointLimitParameters(stop_margin=0.1, rate=4.0, activation=0.3, barrier_gain=2.0,
                         max_return_speed=0.2)
STOPS = np.array([[-np.inf, -2.0], [np.inf, 2.0]])  # a continuous and a limited joint


def _clamped(q, dq):
    out = np.array(dq, dtype=float)
    clamp_to_limits(np.array(q, dtype=float), STOPS, P.kernel_parameters(), out)
    return out


def test_the_allowed_speed_toward_a_stop_is_rate_times_the_distance_to_it():
    # 0.25 rad before the upper stop: at most 4 * 0.25 = 1 rad/s toward it.
    assert _clamped([0.0, 1.75], [5.0, 3.0]).tolist() == [5.0, 1.0]
    assert _clamped([0.0, 1.75], [-5.0, -3.0]).tolist() == [-5.0, -3.0]  # away: free
    assert _clamped([0.0, -1.9], [0.0, -1.0]).tolist() == [0.0, pytest.approx(-0.4)]
    assert _clamped([0.0, 2.0], [0.0, 0.5]).tolist() == [0.0, 0.0]  # at the stop: no further


def test_a_joint_past_its_stop_is_led_back_but_not_faster_than_the_return_speed():
    assert _clamped([0.0, 2.01], [0.0, 0.0])[1] == pytest.approx(-0.04)
    assert _clamped([0.0, 2.5], [0.0, 0.0])[1] == pytest.approx(-0.2)


def test_the_barrier_acts_only_near_a_stop_and_pushes_away_from_it():
    q = np.array([0.0, 1.9])
    post = np.zeros(2)
    limit_barrier(q, STOPS, P.kernel_parameters(), post)
    assert post.tolist() == [0.0, pytest.approx(-2.0 * 0.2)]
    post[:] = 0.0
    limit_barrier(np.array([0.0, 0.0]), STOPS, P.kernel_parameters(), post)
    assert post.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("bad", [dict(rate=0.0), dict(stop_margin=-0.1), dict(activation=np.nan),
                                 dict(max_return_speed="fast"), dict(stop_margin=2.5)])
def test_bad_joint_limit_parameters_are_refused(bad):
    with pytest.raises(VdcError):
        JointLimitParameters(**bad).stops(nominal_arm_model().model)


def test_near_the_wrist_limit_the_barrier_turns_the_arm_away_without_moving_the_tool():
    """Away from the planar home posture joint 6 changes in the arm's
    self-motion (the elbow angle, joint 4, never does, and at the planar home
    posture neither do joints 2 and 6: there the velocity damper alone keeps
    the limits)."""
    from controller.hierarchical import AdmittanceVdcController, VdcGains

    arm = nominal_arm_model()
    model = arm.model
    ctrl = AdmittanceVdcController(arm, VdcGains(), table1_admittance())
    q = np.deg2rad([0.0, 30.0, 130.0, -88.7, 40.0, -69.7, 90.0])
    q[5] = model.lowerPositionLimit[5] + ctrl.joint_limits.stop_margin + 0.1  # inside activation
    zero = np.zeros(7)
    ctrl.reset(q, zero, q, zero)
    ctrl.update(q, zero, q, zero, np.zeros(6), ctrl.tool_position.copy(), np.zeros(3), np.zeros(3))
    dq_r = np.array(ctrl.required_joint_velocity)
    assert dq_r[5] > 0.01  # away from the lower limit
    # The tool does not move: pinocchio's Jacobian at {E}, an independent model.
    data = model.createData()
    jac = pin.computeFrameJacobian(model, data, q, arm.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)
    assert np.linalg.norm(jac @ dq_r) < 0.02 * np.linalg.norm(dq_r)


@pytest.fixture(scope="module")
def loop():
    lp = ControlLoop()
    yield lp
    lp.stop()


@pytest.mark.parametrize("joint, offset", [(4, (-0.35, 0.0, -0.15))])
def test_a_drag_toward_a_joint_limit_stops_short_of_it_with_no_fault(loop, joint, offset):
    """Pulled by the full 50 N drag force into joint 4's soft limit, the tool hunts at
    about 4 Hz (the next test: a loop with eq. 19's inertia shaping against the velocity
    damper's clamp, which M_d = 0 does not have). The stability watch catches it and, on
    the Gen3's current map, moves z to the nearest admissible node (a lighter M_d), which
    ends it: the arm stops short of the limit with no fault and no hold. On the map swept
    before the friction spread it held instead (a fault), and this test was an xfail."""
    loop.reset()
    loop.resume()
    loop.set_admittance(table1_admittance())
    loop.run_ticks(300)
    lower = nominal_arm_model().model.lowerPositionLimit[joint - 1]
    margin = loop.config.faults or None
    monitor_margin = 0.05 if margin is None else margin.joint_limit_margin
    loop.set_drag_target(loop.snapshot().tool_position + np.array(offset))
    closest = np.inf
    angles = []
    for _ in range(40):  # 4 s of pulling with the full drag force
        loop.run_ticks(100)
        snap = loop.snapshot()
        assert snap.fault is None, snap.fault
        angles.append(loop.sim.meas.q[joint - 1])
        closest = min(closest, angles[-1] - lower)
    assert np.linalg.norm(snap.f_human) > 40.0  # still pulling hard: the arm resists
    assert monitor_margin < closest < loop.sim.controller.joint_limits.stop_margin + 0.02
    assert abs(angles[-1] - angles[-6]) < 0.01  # the joint has stopped there (last 0.5 s)
    event = snap.stability.last
    assert event is None or event.action == "moved", event  # the watch did not hold
    loop.set_drag_target(None)


def test_pulled_into_joint_4s_soft_limit_the_arm_really_oscillates_and_the_watch_sees_it():
    """Why the drag above is an expected failure: with the watch observing only,
    the arm hunts against the stop (a tool velocity spread no drag of a resting
    arm has) and the watch fires on it."""
    from studies.watch_causes import soft_limit

    run = soft_limit("default", seconds=5.0)
    assert run["drag_force_n"] > 40.0 and run["fault"] is None, run
    assert run["distance_to_limit_rad"] < run["stop_margin_rad"] + 0.02  # at the stop
    assert run["tool_velocity_std_mm_s"][0] > 30.0, run  # x, over the last 3 s
    assert 2.0 < run["peak_hz"] < 8.0, run
    assert run["watch_fired_s"], run


def test_pulled_into_joint_4s_soft_limit_without_inertia_shaping_the_arm_does_not_hunt():
    """Which loop hunts: the same pull with Table 1's M_d set to 0 (no inertia shaping,
    eq. 19's M_d/D_d term off) stops at the stop without the 4 Hz hunting, and the watch
    stays quiet."""
    from studies.watch_causes import soft_limit

    run = soft_limit("default", seconds=5.0, m_scale=0.0)
    assert run["drag_force_n"] > 40.0 and run["fault"] is None, run
    assert run["distance_to_limit_rad"] < run["stop_margin_rad"] + 0.02  # at the stop
    assert run["tool_velocity_std_mm_s"][0] < 20.0, run  # with M_d/D_d 0.1 s: 69 mm/s
    assert not run["watch_fired_s"], run
