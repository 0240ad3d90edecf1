"""Replay without a browser: the log reader, the arm's pose at logged q, and
the timeline's state machine (play, speed, end, refusals)."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli import main
from app.runtime.recording import ArmKinematics, load_log
from app.dashboard.replay import ReplayApp
from app.runtime.config import LoopConfig
from app.runtime.loop import ControlLoop
from app.simulation import ideal_config
from controller.errors import InvalidParameter, VdcError


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """0.5 s of the loop pressing the tool onto the obstacle, and the last snapshot."""
    # Exact encoders: the logged q reproduces the live frames to 1e-12.
    loop = ControlLoop(LoopConfig(simulation=ideal_config()))
    height = float(loop.snapshot().tool_position[2]) - 0.01
    loop.set_obstacle(True, height)
    loop.set_drag_target(loop.snapshot().tool_position - [0.0, 0.0, 0.08])
    loop.run_ticks(500)
    path = tmp_path_factory.mktemp("replay") / "rec.npz"
    path.write_bytes(loop.record(0.5))
    return path, loop.snapshot(), height


def test_the_arm_at_logged_q_is_where_the_loop_had_it(recorded):
    path, snap, _ = recorded
    run = load_log(path)
    i = run.index_at(snap.t)
    assert run.t[i] == pytest.approx(snap.t, abs=1e-9)
    frame = run.frame(i, ArmKinematics())
    np.testing.assert_allclose(frame.link_poses, np.asarray(snap.link_poses), atol=1e-12)
    np.testing.assert_allclose(frame.tool_rotation, snap.tool_rotation, atol=1e-12)
    np.testing.assert_allclose(frame.f_est, snap.f_est)
    assert run.index_at(-5.0) == 0 and run.index_at(99.0) == len(run) - 1


def test_the_obstacle_is_drawn_where_the_tool_touched_it(recorded):
    path, _, height = recorded
    run = load_log(path)
    assert run.contact.any()
    assert run.obstacle_height == pytest.approx(height, abs=0.001)
    h = run.history(len(run) - 1, 0.2)
    assert len(h["t"]) == 21 and h["t"][-1] == run.end
    assert h["contact_force"][-1, 2] > 1.0  # the obstacle pushes the tool up
    assert np.isnan(h["kf_hat"]).all()  # the loop's record has no k_f_hat


def test_the_timeline_plays_at_its_speed_stops_at_the_end_and_refuses_bad_input(recorded):
    path, _, _ = recorded
    app = ReplayApp(load_log(path), port=0, meshes=False)
    try:
        r = app.replayer
        assert r.time == r.run.start and not r.playing
        assert "controller: vdc" in r.title.content  # the law that ran, from the log
        assert r.run.controller_at(0) == "vdc"
        r._set_speed(2.0)
        r.toggle_play()
        r.advance(0.1)  # 0.1 s of wall time at 2x
        assert r.time == pytest.approx(r.run.start + 0.2)
        r.advance(10.0)
        assert r.time == r.run.end and not r.playing and r.play_button.label == "Play"
        for bad in (0.0, 5.0, float("nan")):
            with pytest.raises(InvalidParameter, match="replay speed"):
                r._set_speed(bad)
        with pytest.raises(InvalidParameter, match="replay time"):
            r.seek(r.run.end + 1.0)
        r.seek(r.run.start + 0.1)
        assert r.current_frame().t == pytest.approx(r.run.start + 0.1, abs=1e-9)
        with pytest.raises(VdcError, match="no such file"):
            r.open(str(path) + ".missing")
        assert r.run.name == "rec.npz"  # the open log stays
    finally:
        app.stop()


def test_the_replay_command_refuses_a_file_that_is_no_log(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.arange(3.0), q=np.zeros((3, 6)))
    assert main(["replay", str(bad), "--port", "0"]) == 2
    assert "q must be finite with shape (3, 7)" in capsys.readouterr().err


@pytest.fixture(scope="module")
def ur5_recorded(tmp_path_factory):
    """0.1 s of the UR5 (six joints) held by the loop, its record and last snapshot."""
    from app.simulation import SimulationConfig

    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(robot="ur5")))
    loop.run_ticks(100)
    path = tmp_path_factory.mktemp("replay_ur5") / "ur5.npz"
    path.write_bytes(loop.record(0.1))
    return path, loop.snapshot()


def test_a_ur5_recording_names_its_arm_and_replays_on_the_ur5(ur5_recorded):
    path, snap = ur5_recorded
    run = load_log(path)
    assert run.robot == "ur5" and run.fields["q"].shape == (100, 6)
    frame = run.frame(len(run) - 1, ArmKinematics(run.robot))
    # The logged q are the encoders' (quantised): the drawn links sit within
    # a tenth of a millimetre of where the plant had them.
    np.testing.assert_allclose(frame.link_poses, np.asarray(snap.link_poses), atol=1e-4)
    app = ReplayApp(run, port=0)
    try:
        assert app.scene.robot.name == "ur5"
        assert tuple(app.scene.frames) == ("base_link", "shoulder_link", "upper_arm_link",
                                           "forearm_link", "wrist_1_link", "wrist_2_link",
                                           "wrist_3_link")
        assert {m.anchor for _, m in app.scene.meshes} == set(app.scene.frames)
        assert len(app.plots.kf_nominal) == 6
    finally:
        app.stop()


def test_a_log_of_another_arm_than_the_scene_is_refused_and_the_open_log_stays(recorded, ur5_recorded):
    gen3_path, _, _ = recorded
    app = ReplayApp(load_log(gen3_path), port=0, meshes=False)
    try:
        before = app.replayer.run
        with pytest.raises(InvalidParameter, match="recorded on the ur5, this scene draws the gen3"):
            app.replayer.open(str(ur5_recorded[0]))
        assert app.replayer.run is before
    finally:
        app.stop()


def test_a_log_without_a_robot_reads_as_the_gen3_and_an_unknown_robot_is_refused(tmp_path):
    old = tmp_path / "old.npz"
    np.savez(old, t=np.arange(3) * 1e-3, q=np.zeros((3, 7)))
    assert load_log(old).robot == "gen3"
    unknown = tmp_path / "kuka.npz"
    np.savez(unknown, t=np.arange(3) * 1e-3, q=np.zeros((3, 7)), robot="kuka")
    with pytest.raises(InvalidParameter, match="unknown robot 'kuka'; the robots are gen3, fr3, ur5"):
        load_log(unknown)
    six = tmp_path / "six.npz"  # says gen3, holds six joints: refused, not drawn wrong
    np.savez(six, t=np.arange(3) * 1e-3, q=np.zeros((3, 6)), robot="gen3")
    with pytest.raises(InvalidParameter, match=r"shape \(3, 7\)"):
        load_log(six)


def test_a_log_names_its_robot_and_one_that_names_none_is_the_gen3s(tmp_path):
    import numpy as np

    from app.runtime.recording import load_log

    t = np.arange(3) * 1e-3
    path = tmp_path / "ur5.npz"
    np.savez(path, robot="ur5", t=t, q=np.zeros((3, 6)))
    run = load_log(str(path))
    assert run.robot == "ur5" and "robot" not in run.fields
    np.savez(path, t=t, q=np.zeros((3, 7)))
    assert load_log(str(path)).robot == "gen3"
    np.savez(path, robot="ur5", t=t, q=np.zeros((3, 7)))
    with pytest.raises(Exception, match=r"q must be finite with shape \(3, 6\)"):
        load_log(str(path))
