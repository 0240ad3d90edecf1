"""``vdc-lab export``: a dashboard recording of the real loop, written to MCAP
and read back with the ``mcap`` reader and Google's protobuf runtime (the
schemas travel in the file), compared with the loop's own snapshots."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader

from app.cli import main
from app.runtime.recording import load_log
from app.runtime.config import LoopConfig
from app.runtime.loop import ControlLoop
from app.simulation import ideal_config
from app.export_mcap import FRAMES, WRENCH_TOPICS, export_mcap

TICKS = 600


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """600 ticks of the loop with a drag, its record, and snapshots on the way."""
    # Exact encoders: the exported frames are checked against FK of the logged q.
    loop = ControlLoop(LoopConfig(simulation=ideal_config()))
    loop.run_ticks(200)
    loop.set_drag_target(loop.snapshot().tool_position + [0.0, 0.05, 0.0])
    snaps = []
    for _ in range(TICKS // 100):
        loop.run_ticks(100)
        snaps.append(loop.snapshot())
    path = tmp_path_factory.mktemp("rec") / "rec.npz"
    path.write_bytes(loop.record(TICKS / 1000.0))
    return path, snaps


def read_back(path):
    """(summary, {topic: [(log_time, schema, data)]}) of an MCAP file."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages: dict[str, list] = {}
        for schema, channel, message in reader.iter_messages():
            messages.setdefault(channel.topic, []).append((message.log_time, schema, message.data))
    return summary, messages


def decode_protobuf(schema, data: bytes):
    """Decode one message with the FileDescriptorSet stored in the file."""
    pytest.importorskip("google.protobuf")
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for proto in files.file:
        pool.Add(proto)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    return cls.FromString(data)


def test_the_exported_file_has_every_topic_with_one_message_per_tick(recorded, tmp_path):
    path, _ = recorded
    out = tmp_path / "run.mcap"
    assert main(["export", str(path), "--mcap", str(out)]) == 0
    summary, messages = read_back(out)
    counts = {c.topic: summary.statistics.channel_message_counts[i] for i, c in summary.channels.items()}
    run = load_log(path)
    expected = {"/tf", "/joint_states", "/motor_states", *WRENCH_TOPICS.values(),
                "/series/x", "/series/x_d", "/series/contact", "/series/controller"}
    assert set(counts) == expected
    assert all(n == len(run) == TICKS for n in counts.values()), counts
    schemas = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert schemas["/tf"] == "foxglove.FrameTransforms"
    assert schemas["/joint_states"] == "foxglove.JointStates"
    assert schemas["/wrench/estimate"] == "vdc_lab.Wrench"
    # Log times are the log's t [ns].
    times = np.array([m[0] for m in messages["/tf"]]) / 1e9
    np.testing.assert_allclose(times, run.t, atol=1e-9)
    # Every other tick: the --every option.
    thin = tmp_path / "thin.mcap"
    assert export_mcap(run, str(thin), every=10)["/tf"] == TICKS // 10
    assert read_back(thin)[0].statistics.message_count == (TICKS // 10) * len(counts)


def test_the_exported_file_names_the_controller_that_ran(tmp_path):
    loop = ControlLoop(LoopConfig(simulation=ideal_config(controller="position_admittance")))
    loop.run_ticks(50)
    path = tmp_path / "rec.npz"
    path.write_bytes(loop.record(0.05))
    run = load_log(path)
    assert run.controller_names == ("position_admittance",)
    out = tmp_path / "run.mcap"
    export_mcap(run, str(out))
    with open(out, "rb") as f:
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert metadata["vdc-lab"] == {"robot": "gen3", "controllers": "position_admittance"}


def test_transforms_wrenches_and_joint_states_match_the_loop(recorded, tmp_path):
    path, snaps = recorded
    out = tmp_path / "run.mcap"
    export_mcap(load_log(path), str(out))
    _, messages = read_back(out)
    run = load_log(path)
    for snap in snaps[1:]:
        row = int(np.flatnonzero(np.isclose(run.t, snap.t, atol=1e-9))[0])
        _, schema, data = messages["/tf"][row]
        tf = decode_protobuf(schema, data)
        by_frame = {t.child_frame_id: t for t in tf.transforms}
        assert list(by_frame) == list(FRAMES)
        from scipy.spatial.transform import Rotation

        for name, T in zip(FRAMES[:-1], snap.link_poses):
            t = by_frame[name]
            np.testing.assert_allclose([t.translation.x, t.translation.y, t.translation.z],
                                       T[:3, 3], atol=1e-9)
            r = t.rotation
            np.testing.assert_allclose(Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix(),
                                       T[:3, :3], atol=1e-9)
        e = by_frame["E"].translation
        np.testing.assert_allclose([e.x, e.y, e.z], snap.tool_position, atol=1e-9)
        wrench = json.loads(messages["/wrench/estimate"][row][2])
        np.testing.assert_allclose([wrench["force"][k] for k in "xyz"], snap.f_est[:3], atol=1e-9)
        np.testing.assert_allclose([wrench["torque"][k] for k in "xyz"], snap.f_est[3:], atol=1e-9)
        human = json.loads(messages["/wrench/human"][row][2])
        assert human["force"]["y"] > 1.0  # the drag pulls along +y
        _, schema, data = messages["/joint_states"][row]
        joints = decode_protobuf(schema, data).joints
        np.testing.assert_allclose([j.position for j in joints], snap.q, atol=1e-12)
        assert [j.name for j in joints] == [f"joint_{i}" for i in range(1, 8)]


def test_a_bad_log_or_an_existing_output_is_refused_by_the_command(recorded, tmp_path, capsys):
    path, _ = recorded
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.arange(3.0))
    assert main(["export", str(bad), "--mcap", str(tmp_path / "a.mcap")]) == 2
    assert "lacks ['q']" in capsys.readouterr().err
    bad.write_bytes(b"not a zip")
    assert main(["export", str(bad), "--mcap", str(tmp_path / "a.mcap")]) == 2
    assert "not a readable .npz" in capsys.readouterr().err
    np.savez(bad, t=np.array([0.0, 0.002, 0.001]), q=np.zeros((3, 7)))
    assert main(["export", str(bad), "--mcap", str(tmp_path / "a.mcap")]) == 2
    assert "strictly increasing" in capsys.readouterr().err
    np.savez(bad, t=np.arange(3.0), q=np.zeros((3, 7)), x=np.zeros((2, 3)))
    assert main(["export", str(bad), "--mcap", str(tmp_path / "a.mcap")]) == 2
    assert "'x' has shape (2, 3)" in capsys.readouterr().err
    out = tmp_path / "exists.mcap"
    out.write_bytes(b"")
    assert main(["export", str(path), "--mcap", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["export", str(path), "--mcap", str(out), "--force"]) == 0


def test_a_ur5_export_names_the_arm_and_carries_its_links_and_six_joints(tmp_path):
    from app.foxglove_topics import frame_names
    from app.simulation import SimulationConfig

    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(robot="ur5")))
    loop.run_ticks(20)
    snap = loop.snapshot()
    path = tmp_path / "ur5.npz"
    path.write_bytes(loop.record(0.02))
    out = tmp_path / "ur5.mcap"
    export_mcap(load_log(path), str(out))
    with open(out, "rb") as f:
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert metadata["vdc-lab"]["robot"] == "ur5"
    _, messages = read_back(out)
    tf = decode_protobuf(*messages["/tf"][-1][1:])
    names = [t.child_frame_id for t in tf.transforms]
    assert names == list(frame_names("ur5")) and names[1:-1] == ["shoulder_link", "upper_arm_link",
                                                                "forearm_link", "wrist_1_link",
                                                                "wrist_2_link", "wrist_3_link"]
    last = {t.child_frame_id: t for t in tf.transforms}["wrist_3_link"].translation
    np.testing.assert_allclose([last.x, last.y, last.z], snap.link_poses[-1][:3, 3], atol=1e-4)
    joints = decode_protobuf(*messages["/joint_states"][-1][1:])
    assert [j.name for j in joints.joints] == [f"joint_{i}" for i in range(1, 7)]
