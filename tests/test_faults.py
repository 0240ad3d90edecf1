"""Faults: injected into the real loop (plant, observer, controller), detected,
held safely, resumed without a torque jump; the control thread survives.

The evidence is the MuJoCo plant's own state (tool speed, joint angles,
finiteness) and the torques the loop sends to it, not the monitor's word.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest

from app.runtime import ControlLoop, fault_limits_for
from app.runtime.faults import FaultInjector, FaultLimits, FaultMonitor, InjectedFault
from app.plant import Gen3Plant
from app.simulation import section53_admittance, table1_admittance
from controller.errors import VdcError
from controller.gen3 import JOINT_NAMES

#: Torque step [N m] allowed when the controller takes over from the hold.
#: For scale: the largest tick-to-tick step of a normal 10 cm drag is ~4.5 N m.
MAX_RESUME_STEP = 1.5


@pytest.fixture(scope="module")
def loop():
    lp = ControlLoop()
    yield lp
    lp.stop()


def _fresh(loop: ControlLoop, force_source: str = "observer") -> None:
    loop.clear_faults()
    loop.reset()
    loop.resume()
    loop.set_admittance(table1_admittance())
    loop.set_force_source(force_source)
    loop.run_ticks(300)
    assert loop.snapshot().fault is None


def _start_drag(loop: ControlLoop, offset=(0.0, 0.1, 0.0), ticks: int = 300) -> None:
    loop.set_drag_target(loop.snapshot().tool_position + np.asarray(offset))
    loop.run_ticks(ticks)


def _run_until_fault(loop: ControlLoop, max_ticks: int) -> int:
    """Ticks until the snapshot shows a fault (max_ticks + 1 if never)."""
    for k in range(1, max_ticks + 1):
        loop.run_ticks(1)
        if loop.snapshot().fault is not None:
            return k
    return max_ticks + 1


def _tool_speed(loop: ControlLoop) -> float:
    return float(np.linalg.norm(loop.sim.meas.tool_velocity[:3]))


def _assert_safe_hold(loop: ControlLoop, ticks: int = 600) -> None:
    """The hold brings the tool to rest, everything stays finite."""
    speeds = []
    for _ in range(ticks):
        loop.run_ticks(1)
        m = loop.sim.meas
        assert np.isfinite(m.q).all() and np.isfinite(m.dq).all()
        assert np.isfinite(m.tool_position).all() and np.isfinite(loop.sim.tau).all()
        speeds.append(_tool_speed(loop))
    snap = loop.snapshot()
    assert snap.fault is not None, "the hold ended by itself"
    assert np.isfinite(snap.q).all() and np.isfinite(snap.f_est).all()
    assert speeds[-1] < 0.2 * max(speeds[0], 1e-3) + 1e-3, (speeds[0], speeds[-1])
    assert speeds[-1] < 2e-3


def _assert_resumes_without_torque_jump(loop: ControlLoop) -> None:
    """clear + resume: the controller takes over within 3 s without a step,
    and the admittance works again (a drag moves the tool)."""
    loop.clear_faults()
    loop.resume()
    for _ in range(3000):  # the hold goes on until the arm is at rest
        loop.run_ticks(1)
        if loop.snapshot().fault is None:
            break
    assert loop.snapshot().fault is None, "resume did not leave the hold"
    steps = []
    prev = loop.sim.tau.copy()  # the hold's last torque, applied in the next tick
    for _ in range(50):
        loop.run_ticks(1)
        steps.append(np.abs(loop.sim.tau - prev).max())
        prev = loop.sim.tau.copy()
    assert max(steps) < MAX_RESUME_STEP, np.round(steps, 2)
    start = loop.snapshot().tool_position.copy()
    _start_drag(loop, (0.0, 0.1, 0.0), ticks=800)
    assert loop.snapshot().fault is None
    assert loop.snapshot().tool_position[1] - start[1] > 0.02
    loop.set_drag_target(None)


# ----------------------------------------------------------------------------
# Each fault in the running loop
# ----------------------------------------------------------------------------

SENSOR_FAULTS = [
    # (injection, force source, ticks allowed until detection, words in the reason)
    (dict(kind="torque_dropout", joint=4), "observer", 1, ("torque sensor", "joint 4")),
    (dict(kind="torque_dropout", joint=4, mode="frozen"), "observer", 21, ("torque sensor", "frozen")),
    (dict(kind="torque_spike", joint=2), "observer", 1, ("torque sensor", "joint 2")),
    (dict(kind="ft_disconnect"), "sensor", 1, ("F/T sensor",)),
    (dict(kind="ft_disconnect", mode="frozen"), "sensor", 21, ("F/T sensor", "frozen")),
]


@pytest.mark.parametrize("injection, source, within, words", SENSOR_FAULTS,
                         ids=[f"{i['kind']}-{i.get('mode', 'nan')}" for i, *_ in SENSOR_FAULTS])
def test_a_sensor_fault_during_a_drag_is_held_safely_and_resumed_bumplessly(
        loop, injection, source, within, words):
    _fresh(loop, source)
    _start_drag(loop)
    assert _tool_speed(loop) > 0.02  # the arm is moving when the sensor fails
    loop.inject_fault(**injection)
    ticks = _run_until_fault(loop, 100)
    assert ticks <= within
    snap = loop.snapshot()
    assert all(w in snap.fault for w in words), snap.fault
    assert snap.fault in snap.warnings
    if injection["kind"] != "torque_spike":  # a spike lasts one tick
        assert snap.injected_faults == (injection["kind"],)
    _assert_safe_hold(loop)
    _assert_resumes_without_torque_jump(loop)


def test_a_diverging_simulation_is_reset_to_its_start_pose_and_held(loop):
    _fresh(loop)
    _start_drag(loop)
    loop.inject_fault("divergence")  # a 1e200 N push: MuJoCo's state goes non-finite
    assert _run_until_fault(loop, 5) == 1
    snap = loop.snapshot()
    assert "simulation divergence" in snap.fault and "reset" in snap.fault
    # The plant is back at rest at its start pose (time restarted, like reset():
    # the reset's torque-sensor zeroing runs first, torque_tare_s of simulated time).
    np.testing.assert_allclose(loop.sim.meas.q, loop.sim.config.q0, atol=1e-3)
    assert snap.t < loop.sim.config.torque_tare_s + 0.01
    _assert_safe_hold(loop)
    _assert_resumes_without_torque_jump(loop)


def test_an_impossibly_fast_joint_counts_as_divergence():
    plant = Gen3Plant()
    meas = plant.measure()
    monitor = FaultMonitor()
    assert monitor.check(meas, plant.gravity_torque(), "observer") is None
    fast = dataclasses.replace(meas, dphi=meas.dphi + np.array([0, 0, 0, 0, 9.0, 0, 0]))
    reason = monitor.check(fast, plant.gravity_torque(), "observer")
    assert monitor.kind == "divergence" and "joint 5" in reason
    nan = dataclasses.replace(meas, q=np.full(7, np.nan))
    assert "non-finite" in monitor.check(nan, plant.gravity_torque(), "observer")


def test_a_saturated_joint_holds_only_while_it_also_runs_away():
    plant = Gen3Plant()
    meas = plant.measure()
    # The same reading every tick: the frozen-sensor checks are off here.
    limits = FaultLimits(torque_limit=plant.params.joints.torque_limit, torque_frozen_ticks=0,
                         ft_frozen_ticks=0)
    pinned = plant.gravity_torque()
    pinned[1] = limits.torque_limit[1]  # joint 2 at its limit, e.g. a hard human push
    slow = dataclasses.replace(meas, dq=np.where(np.arange(7) == 1, 0.3, 0.0))
    monitor = FaultMonitor(limits)
    for _ in range(3 * limits.saturation_ticks):  # saturated, at walking pace: no hold
        assert monitor.check(slow, pinned, "observer") is None
    fast = dataclasses.replace(meas, dq=np.where(np.arange(7) == 1, 0.8, 0.0))
    reasons = [monitor.check(fast, pinned, "observer") for _ in range(limits.saturation_ticks + 1)]
    assert reasons[:-1] == [None] * limits.saturation_ticks  # the count starts when it runs
    assert monitor.kind == "saturation" and "joint 2" in reasons[-1]


@pytest.fixture(scope="module")
def wide_margin_loop():
    """A loop whose monitor watches joint limits from 0.2 rad: wider than the
    controller's own stop (``JointLimitParameters.stop_margin``), so that a
    drag reaches the monitor's margin before the controller stops it (the
    monitor as the last line of defence)."""
    from app.runtime import LoopConfig

    probe = ControlLoop()
    lp = ControlLoop(LoopConfig(faults=fault_limits_for(probe.sim).replace(joint_limit_margin=0.2)))
    assert lp.sim.controller.joint_limits.stop_margin < 0.2
    yield lp
    lp.stop()


def test_dragging_into_the_elbow_limit_is_caught_at_the_margin_and_can_be_undone(wide_margin_loop):
    loop = wide_margin_loop
    _fresh(loop)
    limits = loop.config.faults
    lower = limits.joint_lower[3] + limits.joint_limit_margin
    loop.set_drag_target(loop.snapshot().tool_position + np.array([-0.35, 0.0, -0.15]))
    crossed = None
    for k in range(1, 4000):
        loop.run_ticks(1)
        if crossed is None and loop.sim.meas.q[3] < lower:
            crossed = k
        if loop.snapshot().fault is not None:
            break
    assert crossed is not None and k - crossed <= 1
    assert "joint-limit hit: joint 4" in loop.snapshot().fault
    assert loop.sim.meas.q[3] > limits.joint_lower[3]  # caught before the hard stop
    _assert_safe_hold(loop)
    # Resuming inside the margin is allowed; dragging away works ...
    loop.resume()
    loop.run_ticks(1000)
    assert loop.snapshot().fault is None
    loop.set_drag_target(loop.snapshot().tool_position + np.array([0.2, 0.0, 0.1]))
    loop.run_ticks(1000)
    assert loop.snapshot().fault is None and loop.sim.meas.q[3] > lower + 0.2
    # ... and going back to the limit faults again.
    loop.set_drag_target(loop.snapshot().tool_position + np.array([-0.35, 0.0, -0.15]))
    assert _run_until_fault(loop, 4000) < 4000
    assert "joint 4" in loop.snapshot().fault
    loop.set_drag_target(None)


def test_resuming_at_the_joint_limit_does_not_jerk(wide_margin_loop):
    loop = wide_margin_loop
    _fresh(loop)
    loop.set_drag_target(loop.snapshot().tool_position + np.array([-0.35, 0.0, -0.15]))
    assert _run_until_fault(loop, 4000) < 4000
    loop.run_ticks(300)
    _assert_resumes_without_torque_jump(loop)


def test_a_runaway_motor_saturates_and_is_stopped_after_50_ms(loop):
    _fresh(loop)
    limit = fault_limits_for(loop.sim)
    loop.inject_fault("motor_torque", joint=2, value=300.0)  # the command pins at +105 N m
    ticks = _run_until_fault(loop, 200)
    # It counts from when the joint passes saturation_speed (~12 ms in).
    assert limit.saturation_ticks < ticks <= limit.saturation_ticks + 20
    assert "torque saturation: joint 2" in loop.snapshot().fault
    assert _tool_speed(loop) > 0.3  # the arm was being thrown
    _assert_safe_hold(loop, ticks=1000)
    _assert_resumes_without_torque_jump(loop)


def test_an_unused_ft_sensor_that_disconnects_only_warns(loop):
    _fresh(loop, "observer")
    loop.inject_fault("ft_disconnect")
    _start_drag(loop, ticks=500)
    snap = loop.snapshot()
    assert snap.fault is None and snap.dragging
    assert any("F/T sensor disconnected" in w and "not the force source" in w for w in snap.warnings)
    # Switching the admittance to the dead sensor faults at once.
    loop.set_force_source("sensor")
    assert _run_until_fault(loop, 5) == 1
    assert "F/T sensor" in loop.snapshot().fault
    loop.clear_faults()
    loop.set_drag_target(None)


def test_an_exception_inside_a_tick_becomes_a_fault_not_a_crash(loop, monkeypatch):
    from controller.errors import RefusedCommand

    _fresh(loop)

    def broken_update(*args, **kwargs):
        raise RefusedCommand("sabotaged for the test")

    monkeypatch.setattr(loop.sim.controller, "update", broken_update)
    assert _run_until_fault(loop, 5) == 1
    monkeypatch.undo()
    assert "control error: RefusedCommand" in loop.snapshot().fault
    _assert_safe_hold(loop)
    _assert_resumes_without_torque_jump(loop)  # resume resets the controller


def test_the_real_thread_survives_faults_and_resumes(loop):
    _fresh(loop)
    loop.start()
    try:
        # The bound only ends a failure: a loaded machine's thread may take long to tick.
        def wait(cond, timeout=120.0):
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                if cond(loop.snapshot()):
                    return loop.snapshot()
                time.sleep(0.01)
            raise AssertionError(f"timed out; last snapshot fault={loop.snapshot().fault!r}")

        loop.inject_fault("torque_spike", joint=3)
        snap = wait(lambda s: s.fault is not None)
        assert "torque sensor" in snap.fault
        t0 = snap.t
        wait(lambda s: s.t > t0 + 0.1)  # holding, still ticking
        loop.clear_faults()
        loop.resume()
        wait(lambda s: s.fault is None)
        loop.inject_fault("divergence")
        snap = wait(lambda s: s.fault is not None and "divergence" in s.fault)
        assert loop.running
        t1 = snap.t
        snap = wait(lambda s: s.t > t1 + 0.1)
        assert np.isfinite(snap.q).all()
        loop.resume()
        wait(lambda s: s.fault is None)
        assert loop.running
    finally:
        loop.stop()
    assert not loop.running


def test_a_normal_10s_run_with_drags_and_contacts_raises_no_fault(loop):
    """Model error and sensor noise are on (the default plant)."""
    assert loop.sim.config.plant.model_error.enabled and loop.sim.config.plant.torque_sensors.noise > 0
    _fresh(loop)
    warnings = loop.snapshot().warnings  # from earlier tests; nothing may be added
    contact_ticks = 0

    def run(n):
        nonlocal contact_ticks
        for _ in range(n // 10):
            loop.run_ticks(10)
            snap = loop.snapshot()
            assert snap.fault is None, snap.fault
            # Nothing may warn: the stability watch neither (the section 5.3 path's
            # contact chatter rings down; docs/dashboard.md, "Stability watch").
            added = [w for w in snap.warnings if w not in warnings]
            assert added == [], snap.warnings
            assert snap.stability.firings == 0, snap.stability.last
            contact_ticks += 10 * snap.in_contact

    # Section 5.3: the trajectory pressing on the obstacle.
    loop.set_obstacle(True, 0.22)
    loop.set_admittance(section53_admittance())
    loop.set_scenario("trajectory")
    run(4000)
    # Free drags, two of them pressing down on a surface 3 cm below the tool.
    loop.set_scenario("free_drag")
    loop.set_admittance(table1_admittance())
    run(500)
    loop.set_obstacle(True, float(loop.snapshot().tool_position[2] - 0.03))
    for offset in ([0, 0, -0.15], [0, 0.1, 0], [0.1, -0.05, -0.1], [0, 0, 0.1]):
        _start_drag(loop, offset, ticks=0)
        run(1000)
        loop.set_drag_target(None)
        run(400)
    assert loop.snapshot().t > 10.0
    assert contact_ticks > 1000
    loop.set_obstacle(False, 0.22)


# ----------------------------------------------------------------------------
# The parts on their own
# ----------------------------------------------------------------------------

def test_the_default_joint_limits_are_the_urdf_file_s_own():
    import xml.etree.ElementTree as ET

    from controller.gen3 import gen3_urdf_path

    joints = {j.get("name"): j for j in ET.parse(gen3_urdf_path()).getroot().iter("joint")}
    limits = FaultLimits()
    limited = []
    for i, name in enumerate(JOINT_NAMES):
        joint = joints[name]
        if joint.get("type") == "continuous":
            assert np.isinf(limits.joint_lower[i]) and np.isinf(limits.joint_upper[i])
        else:
            urdf = joint.find("limit")
            assert limits.joint_lower[i] == float(urdf.get("lower"))
            assert limits.joint_upper[i] == float(urdf.get("upper"))
            limited.append(i + 1)
    assert tuple(limited) == limits.limited_joints == (2, 4, 6)
    assert limits.joint_upper[1] == pytest.approx(2.24)


@pytest.mark.parametrize("change", [
    dict(kf_nominal=np.full(7, np.nan)),
    dict(kf_nominal=-np.ones(7)),
    dict(torque_limit=np.ones(3)),
    dict(torque_limit="lots"),
    dict(joint_limit_margin=-0.1),
    dict(joint_limit_margin=3.0),
    dict(torque_sensor_tolerance=0.0),
    dict(torque_frozen_ticks=2.5),
    dict(max_joint_speed=float("inf")),
    dict(saturation_fraction=1.5),
    dict(saturation_time=float("nan")),
    dict(limited_joints=(0, 8)),
    dict(limited_joints=(1,)),  # joint 1 is continuous: no finite limits
    dict(dt=0.0),
])
def test_fault_limits_refuse_bad_values(change):
    with pytest.raises(VdcError):
        FaultLimits(**change)


@pytest.mark.parametrize("kw", [
    dict(kind="gremlins"),
    dict(kind="torque_spike", joint=0),
    dict(kind="torque_spike", joint=8),
    dict(kind="torque_spike", joint=2, value=float("nan")),
    dict(kind="torque_dropout", joint=2, mode="melted"),
    dict(kind="motor_torque", joint=2),
    dict(kind="wrench", wrench=[1, 2, 3]),
    dict(kind="wrench", wrench=[np.inf, 0, 0, 0, 0, 0]),
    dict(kind="ft_disconnect", joint=3),
    dict(kind="torque_spike", joint=2, ticks=0),
])
def test_bad_fault_injections_are_refused_by_the_loop(loop, kw):
    with pytest.raises(VdcError):
        loop.inject_fault(**kw)
    with pytest.raises(VdcError):
        InjectedFault(**kw)


def test_the_injector_passes_measurements_through_untouched_when_idle_and_times_out():
    plant = Gen3Plant()
    meas = plant.measure()
    inj = FaultInjector()
    assert inj.measurement(meas) is meas
    wrench = np.zeros(6)
    assert inj.wrench(wrench) is wrench
    inj.inject("torque_spike", joint=5, value=20.0, ticks=2)
    spiked = inj.measurement(meas)
    assert spiked.tau_t[4] == pytest.approx(meas.tau_t[4] + 20.0)
    np.testing.assert_array_equal(np.delete(spiked.tau_t, 4), np.delete(meas.tau_t, 4))
    assert spiked.q is meas.q and not spiked.tau_t.flags.writeable
    inj.tick()
    inj.tick()
    assert inj.active == () and inj.measurement(meas) is meas


def test_the_torque_cross_check_tolerates_an_uncertain_stiffness_but_not_a_spike():
    # The plant's springs are 20 % stiffer than the monitor's nominal k_f.
    from app.plant import JointParameters, PlantParameters
    from controller.gen3 import GEN3_JOINT_STIFFNESS

    plant = Gen3Plant(PlantParameters(joints=JointParameters(joint_stiffness=1.2 * GEN3_JOINT_STIFFNESS)))
    monitor = FaultMonitor(FaultLimits())
    tau = plant.gravity_torque()
    for _ in range(200):
        meas = plant.step(tau)
        assert monitor.check(meas, tau, "observer") is None
    spike = dataclasses.replace(meas, tau_t=meas.tau_t + np.eye(7)[1] * 25.0)
    assert "joint 2" in monitor.check(spike, tau, "observer")
    assert monitor.kind == "torque_sensor"


def test_a_reset_after_a_divergence_starts_clean_even_under_a_raised_obstacle(loop):
    """An obstacle set while the tool was dragged up would cut through the
    tool's start position: the reset after a divergence disables it, and the
    simulation restarts at rest instead of diverging again at once."""
    _fresh(loop)
    home = loop.snapshot().tool_position.copy()
    loop.set_drag_target(home + np.array([0.0, 0.0, 0.25]))
    loop.run_ticks(2500)
    raised = loop.snapshot().tool_position[2]
    assert raised > home[2] + 0.15
    loop.set_obstacle(True, float(raised - 0.03))  # under the tool: valid
    loop.run_ticks(10)
    assert loop.snapshot().fault is None
    loop.inject_fault("divergence")
    assert _run_until_fault(loop, 5) == 1
    assert "divergence" in loop.snapshot().fault
    loop.resume()
    speeds = []
    for _ in range(1000):
        loop.run_ticks(1)
        speeds.append(np.abs(loop.sim.meas.dq).max())
        assert loop.snapshot().fault is None or "divergence" in loop.snapshot().fault
    snap = loop.snapshot()
    assert snap.fault is None
    assert max(speeds) < 0.05  # at rest from the start pose: nothing threw the arm
    np.testing.assert_allclose(snap.tool_position, home, atol=2e-3)
    assert not snap.obstacle_enabled
    assert any("obstacle at" in w and "disabled" in w for w in snap.warnings)
    loop.set_obstacle(False, 0.22)
