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
from controller.joint_limits import (JointLimitParameters, clamp_to_limits, limit_barrier,
                                     limit_speed)
from controller.model import nominal_arm_model
from studies.watch_corner_soak import JOINT_6_PULL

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


def test_within_the_release_band_a_joint_at_its_stop_leaves_only_beyond_the_band_and_continuously():
    """``release_band`` 0.5 rad/s, 0.05 rad from the lower stop (bound -0.2 rad/s, band
    0.5 - 4 x 0.05 = 0.3 rad/s): a velocity away from the bound by less than the band is held
    at the bound, one beyond it passes by its excess only, with no step at the band's edge;
    beyond 0.125 rad from the stop, and with no band, the damper is as before."""
    band = JointLimitParameters(stop_margin=0.1, release_band=0.5).kernel_parameters()

    def clamped(q, dq):
        out = np.array([0.0, dq])
        clamp_to_limits(np.array([0.0, q]), STOPS, band, out)
        return out[1]

    assert clamped(-1.95, -0.1) == pytest.approx(-0.2)  # held at the bound toward the stop
    assert clamped(-1.95, 0.05) == pytest.approx(-0.2)
    assert clamped(-1.95, 0.15) == pytest.approx(-0.15)  # 0.35 beyond the bound: by 0.05
    edge = -0.2 + 0.3
    assert abs(clamped(-1.95, edge + 1e-9) - clamped(-1.95, edge - 1e-9)) < 1e-8
    assert clamped(-1.95, -0.5) == pytest.approx(-0.2)  # into the stop: the damper's bound
    assert clamped(-1.8, 0.1) == pytest.approx(0.1)  # 0.2 rad away: no band
    assert _clamped([0.0, -1.95], [0.0, 0.15])[1] == pytest.approx(0.15)  # no band: passes as it is


def test_the_barrier_acts_only_near_a_stop_and_pushes_away_from_it():
    q = np.array([0.0, 1.9])
    post = np.zeros(2)
    limit_barrier(q, STOPS, P.kernel_parameters(), post)
    assert post.tolist() == [0.0, pytest.approx(-2.0 * 0.2)]
    post[:] = 0.0
    limit_barrier(np.array([0.0, 0.0]), STOPS, P.kernel_parameters(), post)
    assert post.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("bad", [dict(rate=0.0), dict(stop_margin=-0.1), dict(activation=np.nan),
                                 dict(max_return_speed="fast"), dict(stop_margin=2.5),
                                 dict(resolve_held=1), dict(hold_admittance="yes"),
                                 dict(resolve_blend=0.0), dict(resolve_margin=-0.1),
                                 dict(release_band=-0.5), dict(release_band=float("nan")),
                                 dict(resolve_damping=-0.1), dict(speed_limit=-1.0),
                                 dict(speed_limit=float("inf"))])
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


def test_a_joint_held_by_the_damper_leaves_the_others_to_give_the_required_twist():
    """(35) solved again with joint 4 held at its bound, the damper cutting its required
    velocity by twice ``resolve_blend`` (beyond which the re-solution is taken in full): the
    tool twist ``J dq_r`` is the required one (numpy's solve over the other six columns of
    pinocchio's Jacobian, the independent reference), where the first solution, clamped,
    misses it; with no joint held nothing changes."""
    from controller.hierarchical_kernels import _resolve_with_held_joints

    arm = nominal_arm_model()
    model = arm.model
    q = np.deg2rad([10.0, 30.0, 170.0, -95.0, 20.0, -60.0, 80.0])
    data = model.createData()
    jac = np.ascontiguousarray(pin.computeFrameJacobian(model, data, q, arm.tool_frame_id,
                                                        pin.LOCAL_WORLD_ALIGNED))
    limits = JointLimitParameters()
    params = limits.kernel_parameters()
    share = (np.linalg.pinv(jac) @ jac[:, 3])[3]  # joint 4's of the twist of joint 4 alone
    assert share > 0.5
    ev_r = -jac[:, 3] * (2.0 * limits.resolve_blend + 0.04) / share  # toward its lower stop
    stops = np.array([[-np.inf] * 7, [np.inf] * 7])
    stops[0, 3] = q[3] - 0.01  # 4 1/s x 0.01 rad: joint 4 may move at 0.04 rad/s down
    unclamped = np.linalg.pinv(jac) @ ev_r
    dq_r = unclamped.copy()
    clamp_to_limits(q, stops, params, dq_r)
    assert dq_r[3] == pytest.approx(-0.04)
    assert dq_r[3] - unclamped[3] == pytest.approx(2.0 * limits.resolve_blend)  # the cut
    first = dq_r.copy()
    post = np.zeros(7)
    _resolve_with_held_joints(jac, ev_r, post, unclamped, dq_r, np.zeros((6, 7)), 0.0, 0.0,
                              np.zeros((5, 6, 6)), q, stops, params)
    free = [0, 1, 2, 4, 5, 6]
    expected = np.linalg.solve(jac[:, free], ev_r - jac[:, 3] * -0.04)
    np.testing.assert_allclose(dq_r[free], expected, rtol=1e-9, atol=1e-12)
    assert dq_r[3] == pytest.approx(-0.04)
    np.testing.assert_allclose(jac @ dq_r, ev_r, atol=1e-9)
    assert np.linalg.norm(jac @ first - ev_r) > 0.1 * np.linalg.norm(ev_r)
    same = unclamped.copy()  # nothing held: untouched
    _resolve_with_held_joints(jac, ev_r, post, unclamped, same, np.zeros((6, 7)), 0.0, 0.0,
                              np.zeros((5, 6, 6)), q, stops, params)
    np.testing.assert_array_equal(same, unclamped)


def _held_wrist_solutions(params, cut):
    """The other joints' ``dq_r`` [rad/s] of (35) and of its re-solution with joint 6 held,
    the damper cutting joint 6's required velocity by ``cut`` [rad/s] (< 0: not biting),
    at a pose where the other six columns are all but singular (as at the soak's firings):
    the plain solution is undamped, the held one damped (default ``FeedbackGains``)."""
    from controller.hierarchical_kernels import _resolve_with_held_joints

    arm = nominal_arm_model()
    q = np.deg2rad([0.0, 30.0, 180.0, -100.0, 0.0, 0.0, 90.0])
    q[5] = 1.95  # 20 mrad from its upper stop
    jac = np.ascontiguousarray(pin.computeFrameJacobian(arm.model, arm.model.createData(), q,
                                                        arm.tool_frame_id, pin.LOCAL))
    thr2 = md2 = 0.05 ** 2
    other = jac.copy()
    other[:, 5] = 0.0
    assert np.linalg.eigvalsh(jac @ jac.T)[0] > thr2 > np.linalg.eigvalsh(other @ other.T)[0]
    ev_r = np.array([0.0, 0.008, 0.0, 0.0, 0.0, 0.0])  # 8 mm/s, as at seed 0's first firing
    post = np.full(7, 0.1)  # the posture term: 2 1/s toward a posture 0.05 rad away
    pinv = np.linalg.pinv(jac)  # undamped here, as the kernel's first solution
    unclamped = pinv @ ev_r + post - pinv @ (jac @ post)
    assert unclamped[5] > 0.0  # joint 6 toward its upper stop
    stops = np.array([[-np.inf] * 7, [np.inf] * 7])
    stops[1, 5] = q[5] + (unclamped[5] - cut) / params[0]  # the bound: unclamped - cut
    dq_r = unclamped.copy()
    clamp_to_limits(q, stops, params, dq_r)
    _resolve_with_held_joints(jac, ev_r, post, unclamped, dq_r, np.zeros((6, 7)), thr2, md2,
                              np.zeros((5, 6, 6)), q, stops, params)
    return np.delete(dq_r, 5)


def test_the_other_joints_required_velocity_does_not_jump_as_the_damper_starts_holding():
    """Across the damper's engagement (cut from -1e-7 to +1e-7 rad/s) the other joints'
    ``dq_r`` changes by less than 0.1 mrad/s; with the re-solution taken in full at any cut
    (``resolve_blend`` 1e-12, the kernel before the blend) it jumps by more than 2 mrad/s,
    the held Jacobian's damping differing from the plain one's. At a cut beyond
    ``resolve_blend`` the full re-solution is kept."""
    blend = JointLimitParameters().kernel_parameters()
    old = JointLimitParameters(resolve_blend=1e-12).kernel_parameters()
    free = _held_wrist_solutions(blend, -1e-7)
    np.testing.assert_array_equal(free, _held_wrist_solutions(old, -1e-7))  # not held: as before
    assert np.abs(_held_wrist_solutions(blend, 1e-7) - free).max() < 1e-4
    assert np.abs(_held_wrist_solutions(old, 1e-7) - free).max() > 2e-3
    wide = JointLimitParameters().resolve_blend * 1.5
    np.testing.assert_allclose(_held_wrist_solutions(blend, wide), _held_wrist_solutions(old, wide),
                               rtol=1e-12, atol=1e-12)


def test_with_a_margin_the_others_stay_on_the_re_solution_while_the_first_solution_swings_about_the_bound():
    """``resolve_margin`` 0.5 rad/s: with joint 6's first solution 0.1 rad/s short of the
    damper's bound (the damper not biting) the other joints already get the full
    re-solution (as the kernel before the blend gives it at a cut of 1e-9 rad/s), where with
    no margin they keep the first solution; beyond the margin and the blend nothing changes."""
    margin = JointLimitParameters(resolve_margin=0.5).kernel_parameters()
    none = JointLimitParameters().kernel_parameters()
    full = _held_wrist_solutions(JointLimitParameters(resolve_blend=1e-12).kernel_parameters(), 1e-9)
    plain = _held_wrist_solutions(none, -0.1)
    np.testing.assert_allclose(_held_wrist_solutions(margin, -0.1), full, atol=1e-6)
    assert np.abs(plain - full).max() > 2e-3
    np.testing.assert_array_equal(_held_wrist_solutions(margin, -0.75), _held_wrist_solutions(none, -0.75))


def test_the_re_solution_takes_its_own_damping_where_it_is_larger():
    """``resolve_damping`` 0.2 (above the first solution's 0.05) damps the re-solution over the
    other six columns, all but singular here: their required velocity changes; 0 leaves it
    as it was."""
    cut = 0.5
    base = _held_wrist_solutions(JointLimitParameters().kernel_parameters(), cut)
    damped = _held_wrist_solutions(JointLimitParameters(resolve_damping=0.2).kernel_parameters(), cut)
    assert np.abs(damped - base).max() > 5e-3
    np.testing.assert_array_equal(
        _held_wrist_solutions(JointLimitParameters(resolve_damping=0.0).kernel_parameters(), cut), base)


@pytest.fixture(scope="module")
def loop():
    lp = ControlLoop()
    yield lp
    lp.stop()


@pytest.mark.parametrize("joint, offset", [(4, (-0.35, 0.0, -0.15))])
def test_a_drag_toward_a_joint_limit_stops_short_of_it_with_no_fault(loop, joint, offset):
    """Pulled by the full 50 N drag force into joint 4's soft limit, the arm stops short of
    it with no fault, and the stability watch never fires: the damper holds joint 4 and
    the other joints take up the required twist (``resolve_held``). Before that re-solution
    the tool hunted at about 4 Hz against the stop and the watch fired (moved z, or, on the
    map swept before the friction spread, held: then this test was an xfail)."""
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
    assert snap.stability.last is None, snap.stability.last  # the watch never fired
    loop.set_drag_target(None)


def test_pulled_into_joint_4s_soft_limit_the_arm_stops_at_the_stop_without_hunting():
    """The damper holds joint 4 at its bound and the redundancy resolution is solved again
    for the other joints (``resolve_held``): the tool stays steady against the stop (a
    velocity spread like a resting arm's) and the watch stays quiet."""
    from studies.watch_causes import soft_limit

    run = soft_limit("default", seconds=5.0)
    assert run["drag_force_n"] > 40.0 and run["fault"] is None, run
    assert run["distance_to_limit_rad"] < run["stop_margin_rad"] + 0.02  # at the stop
    assert max(run["tool_velocity_std_mm_s"]) < 20.0, run  # over the last 3 s
    assert not run["watch_fired_s"], run


def test_pulled_into_joint_4s_soft_limit_without_the_re_solution_the_arm_hunts_and_the_watch_sees_it():
    """Without ``resolve_held`` (the soft limit before) the other joints keep the share
    computed as if joint 4 moved: the arm hunts at about 4 Hz against the stop (a tool
    velocity spread no drag of a resting arm has) and the watch fires on it."""
    from studies.watch_causes import soft_limit

    run = soft_limit("default", seconds=5.0, resolve_held=False)
    assert run["drag_force_n"] > 40.0 and run["fault"] is None, run
    assert run["distance_to_limit_rad"] < run["stop_margin_rad"] + 0.02  # at the stop
    assert run["tool_velocity_std_mm_s"][0] > 30.0, run  # x, over the last 3 s
    assert 2.0 < run["peak_hz"] < 8.0, run
    assert run["watch_fired_s"], run


def test_pulled_into_joint_4s_soft_limit_without_inertia_shaping_the_arm_does_not_hunt():
    """Which loop hunts without the re-solution: the same pull with Table 1's M_d set to 0
    (no inertia shaping, eq. 19's M_d/D_d term off) stops at the stop without the 4 Hz
    hunting, and the watch stays quiet."""
    from studies.watch_causes import soft_limit

    run = soft_limit("default", seconds=5.0, m_scale=0.0, resolve_held=False)
    assert run["drag_force_n"] > 40.0 and run["fault"] is None, run
    assert run["distance_to_limit_rad"] < run["stop_margin_rad"] + 0.02  # at the stop
    assert run["tool_velocity_std_mm_s"][0] < 20.0, run  # with M_d/D_d 0.1 s: 69 mm/s
    assert not run["watch_fired_s"], run


# JOINT_6_PULL: up and forward from home, the direction that turns joint 6 (the wrist) fastest
# toward its lower stop with the orientation held (the soak's drags and K_d = 0 walk the tool there).


def test_pulled_into_joint_6s_soft_stop_the_wrist_stops_there_and_nothing_rings():
    """The soak's watch firings at joint 6's stop are not the stop alone: pulled into it by the
    full drag force with M_d/D_d 0.19 s on every axis (the heaviest y the loop accepts), the
    wrist stops at its soft stop, the tool stays still and the watch stays quiet."""
    from studies.watch_causes import soft_limit

    run = soft_limit("default", joint=6, offset=JOINT_6_PULL, seconds=5.0, m_scale=1.9)
    assert run["drag_force_n"] > 40.0 and run["fault"] is None, run
    assert run["distance_to_limit_rad"] < run["stop_margin_rad"] + 0.02  # at the stop
    assert max(run["tool_velocity_std_mm_s"]) < 5.0, run  # over the last 3 s
    assert not run["watch_fired_s"], run


def test_pulled_into_joint_6s_soft_stop_without_the_re_solution_the_tool_hunts():
    from studies.watch_causes import soft_limit

    run = soft_limit("default", joint=6, offset=JOINT_6_PULL, seconds=5.0, resolve_held=False)
    assert run["distance_to_limit_rad"] < run["stop_margin_rad"] + 0.02
    assert max(run["tool_velocity_std_mm_s"]) > 8.0, run


def test_the_speed_limit_scales_the_whole_solution_down_to_its_fastest_joint_keeping_its_direction():
    """``speed_limit`` 1.2 rad/s: a solution asking 4 rad/s of one joint is scaled by 0.3 as a
    whole, with the required twist and the null-space velocity it was solved from; one within
    the limit, and any with the limit off (0), is left as it was."""
    dq = np.array([0.5, -1.0, 0.2, 0.0, 0.3, 4.0, -0.1])
    ev_r, post = np.arange(1.0, 7.0), np.full(7, 0.1)
    out, ev, po = dq.copy(), ev_r.copy(), post.copy()
    limit_speed(JointLimitParameters(speed_limit=1.2).kernel_parameters(), out, ev, po)
    np.testing.assert_allclose(out, dq * 0.3)
    np.testing.assert_allclose(ev, ev_r * 0.3)
    np.testing.assert_allclose(po, post * 0.3)
    for params, v in ((JointLimitParameters(speed_limit=5.0), dq),
                      (JointLimitParameters(), dq * 10.0)):
        out, ev, po = v.copy(), ev_r.copy(), post.copy()
        limit_speed(params.kernel_parameters(), out, ev, po)
        np.testing.assert_array_equal(out, v)
        np.testing.assert_array_equal(ev, ev_r)


def test_the_controller_slows_a_required_motion_beyond_the_speed_limit_as_a_whole():
    """The tool asked for 0.3 m/s along y with the wrist straight (joints 5 and 6 at 0):
    without a limit (35) asks joint 1 for more than 1.2 rad/s; with ``speed_limit`` 1.2 no
    joint's required velocity exceeds it, and the required motion points the same way
    (cosine > 0.999)."""
    from controller.hierarchical import AdmittanceVdcController, VdcGains

    arm = nominal_arm_model()
    q = np.deg2rad([0.0, 30.0, 180.0, -100.0, 0.0, 0.0, 90.0])
    zero = np.zeros(7)
    solutions = []
    for limits in (JointLimitParameters(), JointLimitParameters(speed_limit=1.2)):
        ctrl = AdmittanceVdcController(arm, VdcGains(), table1_admittance(), joint_limits=limits)
        ctrl.reset(q, zero, q, zero)
        ctrl.update(q, zero, q, zero, np.zeros(6), ctrl.tool_position.copy(),
                    np.array([0.0, 0.3, 0.0]), np.zeros(3))
        solutions.append(np.array(ctrl.required_joint_velocity))
    free, limited = solutions
    assert np.abs(free).max() > 1.3
    assert np.abs(limited).max() <= 1.2 + 1e-9
    assert free @ limited / np.linalg.norm(free) / np.linalg.norm(limited) > 0.999
