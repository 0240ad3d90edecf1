"""The virtual-model admittance held at a soft joint limit (``controller.limit_anti_windup``):
it does not wind up along what a held joint blocks, a push away moves the arm at once, and
nothing changes while no joint is held."""

from __future__ import annotations

import numpy as np
import pytest

from controller.limit_anti_windup import BLOCKED_SPEED, blocked_motion, hold_virtual_model
from studies.stop_windup import pull_run

REST_S = 3.0


@pytest.fixture(scope="module")
def held():
    """Compensated rendering (the virtual model), pulled into joint 6's stop, then 3 s at rest
    with a 2 N bias of the force along the pull, then a push away (``studies.stop_windup``)."""
    return pull_run("compensated", "on", rest_s=REST_S)


@pytest.fixture(scope="module")
def unheld():
    """The same, the hold switched off at the release."""
    return pull_run("compensated", "release", rest_s=REST_S)


def test_blocked_motion_is_the_linear_tool_velocity_the_joint_velocity_leaves_undone():
    rng = np.random.default_rng(3)
    jac, dq, ev = rng.normal(size=(6, 7)), rng.normal(size=7), rng.normal(size=6)
    rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    out = np.full(3, np.nan)
    blocked_motion(jac, rot, ev, dq, out)
    np.testing.assert_allclose(out, rot @ (ev - jac @ dq)[:3], rtol=1e-12, atol=1e-12)


def test_the_virtual_model_loses_only_its_lead_and_speed_into_the_blocked_direction():
    x = np.array([0.1, 0.2, 0.3])
    state = np.array([[0.13, 0.25, 0.3], [0.2, -0.1, 0.05], [0.0, 0.0, 0.0]])
    blocked = np.array([0.5, 0.0, 0.0])  # +x blocked
    hold_virtual_model(state, x, blocked)
    np.testing.assert_allclose(state[0], [0.1, 0.25, 0.3])  # the x lead gone, y kept
    np.testing.assert_allclose(state[1], [0.0, -0.1, 0.05])
    away = np.array([[0.08, 0.2, 0.3], [-0.2, 0.0, 0.0], [0.0, 0.0, 0.0]])  # behind, moving back
    before = away.copy()
    hold_virtual_model(away, x, blocked)
    np.testing.assert_array_equal(away, before)
    tiny = np.array([[0.13, 0.2, 0.3], [0.2, 0.0, 0.0], [0.0, 0.0, 0.0]])
    before = tiny.copy()
    hold_virtual_model(tiny, x, np.array([0.5 * BLOCKED_SPEED, 0.0, 0.0]))
    np.testing.assert_array_equal(tiny, before)  # the other joints gave the twist


def test_at_joint_6s_stop_with_no_hand_and_a_biased_force_the_tool_stays_still(held):
    """Fails without the hold: the pull alone then ends in a torque-saturation fault
    with the virtual model 40 mm ahead of the tool (``studies.stop_windup``)."""
    assert held["pull_fault"] is None and held["rest_fault"] is None, held
    assert abs(held["joint6_from_stop_at_release_rad"]) < 0.005, held  # at the stop
    assert max(abs(v) for v in held["model_lead_end_per_s_mm"]) < 1.0, held  # no windup
    assert max(held["required_speed_into_stop_per_s_mm_s"]) < 20.0, held  # no growing command
    assert max(held["band_rms_per_s_mm_s"]) < 2.0, held  # the watch's threshold is 10
    assert abs(held["tool_along_pull_end_mm"]) < 15.0, held
    assert not held["watch_fired"], held


def test_without_the_hold_the_virtual_model_runs_on_into_the_stop_and_the_command_grows(unheld):
    """Until the end of the rest, or until the command it grows saturates a motor (the fault
    monitor then holds the arm, and the figures of the seconds after it are the hold's): the
    model's lead grows by more than 5 mm every second and the command into the stop every
    second, to more than 1 m/s and twice its first second's."""
    assert unheld["pull_fault"] is None, unheld  # held through the pull
    fault_s = unheld["rest_fault_s"]
    if fault_s is not None:
        assert "torque saturation" in unheld["rest_fault"], unheld
    seconds = len(unheld["model_lead_end_per_s_mm"]) if fault_s is None else int(fault_s) + 1
    lead = unheld["model_lead_end_per_s_mm"][:seconds]
    assert len(lead) >= 2, unheld
    assert lead[0] > 5.0 and all(b > a + 5.0 for a, b in zip(lead, lead[1:])), unheld  # [mm]
    speed = unheld["required_speed_into_stop_per_s_mm_s"][:seconds]
    assert all(b > a for a, b in zip(speed, speed[1:])), unheld
    assert speed[-1] > max(2.0 * speed[0], 1000.0), unheld  # [mm/s]


def test_a_push_away_from_the_stop_moves_the_arm_at_once(held, unheld):
    """Held, the drag 5 cm back from the stop moves the tool at once; without the hold the
    wound-up model must first come back, and the arm has moved away less than half as far
    in the same 0.3 s (7 against 25 mm after 3 s at rest)."""
    assert held["away_fault"] is None, held
    assert held["away_mm_after_window"] > 10.0, held
    assert unheld["away_mm_after_window"] < 0.5 * held["away_mm_after_window"], unheld


def _three_axis_push(**limits) -> tuple[np.ndarray, float]:
    """A 1.5 s drag from home on the compensated rendering with ``JointLimitParameters(**limits)``:
    per tick the joint positions, torques and tool position, and the largest blocked speed."""
    from app.runtime import ControlLoop, LoopConfig
    from app.simulation import SimulationConfig
    from controller.joint_limits import JointLimitParameters

    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(rendering="compensated")))
    ctrl = loop.sim.controller
    ctrl.joint_limits = JointLimitParameters(**limits)
    ctrl._lim_params[:] = ctrl.joint_limits.kernel_parameters()
    loop.reset()
    loop.resume()
    loop.set_drag_target(loop.snapshot().tool_position + np.array([0.04, -0.03, 0.02]))
    rows, blocked = [], 0.0
    for _ in range(1500):
        loop.run_ticks(1)
        rows.append(np.r_[loop.sim.meas.q, loop.sim.tau, ctrl.tool_position])
        blocked = max(blocked, float(np.abs(ctrl._blocked).max()))
    loop.stop()
    return np.array(rows), blocked


def test_away_from_the_stops_the_hold_changes_nothing():
    """A drag from home on the compensated rendering, with and without the hold: no joint is
    held, and every tick's joint positions, torques and tool position are the same."""
    with_hold, blocked = _three_axis_push(hold_admittance=True)
    without, _ = _three_axis_push(hold_admittance=False)
    assert blocked == 0.0
    assert np.ptp(with_hold[:, -3:], axis=0).max() > 0.01  # the tool moved
    np.testing.assert_array_equal(with_hold, without)


def test_away_from_the_stops_the_blended_re_solution_changes_nothing():
    """The same drag with the held joints' re-solution blended in (``resolve_blend``, the
    default) and taken in full at any cut (the kernel before the blend): the same readings
    at every tick."""
    blended, _ = _three_axis_push()
    full, _ = _three_axis_push(resolve_blend=1e-12)
    np.testing.assert_array_equal(blended, full)
