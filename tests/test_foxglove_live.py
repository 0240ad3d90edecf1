"""``vdc-lab --foxglove``: the running loop streamed through foxglove-sdk's live
server, watched by a real websocket client speaking the Foxglove WebSocket
protocol, and compared with the MCAP export of the loop's own record."""

from __future__ import annotations

import asyncio
import base64
import io
import json
import struct
import time

import numpy as np
import pytest
import foxglove
import websockets
from mcap.reader import make_reader

from app.cli import main
from app.export_mcap import export_mcap
from app.foxglove_live import FoxgloveStream, StreamRates
from app.foxglove_topics import FRAMES, WRENCH_TOPICS
from app.runtime.config import LoopConfig
from app.runtime.loop import ControlLoop
from app.runtime.recording import ArmKinematics, load_log
from app.simulation import ideal_config
from controller.errors import InvalidParameter, RefusedCommand
from tests.test_export_mcap import decode_protobuf

#: The subprotocol foxglove-sdk 0.30's server accepts (it refuses "foxglove.websocket.v1").
SUBPROTOCOL = "foxglove.sdk.v1"
#: Simulated time every topic's messages must span before the client stops [s].
SPAN_S = 2.0
#: Bound on a failure only: the client waits for its condition at most this long [s].
GIVE_UP_S = 120.0
RATES = StreamRates()


async def _watch(url: str, topics: set[str]):
    """Connect, subscribe to every advertised topic, and collect messages until
    each topic's log times span ``SPAN_S`` of simulated time.

    Returns the advertised channels by topic and, per topic, the received
    (log time [ns], payload) pairs."""
    deadline = time.monotonic() + GIVE_UP_S
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        advertised: dict[str, dict] = {}
        while not topics <= set(advertised):
            message = json.loads(await asyncio.wait_for(ws.recv(), GIVE_UP_S))
            if message["op"] == "advertise":
                advertised.update({c["topic"]: c for c in message["channels"]})
        by_sub = {i: topic for i, topic in enumerate(sorted(advertised))}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": advertised[topic]["id"]} for i, topic in by_sub.items()]}))
        received: dict[str, list] = {topic: [] for topic in advertised}

        def spanned(topic):
            got = received[topic]
            return len(got) > 1 and got[-1][0] - got[0][0] >= SPAN_S * 1e9

        while not all(spanned(t) for t in received):
            assert time.monotonic() < deadline, {t: len(v) for t, v in received.items()}
            data = await asyncio.wait_for(ws.recv(), GIVE_UP_S)
            if isinstance(data, bytes) and data[0] == 1:  # message data
                sub, log_time = struct.unpack_from("<IQ", data, 1)
                received[by_sub[sub]].append((log_time, data[13:]))
    return advertised, received


@pytest.fixture(scope="module")
def live():
    """The loop running (not real-time) with a drag and the stream on a free
    port; a client's view of it; then the loop's record of the same ticks."""
    loop = ControlLoop(LoopConfig(simulation=ideal_config()))  # exact encoders: FK of q = the plant
    loop.start()
    try:
        loop.set_drag_target(loop.snapshot().tool_position + [0.0, 0.05, 0.03])
        with FoxgloveStream(loop, port=0, rates=RATES) as stream:
            assert stream.port > 0
            topics = set(stream.topics)
            advertised, received = asyncio.run(_watch(stream.url, topics))
            streamed = dict(stream.sent)
    finally:
        loop.stop()
    run = load_log(loop.record(loop.config.record_seconds))
    buf = io.BytesIO()
    export_mcap(run, buf)
    return advertised, received, run, buf.getvalue(), streamed


def test_the_advertised_topics_and_schemas_are_those_of_the_mcap_export(live):
    advertised, _, _, mcap, _ = live
    reader = make_reader(io.BytesIO(mcap))
    summary = reader.get_summary()
    exported = {}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        exported[channel.topic] = (schema.name, schema.encoding, schema.data, channel.message_encoding)
    live_channels = {}
    for topic, c in advertised.items():
        data = (base64.b64decode(c["schema"]) if c["schemaEncoding"] == "protobuf"
                else c["schema"].encode())
        live_channels[topic] = (c["schemaName"], c["schemaEncoding"], data, c["encoding"])
    assert set(live_channels) == set(exported)
    assert {"/tf", "/joint_states", "/motor_states", *WRENCH_TOPICS.values(),
            "/series/x", "/series/x_d"} <= set(live_channels)
    for topic in exported:
        name, encoding, data, message_encoding = live_channels[topic]
        assert (name, encoding, message_encoding) == exported[topic][:2] + exported[topic][3:], topic
        if encoding == "jsonschema":
            assert json.loads(data) == json.loads(exported[topic][2]), topic
        else:
            assert data == exported[topic][2], topic


def _expected_hz(topic: str) -> float:
    if topic == "/tf":
        return RATES.transforms_hz
    if topic in ("/joint_states", "/motor_states"):
        return RATES.joints_hz
    return RATES.wrenches_hz if topic.startswith("/wrench/") else RATES.series_hz


def test_each_topic_arrives_at_its_stated_rate_of_simulated_time(live):
    _, received, _, _, streamed = live
    for topic, messages in received.items():
        stamps = np.array([t for t, _ in messages], dtype=np.int64)
        hz = _expected_hz(topic)
        # Log times are the simulated time: one message per period of it.
        steps = np.diff(stamps)
        assert np.all(steps > 0), topic
        assert np.median(steps) == pytest.approx(1e9 / hz, abs=1e3), topic
        rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9)
        assert rate == pytest.approx(hz, rel=0.05), topic
        assert np.all(stamps % round(1e9 / hz) < 1e3), topic  # on the rate's grid of ticks
    assert streamed["transforms"] > 0 and streamed["joints"] >= 2 * streamed["transforms"] - 2


def _rows(run, messages):
    """Record row of each message's log time (the tick it was taken at)."""
    index = {int(round(t * 1000)): i for i, t in enumerate(run.t)}
    return [(index[int(round(t * 1e-6))], payload) for t, payload in messages]


def test_joint_states_carry_the_loops_own_q_dq_and_torques(live):
    advertised, received, run, _, _ = live
    schema = _schema(advertised["/joint_states"])
    q, dq, tau = run.get("q", 7), run.get("dq", 7), run.get("tau_t", 7)
    rows = _rows(run, received["/joint_states"])
    assert np.ptp(q[[i for i, _ in rows]], axis=0).max() > 1e-3  # the drag moved the arm
    for i, payload in rows:
        joints = decode_protobuf(schema, payload).joints
        np.testing.assert_allclose([j.position for j in joints], q[i], atol=1e-12)
        np.testing.assert_allclose([j.velocity for j in joints], dq[i], atol=1e-12)
        np.testing.assert_allclose([j.effort for j in joints], tau[i], atol=1e-12)
    phi, tau_motor = run.get("phi", 7), run.get("tau_motor", 7)
    motor_schema = _schema(advertised["/motor_states"])
    for i, payload in _rows(run, received["/motor_states"]):
        joints = decode_protobuf(motor_schema, payload).joints
        np.testing.assert_allclose([j.position for j in joints], phi[i], atol=1e-12)
        np.testing.assert_allclose([j.effort for j in joints], tau_motor[i], atol=1e-12)


def test_transforms_place_the_links_where_kinematics_of_the_recorded_q_puts_them(live):
    advertised, received, run, _, _ = live
    schema = _schema(advertised["/tf"])
    kinematics, q, x = ArmKinematics(), run.get("q", 7), run.get("x", 3)
    for i, payload in _rows(run, received["/tf"])[::10]:
        frames = decode_protobuf(schema, payload).transforms
        assert [f.child_frame_id for f in frames] == list(FRAMES)
        links, tool = kinematics.poses(q[i])
        for f, pose in zip(frames, [*links, tool]):
            t = f.translation
            np.testing.assert_allclose([t.x, t.y, t.z], pose[:3, 3], atol=1e-6)
            r = f.rotation
            w, v = r.w, np.array([r.x, r.y, r.z])  # rotate e_x by the quaternion
            ex = (w * w - v @ v) * np.eye(3)[0] + 2 * v[0] * v + 2 * w * np.cross(v, np.eye(3)[0])
            np.testing.assert_allclose(ex, pose[:3, 0], atol=1e-6)
        e = frames[-1].translation
        np.testing.assert_allclose([e.x, e.y, e.z], x[i], atol=1e-12)


def test_wrenches_and_series_carry_the_recorded_values(live):
    _, received, run, _, _ = live
    for field, topic in WRENCH_TOPICS.items():
        w = run.get(field, 6)
        for i, payload in _rows(run, received[topic]):
            m = json.loads(payload)
            assert m["frame_id"] == "world" and m["point"] == "E"
            got = [m["force"][k] for k in "xyz"] + [m["torque"][k] for k in "xyz"]
            np.testing.assert_allclose(got, w[i], atol=1e-12)
    for field in ("x", "x_d"):
        v = run.get(field, 3)
        for i, payload in _rows(run, received[f"/series/{field}"]):
            np.testing.assert_allclose(json.loads(payload)["value"], v[i], atol=1e-12)


def _schema(channel: dict):
    """The protobuf schema of an advertised channel, as ``decode_protobuf`` reads it."""
    from types import SimpleNamespace

    return SimpleNamespace(name=channel["schemaName"], data=base64.b64decode(channel["schema"]))


def test_without_a_subscriber_the_stream_builds_no_message():
    loop = ControlLoop(LoopConfig(simulation=ideal_config()))
    with FoxgloveStream(loop, port=0) as stream:
        deadline = time.monotonic() + GIVE_UP_S
        while stream.seen < 20:  # the stream thread took 20 snapshots
            assert time.monotonic() < deadline
            loop.run_ticks(10)
            time.sleep(0.001)
        assert stream.sent == dict.fromkeys(stream.sent, 0)


def test_the_command_prints_the_stream_address_and_streams_beside_the_dashboard(monkeypatch,
                                                                              capsys):
    import re

    from app.dashboard import server

    seen = {}

    def watch_instead_of_waiting(open_seconds=None):
        url = re.search(r"Foxglove stream: (ws://\S+)", capsys.readouterr().out).group(1)
        seen.update(asyncio.run(_watch(url, {"/tf", "/joint_states"}))[1])

    monkeypatch.setattr(server, "wait_until_interrupted", watch_instead_of_waiting)
    assert main(["--port", "0", "--foxglove", "0", "--no-realtime"]) == 0
    assert len(seen["/tf"]) > 1 and len(seen["/joint_states"]) > 1


# ----------------------------------------------------------------- refusals
@pytest.mark.parametrize("port, message", [("abc", "not an integer port: 'abc'"),
                                           ("70000", "port must be in 0..65535, got 70000")])
def test_a_bad_foxglove_port_is_refused_with_a_clear_message(port, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--foxglove", port])
    assert exit_.value.code == 2
    assert f"--foxglove: {message}" in capsys.readouterr().err


def test_the_dashboards_own_port_is_refused_for_foxglove(capsys):
    assert main(["--port", "8123", "--foxglove", "8123", "--no-realtime"]) == 2
    assert "8123" in capsys.readouterr().err


def test_a_port_in_use_is_refused_with_the_address():
    loop = ControlLoop(LoopConfig(simulation=ideal_config()))
    with FoxgloveStream(loop, port=0) as first:
        with pytest.raises(RefusedCommand, match=f"127.0.0.1:{first.port}"):
            FoxgloveStream(loop, port=first.port).start()


def test_a_rate_that_does_not_divide_the_snapshot_rate_is_refused():
    with pytest.raises(InvalidParameter, match="transforms_hz must divide the 100 Hz"):
        StreamRates(transforms_hz=30.0)
    with pytest.raises(InvalidParameter, match="series_hz"):
        StreamRates(series_hz=200.0)
    with pytest.raises(InvalidParameter, match="Foxglove port"):
        FoxgloveStream(None, port=-1)


# ------------------------------------------------- beyond loopback (no token)
def test_beyond_loopback_the_stream_is_refused_without_the_opt_in():
    with pytest.raises(RefusedCommand, match="no token or authentication.*--foxglove-public"):
        FoxgloveStream(None, host="0.0.0.0", port=0)
    with pytest.raises(RefusedCommand, match="on 192.0.2.7"):
        FoxgloveStream(None, host="192.0.2.7", port=0)


def test_the_command_refuses_foxglove_beyond_loopback_before_starting_anything(monkeypatch,
                                                                              capsys):
    def no_start(self):
        raise AssertionError("the loop started before the refusal")

    monkeypatch.setattr(ControlLoop, "start", no_start)
    assert main(["--host", "0.0.0.0", "--port", "0", "--foxglove", "0", "--no-realtime"]) == 2
    err = capsys.readouterr().err
    assert "refusing to stream to Foxglove on 0.0.0.0" in err and "--foxglove-public" in err


def test_with_the_opt_in_the_command_streams_beyond_loopback(monkeypatch, capsys):
    import re

    from app.dashboard import server

    seen = {}

    def watch_instead_of_waiting(open_seconds=None):
        out = capsys.readouterr().out
        url = re.search(r"Foxglove stream: (ws://\S+)", out).group(1)
        seen.update(asyncio.run(_watch(url, {"/tf"}))[1])

    monkeypatch.setattr(server, "wait_until_interrupted", watch_instead_of_waiting)
    bound = {}
    start_server = foxglove.start_server

    def spy(**kwargs):
        bound["host"] = kwargs["host"]
        return start_server(**kwargs)

    monkeypatch.setattr(foxglove, "start_server", spy)
    assert main(["--host", "0.0.0.0", "--port", "0", "--foxglove", "0", "--foxglove-public",
                 "--no-realtime"]) == 0
    assert bound["host"] == "0.0.0.0" and len(seen["/tf"]) > 1


def test_the_opt_in_without_a_stream_is_refused(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--foxglove-public", "--no-realtime"])
    assert exit_.value.code == 2
    assert "--foxglove-public applies with --foxglove only" in capsys.readouterr().err
