import io
import time

import numpy as np
import pytest

from app.runtime import ControlLoop, LoopConfig
from app.simulation import ideal_config
from controller.admittance import AdmittanceParameters
from controller.errors import VdcError


@pytest.fixture(scope="module")
def loop():
    # Exact encoders: the link frames are compared with FK of snap.q.
    lp = ControlLoop(LoopConfig(simulation=ideal_config()))
    yield lp
    lp.stop()


def _fresh(loop):
    loop.reset()
    loop.resume()
    return loop.snapshot()


def test_dragging_pulls_the_tool_toward_the_gizmo_and_release_ramps_the_force_to_zero(loop):
    start = _fresh(loop)
    target = start.tool_position + np.array([0.0, 0.1, 0.0])
    loop.set_drag_target(target)
    loop.run_ticks(1000)
    snap = loop.snapshot()
    assert snap.dragging
    assert snap.tool_position[1] - start.tool_position[1] > 0.03
    assert snap.f_human[1] > 5.0
    loop.set_drag_target(None)
    loop.run_ticks(int(loop.config.release_ramp * 1000 / 2))
    half = loop.snapshot()
    assert 0.0 < np.linalg.norm(half.f_human) < np.linalg.norm(snap.f_human)
    loop.run_ticks(int(loop.config.release_ramp * 1000))
    assert np.linalg.norm(loop.snapshot().f_human) == 0.0


def test_higher_damping_makes_the_same_drag_move_the_tool_less(loop):
    moved = []
    for damping in (250.0, 1000.0):
        start = _fresh(loop)
        params = start.admittance.replace(D_d=np.full(3, damping))
        loop.set_admittance(params)
        loop.set_drag_target(start.tool_position + np.array([0.0, 0.0, 0.08]))
        loop.run_ticks(800)
        moved.append(loop.snapshot().tool_position[2] - start.tool_position[2])
        loop.set_drag_target(None)
    assert moved[0] > 2.0 * moved[1] > 0.0


def test_pause_stops_simulated_time_and_single_step_advances_exactly_n_ticks(loop):
    _fresh(loop)
    loop.run_ticks(10)
    loop.pause()
    t0 = loop.snapshot().t
    loop.run_ticks(50)
    assert loop.snapshot().t == t0
    loop.single_step(20)
    loop.run_ticks(50)
    loop.run_ticks(0)
    assert loop.sim.meas.t == pytest.approx(t0 + 0.020, abs=1e-9)
    loop.resume()


@pytest.mark.parametrize(
    "bad",
    [
        lambda lp: lp.set_force_source("telepathy"),
        lambda lp: lp.set_scenario("moon"),
        lambda lp: lp.set_obstacle(True, float("nan")),
        lambda lp: lp.set_obstacle(True, 99.0),
        lambda lp: lp.set_drag_target(np.array([np.inf, 0.0, 0.0])),
        lambda lp: lp.set_drag_target([1.0, 2.0]),
        lambda lp: lp.set_drag_stiffness(-1.0),
        lambda lp: lp.single_step(0),
        lambda lp: lp.set_admittance({"D_d": 1.0}),
        lambda lp: lp.record(-1),
    ],
)
def test_bad_commands_are_refused_and_change_nothing(loop, bad):
    _fresh(loop)
    loop.run_ticks(20)
    before = loop.snapshot()
    with pytest.raises(VdcError):
        bad(loop)
    loop.run_ticks(10)
    after = loop.snapshot()
    assert after.force_source == before.force_source
    assert after.scenario == before.scenario
    assert after.admittance is before.admittance
    assert after.fault is None
    assert after.t == pytest.approx(before.t + 0.010)


def test_gain_changes_reach_the_controller_between_ticks(loop):
    _fresh(loop)
    new = AdmittanceParameters(M_d=np.full(3, 10.0), D_d=np.full(3, 400.0), K_d=np.zeros(3))
    loop.set_admittance(new)
    loop.run_ticks(10)  # snapshots are published every 10 ticks
    assert loop.snapshot().admittance is new
    assert loop.sim.controller.admittance.params is new


def test_the_recording_holds_the_last_seconds_at_full_rate(loop):
    _fresh(loop)
    loop.run_ticks(1500)
    data = np.load(io.BytesIO(loop.record(1.0)))
    assert data["t"].shape == (1000,)
    np.testing.assert_allclose(np.diff(data["t"]), 1e-3, atol=1e-9)
    for key in ("q", "phi", "tau_t", "f_true", "f_est", "f_sensor", "x", "x_d", "contact"):
        assert key in data.files


def test_the_thread_advances_simulated_time_in_exact_ticks_and_stops(loop):
    t0 = _fresh(loop).t
    loop.start()
    _wait_for_time(loop, t0 + 0.15)  # 100 ticks to record, however slowly a busy machine runs them
    loop.stop()
    assert not loop.running
    data = np.load(io.BytesIO(loop.record(0.1)))
    np.testing.assert_allclose(np.diff(data["t"]), 1e-3, atol=1e-9)
    assert data["t"].shape == (100,) and data["t"][0] > t0


def _wait_for_time(loop, t: float, timeout: float = 120.0) -> None:
    """Wait until the running loop's simulated time passes ``t`` [s]; ``timeout``
    [s] only bounds a failure."""
    deadline = time.monotonic() + timeout
    while loop.snapshot().t <= t:
        assert time.monotonic() < deadline, f"the loop did not reach t = {t} s"
        time.sleep(0.01)


# ------------------------------------------------------------ real time
def test_a_realtime_setting_that_is_not_a_realtime_config_is_refused():
    from app.runtime import LoopConfig

    with pytest.raises(VdcError, match="realtime"):
        LoopConfig(realtime={"control_priority": 80})


def test_a_realtime_loop_reports_what_it_got_and_gives_the_threads_back_on_stop():
    import threading

    from app.runtime import LoopConfig
    from app.runtime.realtime import RealtimeConfig, scheduler_of

    before = scheduler_of(threading.get_native_id())
    lp = ControlLoop(LoopConfig(realtime=RealtimeConfig(cpu_latency_us=None)))
    lp.start()
    try:
        status = lp.realtime_status
        tid = lp.thread_id
        if status.realtime:
            assert status.control == "SCHED_FIFO 80"
            assert scheduler_of(tid) == ("SCHED_FIFO", 80)
            # This (the main) thread shares the GIL: it runs just below.
            assert scheduler_of(threading.get_native_id()) == ("SCHED_FIFO", 40)
            assert status.companions >= 1
        else:  # not permitted here: it says why and runs normally
            assert status.reasons and "SCHED_FIFO" in status.reasons[0]
            assert scheduler_of(tid)[0] == "normal"
        assert status.cpu_latency_us is None
        _wait_for_time(lp, lp.snapshot().t)  # and the loop runs: simulated time advances
    finally:
        lp.stop()
    assert scheduler_of(threading.get_native_id()) == before


class _Clock:
    """perf_counter and sleep of a fake time line [s]."""

    def __init__(self):
        self.now = 100.0
        self.sleeps = []

    def perf_counter(self):
        return self.now

    def sleep(self, dt):
        self.sleeps.append(dt)
        self.now += dt


@pytest.fixture
def pacer():
    """A pacer on a fake clock, as the control thread leaves it between ticks."""
    from app.runtime import Pacer

    clock = _Clock()
    return Pacer(1e-3, 20, clock=clock.perf_counter, sleep=clock.sleep), clock


def _running():
    return True


def test_wait_between_ticks_returns_at_once_in_a_long_enough_gap(pacer):
    p, clock = pacer
    p.between_ticks, p.next_tick_at = True, clock.now + 0.0008
    p.wait_between_ticks(_running, budget=3e-4)
    assert clock.sleeps == []


def test_wait_between_ticks_sleeps_past_the_next_tick_when_the_gap_is_too_short(pacer):
    p, clock = pacer
    p.last_tick_s = 2e-4
    p.between_ticks, p.next_tick_at = True, clock.now + 1e-4
    p.wait_between_ticks(_running, budget=3e-4, timeout=1e-3)
    # One sleep to the end of the next tick (start + its length + 20 us), then the timeout.
    assert clock.sleeps[0] == pytest.approx(1e-4 + 2e-4 + 2e-5)
    assert clock.now == pytest.approx(100.0 + 1e-3)


def test_wait_between_ticks_gives_up_after_its_timeout_while_the_loop_computes(pacer):
    p, clock = pacer
    p.between_ticks = False
    p.wait_between_ticks(_running, timeout=0.05)
    assert clock.now == pytest.approx(100.05)
    assert len(clock.sleeps) > 1


def test_wait_between_ticks_does_not_wait_for_a_stopped_loop(pacer):
    p, clock = pacer
    p.wait_between_ticks(lambda: False, timeout=5.0)
    assert clock.sleeps == [] and clock.now == 100.0


def test_the_pacer_counts_late_ticks_and_drops_a_backlog_beyond_max_catch_up(pacer):
    """Ticks of 0.2 ms, one of 1.9 ms (it and the next end late) and one of
    30.5 ms (29.5 ms late, beyond 20 periods: dropped) on the fake clock."""
    import threading

    p, clock = pacer
    lengths = iter([2e-4] * 5 + [1.9e-3] + [2e-4] * 5 + [30.5e-3] + [2e-4] * 5)
    stop = threading.Event()
    seen = []
    p.observers.append(seen.append)

    def tick():
        try:
            clock.now += next(lengths)
        except StopIteration:
            stop.set()
            return False
        return True

    p.run(tick, stop)
    assert len(seen) == 17
    assert [i for i, info in enumerate(seen) if info.missed] == [5, 6, 11]
    assert p.missed_deadlines == 3 and p.longest_miss_burst == 2
    assert p.dropped_ticks == 29
    assert seen[5].compute_s == pytest.approx(1.9e-3)


def test_a_tick_observer_sees_every_tick_and_can_be_removed(loop):
    _fresh(loop)
    seen = []
    loop.add_tick_observer(seen.append)
    loop.run_ticks(25)
    loop.remove_tick_observer(seen.append)
    loop.run_ticks(5)
    assert len(seen) == 25
    assert all(info.compute_s > 0 and not info.missed for info in seen)
    assert all(b.end > a.end for a, b in zip(seen, seen[1:]))
    with pytest.raises(VdcError):
        loop.add_tick_observer("not callable")


def test_snapshot_link_poses_are_the_urdf_link_frames_at_the_snapshot_configuration(loop):
    import pinocchio as pin

    from app.dashboard.meshes import anchor_links

    start = _fresh(loop)
    loop.set_drag_target(start.tool_position + np.array([0.05, -0.08, 0.06]))
    arm = loop.sim.arm
    data = arm.model.createData()
    for _ in range(3):
        loop.run_ticks(250)
        snap = loop.snapshot()
        pin.framesForwardKinematics(arm.model, data, snap.q)
        assert len(snap.link_poses) == len(anchor_links("gen3"))
        for name, T in zip(anchor_links("gen3"), snap.link_poses):
            expected = data.oMf[arm.model.getFrameId(name)].homogeneous
            np.testing.assert_allclose(T, expected, atol=1e-9, err_msg=name)
    loop.set_drag_target(None)
