"""Hostile input over the real websocket, the way a malicious browser would send it.

The real ``Dashboard`` and ``ControlLoop`` (its 1 kHz thread running) serve on
a free localhost port; the test connects raw websocket clients speaking
viser 1.1's wire format:

* client -> server: one msgpack map per binary frame, ``{"type": <message
  class name>, <fields>...}``, e.g. ``{"type": "GuiUpdateMessage", "uuid":
  ..., "updates": {"value": ...}}`` (``viser.infra._messages.Message.deserialize``);
* server -> client: ``[u64 raw size][u64 compressed size][zstd(msgpack
  {"messages": [...]})][binary buffers]`` (``viser.infra._infra._message_producer``);
* the subprotocol ``viser-v<version>`` (other versions are rejected), and a
  first ``ViewerCameraMessage``, after which viser counts the client as
  connected and runs GUI callbacks for it (a browser sends one at once).

Widget uuids are read from the server's own stream (``Gui*Message`` with the
label), as a browser would. Each hostile message must be refused: the loop's
admittance (the very object) unchanged, the widget back at its value, a red
notification where the dashboard shows one, the server still serving a
well-behaved client, and the loop still ticking.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

msgspec = pytest.importorskip("msgspec")
zstandard = pytest.importorskip("zstandard")
viser = pytest.importorskip("viser")
from websockets.sync.client import connect  # noqa: E402  (a viser dependency)

from app.dashboard import Dashboard  # noqa: E402
from app.runtime.loop import ControlLoop  # noqa: E402
from tests.held_setter import (hold_after_posting, hold_the_callbacks_read,  # noqa: E402
                               waits_for_the_widgets_lock)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
D_X = "D_d x [N s/m]"
#: What a browser sends first: viser registers the client on its first camera pose.
CAMERA = {
    "type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [1.0, 1.0, 1.0],
    "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 480, "image_width": 640,
    "look_at": [0.0, 0.0, 0.0], "up_direction": [0.0, 0.0, 1.0],
}


def gui_update(uuid, updates) -> dict:
    return {"type": "GuiUpdateMessage", "uuid": uuid, "updates": updates}


def gizmo(position, wxyz=(1.0, 0.0, 0.0, 0.0)) -> dict:
    return {"type": "TransformControlsUpdateMessage", "name": "/drag",
            "wxyz": list(wxyz), "position": list(position)}


class RawClient:
    """A websocket client that speaks viser's wire format and nothing else."""

    def __init__(self, url: str, handshake: bool = True) -> None:
        self.ws = connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                          open_timeout=WAIT_S)
        self.messages: list[dict] = []
        self.closed: str | None = None
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        if handshake:
            self.send(CAMERA)

    def _read(self) -> None:
        dec = zstandard.ZstdDecompressor()
        try:
            while True:
                raw = self.ws.recv()
                size = int.from_bytes(raw[:8], "little")
                compressed = int.from_bytes(raw[8:16], "little")
                inner = msgspec.msgpack.decode(
                    dec.decompress(raw[16:16 + compressed], max_output_size=size))
                with self._lock:
                    self.messages.extend(inner["messages"])
        except Exception as exc:  # the server closed us (or we closed)
            self.closed = f"{type(exc).__name__}: {exc}"

    def send(self, payload) -> None:
        if not isinstance(payload, (bytes, str)):
            payload = msgspec.msgpack.encode(payload)
        self.ws.send(payload)

    def count(self) -> int:
        with self._lock:
            return len(self.messages)

    def since(self, start: int) -> list[dict]:
        with self._lock:
            return list(self.messages[start:])

    def uuid(self, label: str) -> str:
        wait(lambda: any(m.get("props", {}).get("label") == label for m in self.since(0)),
             what=f"widget {label!r} in the stream")
        return next(m["uuid"] for m in self.since(0)
                    if m.get("props", {}).get("label") == label and "uuid" in m)

    def status_uuid(self) -> str:
        """The status line: the markdown widget that shows the control rate
        (markdown travels as ``_markdown`` in props and updates)."""
        def find():
            for m in self.since(0):
                fields = m.get("props") if m["type"] == "GuiMarkdownMessage" else (
                    m.get("updates") if m["type"] == "GuiUpdateMessage" else None)
                if isinstance(fields, dict) and "Hz** control" in str(fields.get("_markdown", "")):
                    return m["uuid"]
            return None

        wait(lambda: find() is not None, what="the status line in the stream")
        return find()

    def notifications(self, start: int = 0) -> list[str]:
        return [f"{m['props']['title']}: {m['props']['body']}" for m in self.since(start)
                if m["type"] == "NotificationShowMessage"]

    def close(self) -> None:
        try:
            self.ws.close()
        except Exception:
            pass


#: Every wait polls for what it checks; this only bounds a failure [s]: 120 s ran out
#: under load average 15-29 (five tests failed at 120.3-120.9 s), as the browser tests' 300 s.
WAIT_S = 300.0


def wait(cond, timeout: float = WAIT_S, what: str = "condition") -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture(scope="module")
def app():
    loop = ControlLoop()
    loop.start()
    dash = Dashboard(loop, host="127.0.0.1", port=0, meshes=False)
    dash.start()
    yield loop, dash
    dash.stop()
    loop.stop()


@pytest.fixture(scope="module")
def url(app):
    return app[1].url.replace("http://", "ws://")


@pytest.fixture(scope="module")
def bystander(url):
    """A well-behaved browser that stays connected through every test."""
    client = RawClient(url)
    client.uuid(D_X)
    yield client
    client.close()


def handled(dash, client: RawClient) -> None:
    """Wait until the server has handled every message ``client`` sent so far.

    viser handles one connection's messages in order, so a harmless arrow-scale
    change sent after them has taken effect only once they were handled: a
    check that a hostile message changed nothing waits for that, not for time.
    """
    field = dash.fields["arrow_scale"]
    value = 1.0 if field.good != 1.0 else 2.0  # [cm/N], a change runs the callback
    client.send(gui_update(client.uuid(field.handle.label), {"value": value}))
    wait(lambda: field.good == value, what="the arrow scale sent after the hostile message")


def assert_still_serving(app, bystander) -> None:
    """The loop ticks, the bystander is connected and still gets scene updates."""
    loop, _ = app
    t0 = loop.snapshot().t
    start = bystander.count()
    wait(lambda: loop.snapshot().t > t0 + 0.05, what="the loop to tick")
    wait(lambda: any(m["type"] == "SetPositionMessage" for m in bystander.since(start)),
         what="scene updates to the bystander")
    assert bystander.closed is None
    assert loop.running and loop.snapshot().fault is None


# ----------------------------------------------------------------------------
# Frames that are not viser messages: the server drops that connection only
# ----------------------------------------------------------------------------

GARBAGE = {
    "garbage bytes": b"\x00\xff\x13garbage\x9a",
    "truncated msgpack": b"\x85\xa4type",
    "text frame": "hello, viser",
    "msgpack list": [1, 2, 3],
    "map without a type": {"uuid": "x", "updates": {"value": 1.0}},
    "unknown message type": {"type": "LaunchMissilesMessage", "target": "moon"},
    "known type, missing fields": {"type": "GuiUpdateMessage"},
    "known type, extra field": {"type": "GuiUpdateMessage", "uuid": "x", "updates": {}, "evil": 1},
    "8 MB of garbage": b"\xc1" * (8 * 1024 * 1024),
}


@pytest.mark.parametrize("name", list(GARBAGE))
def test_a_frame_that_is_no_viser_message_only_costs_the_sender_its_connection(
        app, url, bystander, name):
    loop, dash = app
    before = loop.snapshot().admittance
    hostile = RawClient(url)
    hostile.send(GARBAGE[name])
    wait(lambda: hostile.closed is not None, what="the server to drop the hostile client")
    assert "1011" in hostile.closed  # closed with "internal error" by viser's consumer
    assert loop.snapshot().admittance is before
    assert_still_serving(app, bystander)


# ----------------------------------------------------------------------------
# Well-formed messages with hostile values
# ----------------------------------------------------------------------------

REFUSED = [
    # (widget label, value sent, words of the notification)
    (D_X, float("nan"), "must be finite"),
    (D_X, "nan", "must be finite"),  # viser casts the string with float(): NaN
    (D_X, -5.0, "within"),
    (D_X, 0.0, "within"),
    (D_X, 1e308, "within"),
    (D_X, float("inf"), "must be finite"),
    ("M_d x [kg]", -1.0, "within"),
    ("K_d z [N/m]", 1e9, "within"),
    ("Obstacle height [m]", -3.0, "within"),
    ("Ticks per step", 1e12, "within"),
    ("Force source", "telepathy", "refused"),
    ("Scenario", "the moon", "refused"),
]


@pytest.mark.parametrize("label, value, words", REFUSED, ids=[f"{l}={v!r}" for l, v, _ in REFUSED])
def test_an_out_of_range_gui_value_is_refused_with_a_visible_message(
        app, url, bystander, label, value, words):
    loop, dash = app
    field = dash.fields[next(k for k, f in dash.fields.items() if f.handle.label == label)]
    good = field.good
    before = loop.snapshot()
    hostile = RawClient(url)
    uuid = hostile.uuid(label)
    start = hostile.count()
    hostile.send(gui_update(uuid, {"value": value}))
    wait(lambda: hostile.notifications(start), what="a refusal notification")
    note = hostile.notifications(start)[0]
    assert "refused" in note and words in note, note
    after = loop.snapshot()
    assert after.admittance is before.admittance
    assert after.force_source == before.force_source and after.scenario == before.scenario
    assert after.obstacle_height == before.obstacle_height
    assert field.handle.value == good and field.good == good  # the widget shows the kept value
    # Every browser is told the kept value (the last update of that widget).
    wait(lambda: [m["updates"]["value"] for m in bystander.since(0)
                  if m["type"] == "GuiUpdateMessage" and m["uuid"] == uuid
                  and "value" in m["updates"]][-1:] == [good],
         what="the bystander to see the kept value")
    hostile.close()
    assert_still_serving(app, bystander)


UNCASTABLE = {"a word": "abc", "a list": [1, 2], "a map": {"a": 1}, "nothing": None}


@pytest.mark.parametrize("name", list(UNCASTABLE))
def test_a_value_viser_cannot_cast_changes_nothing(app, url, bystander, name):
    loop, dash = app
    field = dash.fields[D_X]
    before = loop.snapshot().admittance
    hostile = RawClient(url)
    hostile.send(gui_update(hostile.uuid(D_X), {"value": UNCASTABLE[name]}))
    handled(dash, hostile)  # viser drops it in its handler (before the dashboard sees it)
    assert loop.snapshot().admittance is before
    assert field.handle.value == field.good
    hostile.close()
    assert_still_serving(app, bystander)


def _legit_change_reaches_the_loop(app, user: RawClient, value: float) -> None:
    """A real user's edit: ``user``, a well-behaved browser, sends the value.

    Not ``field.handle.value = value`` from this thread: a callback without a
    client is the dashboard's own echo (``app.dashboard.widgets``), and such an
    assignment, made while the last edit's callback is still running (it has
    posted to the loop, so the wait below is over, but not yet checked what
    the widget shows), is put back to that edit's value and taken for an echo.
    """
    loop, _ = app
    user.send(gui_update(user.uuid(D_X), {"value": value}))
    wait(lambda: float(loop.snapshot().admittance.D_d[0]) == value,
         what=f"D_d x = {value} to reach the loop")


INTERNALS = {
    # GuiUpdateMessage "updates" are setattr'd onto viser's handle state: these
    # would wipe the dashboard's callbacks, mark the widget removed, or rename it.
    "update_cb": {"update_cb": []},
    "removed": {"removed": True},
    "props": {"props": 1},
    "value and update_cb": {"value": 300.0, "update_cb": []},
    "sync_cb": {"sync_cb": None},
    "label": {"label": "pwned"},
    "max": {"max": 1e9, "value": 1e6},
    "updates not a map": "value",
}


@pytest.mark.parametrize("name", list(INTERNALS))
def test_an_update_of_anything_but_the_value_is_refused_and_the_widget_keeps_working(
        app, url, bystander, name):
    loop, dash = app
    field = dash.fields[D_X]
    before = loop.snapshot().admittance
    hostile = RawClient(url)
    field_uuid = hostile.uuid(D_X)
    hostile.send(gui_update(field_uuid, INTERNALS[name]))
    handled(dash, hostile)
    assert loop.snapshot().admittance is before
    assert field.handle.label == D_X
    assert not [m for m in bystander.since(0)
                if m["type"] == "GuiRemoveMessage" and m.get("uuid") == field_uuid]
    # The widget still works for the honest user afterwards.
    new = 250.0 + 1.0 + list(INTERNALS).index(name)
    _legit_change_reaches_the_loop(app, bystander, new)
    _legit_change_reaches_the_loop(app, bystander, 250.0)
    hostile.close()
    assert_still_serving(app, bystander)


def test_an_edit_sent_while_the_last_edit_is_still_being_applied_reaches_the_loop(
        app, bystander, monkeypatch):
    """The interleaving once met here: the next value arrives after the last
    edit reached the loop but before its callback finished.  The callback is
    held there (after its setter posted) until the next value has been sent."""
    loop, dash = app
    field = dash.fields[D_X]
    posted, go = hold_after_posting(field, 259.0, monkeypatch, WAIT_S)
    uuid = bystander.uuid(D_X)
    bystander.send(gui_update(uuid, {"value": 259.0}))
    wait(lambda: float(loop.snapshot().admittance.D_d[0]) == 259.0 and posted.is_set(),
         what="D_d x = 259 to reach the loop")
    bystander.send(gui_update(uuid, {"value": 250.0}))
    go.set()
    wait(lambda: float(loop.snapshot().admittance.D_d[0]) == 250.0,
         what="D_d x = 250, sent meanwhile, to reach the loop")
    # The loop can apply the posted value before the callback, right after its
    # setter returns, records it as the widget's good value: wait for that too.
    wait(lambda: field.good == 250.0 and field.handle.value == 250.0,
         what="the widget to keep D_d x = 250 as its good value")


def test_an_edit_sent_as_the_publisher_copies_a_reset_value_into_the_widget_reaches_the_loop(
        app, bystander, monkeypatch):
    """The interleaving that lost an edit: viser has set the widget to the browser's
    value and not yet let its callback read it when the publisher copies the
    loop's value after a reset into the same widget (``Widgets.sync``, forced,
    as after ``Reset``).  The callback's read is held there until that copy is
    done or waits for the widgets' lock; read after the copy, the edit looked
    like the dashboard's own echo and was lost."""
    loop, dash = app
    field = dash.fields[D_X]
    _legit_change_reaches_the_loop(app, bystander, 240.0)  # the value before the reset
    arrived, go = hold_the_callbacks_read(field, 259.0, monkeypatch, WAIT_S)
    bystander.send(gui_update(bystander.uuid(D_X), {"value": 259.0}))
    wait(arrived.is_set, what="viser to set D_d x = 259 and its callback to read it")
    publisher = threading.Thread(target=dash.widgets.sync, args=({D_X: 250.0}, True),
                                 name="the publisher")
    try:
        publisher.start()
        wait(lambda: not publisher.is_alive() or waits_for_the_widgets_lock(publisher, "sync"),
             what="the publisher to copy 250 in or to wait for the widgets' lock")
    finally:
        go.set()
    publisher.join(WAIT_S)
    wait(lambda: float(loop.snapshot().admittance.D_d[0]) == 259.0,
         what="D_d x = 259, sent as the reset value was copied in, to reach the loop")
    # The copy came from a snapshot older than the edit; the next one shows the edit.
    wait(lambda: field.good == 259.0 and field.handle.value == 259.0,
         what="the widget to show the edit")
    _legit_change_reaches_the_loop(app, bystander, 250.0)


def test_a_client_that_skipped_the_handshake_cannot_set_a_widget_behind_the_dashboards_back(
        app, url, bystander):
    loop, dash = app
    field = dash.fields[D_X]
    before = loop.snapshot().admittance
    sneaky = RawClient(url, handshake=False)  # no camera message: viser runs no callbacks for it
    uuid = sneaky.uuid(D_X)
    start = bystander.count()
    sneaky.send(gui_update(uuid, {"value": float("nan")}))
    sneaky.send(CAMERA)  # the handshake, late: from here on its callbacks run ...
    handled(dash, sneaky)  # ... so this change shows the NaN was handled before it
    assert loop.snapshot().admittance is before
    assert field.handle.value == field.good, "the widget shows a value the loop never got"
    shown = [m["updates"].get("value") for m in bystander.since(start)
             if m["type"] == "GuiUpdateMessage" and m["uuid"] == uuid]
    assert not any(isinstance(v, float) and math.isnan(v) for v in shown), shown
    sneaky.close()
    assert_still_serving(app, bystander)


GIZMO = {
    "NaN position": (gizmo([float("nan"), 0.0, 0.0]), "Drag refused"),
    "1000 km away": (gizmo([1e6, 0.0, 0.0]), "Drag refused"),
    "2-vector position": (gizmo([0.4, 0.0]), "refused"),
    "2-vector quaternion": (gizmo([0.4, 0.0, 0.3], wxyz=(1.0, 0.0)), "refused"),
}


@pytest.mark.filterwarnings("ignore:.*does not match annotation")  # viser's own complaint
@pytest.mark.parametrize("name", list(GIZMO))
def test_a_malformed_gizmo_pose_is_refused_and_the_scene_keeps_updating(app, url, bystander, name):
    loop, dash = app
    payload, words = GIZMO[name]
    hostile = RawClient(url)
    hostile.uuid(D_X)  # the scene (and the gizmo) has been sent
    start = hostile.count()
    hostile.send({"type": "TransformControlsDragStartMessage", "name": "/drag"})
    hostile.send(payload)
    wait(lambda: hostile.notifications(start), what="a refusal notification")
    assert words in hostile.notifications(start)[0]
    hostile.send({"type": "TransformControlsDragEndMessage", "name": "/drag"})
    wait(lambda: not loop.snapshot().dragging, what="the drag to be released")
    # The publisher still moves the gizmo with the tool and refreshes the status.
    mark = bystander.count()
    wait(lambda: any(m["type"] == "SetPositionMessage" and m.get("name") == "/drag"
                     for m in bystander.since(mark)), what="the gizmo to follow the tool")
    status = bystander.status_uuid()
    wait(lambda: any(m["type"] == "GuiUpdateMessage" and m["uuid"] == status
                     for m in bystander.since(mark)), what="status line updates")
    assert dash.publish_errors == 0
    hostile.close()
    assert_still_serving(app, bystander)


# ----------------------------------------------------------------------------
# The loop under a barrage
# ----------------------------------------------------------------------------

def test_the_loop_keeps_ticking_while_hostile_messages_arrive(app, url, bystander):
    """Six bursts of hostile messages, each sent until the loop has advanced
    50 ms of simulated time meanwhile (however long a busy machine takes): the
    loop never waits for the barrage, every value message is refused, nothing
    changes.  How much the barrage slows the loop on this machine is printed,
    not judged: on a starved machine the refusals' CPU is the loop's CPU, so
    any rate bound would judge the machine (``vdc-lab bench`` measures rates)."""
    loop, dash = app
    before = loop.snapshot()
    hostile = RawClient(url)
    uuids = {label: hostile.uuid(label) for label in (D_X, "M_d x [kg]", "Force source")}
    bad_values = [gui_update(uuids[D_X], {"value": v}) for v in (float("nan"), -5.0, 1e308, "nan")]
    bad_values += [gui_update(uuids["M_d x [kg]"], {"value": -1.0}),
                   gui_update(uuids["Force source"], {"value": "telepathy"}),
                   gui_update(uuids[D_X], {"update_cb": []}),
                   gizmo([float("nan"), 0.0, 0.0])]
    frames = [v for k, v in GARBAGE.items() if not k.startswith("8 MB")]
    start = hostile.count()
    sent = reconnects = 0
    factors = []
    for _ in range(6):
        t0, w0 = loop.snapshot().t, time.perf_counter()
        k = 0
        while loop.snapshot().t < t0 + 0.05 or k < 10:
            assert time.perf_counter() - w0 < WAIT_S, "the loop stopped during the barrage"
            hostile.send(bad_values[k % len(bad_values)])
            sent += 1
            if k % 10 == 5:  # now and then a frame that costs a connection
                RawClient(url).send(frames[reconnects % len(frames)])
                reconnects += 1
            k += 1
            time.sleep(0.01)
        factors.append((loop.snapshot().t - t0) / (time.perf_counter() - w0))
    # Every value message gets its refusal (a few may be lost with a dropped connection).
    wait(lambda: len(hostile.notifications(start)) >= 0.9 * sent, what="the refusals")
    refused = len(hostile.notifications(start))
    print(f"\nreal-time factor during {sent} hostile messages and {reconnects} dropped "
          f"connections, per burst: {np.round(factors, 2)}; {refused} refusal notifications")
    assert loop.snapshot().admittance is before.admittance
    hostile.close()
    assert_still_serving(app, bystander)


# ----------------------------------------------------------------------------
# Security: who can reach the server
# ----------------------------------------------------------------------------

def _outward_address() -> str | None:
    """This machine's address on its default route (no packet is sent)."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # TEST-NET-1: never routed anywhere
            address = s.getsockname()[0]
    except OSError:
        return None
    return None if address.startswith("127.") else address


def _reachable(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=2.0):
            return True
    except OSError:
        return False


def test_by_default_the_dashboard_is_reachable_from_this_machine_only(app, caplog):
    loop, _ = app
    from app.cli import build_parser

    assert build_parser().parse_args([]).host == "127.0.0.1"
    assert build_parser().parse_args(["serve"]).host == "127.0.0.1"
    with caplog.at_level(logging.WARNING, logger="app.dashboard"):
        dash = Dashboard(loop, port=0, meshes=False)  # the default host
        dash.start()
    try:
        port = dash.server.get_port()
        assert dash.host == "127.0.0.1"
        assert _reachable("127.0.0.1", port)
        outward = _outward_address()
        if outward is not None:
            assert not _reachable(outward, port), f"reachable at {outward}:{port}"
        assert not [r for r in caplog.records if r.levelno >= logging.WARNING]
    finally:
        dash.stop()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_binding_all_interfaces_prints_a_warning():
    """The real command, ``vdc-lab serve --host 0.0.0.0``, in a subprocess."""
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())",
         "serve", "--host", "0.0.0.0", "--port", str(port)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    lines: list[str] = []

    def read(stream) -> None:
        for line in stream:
            lines.append(line)

    readers = [threading.Thread(target=read, args=(s,), daemon=True) for s in (proc.stdout, proc.stderr)]
    for r in readers:
        r.start()
    try:
        wait(lambda: any("vdc-lab dashboard:" in line for line in lines) or proc.poll() is not None,
             what="the dashboard to start")
        assert proc.poll() is None, "".join(lines)
        warning = [line for line in lines if "WARNING" in line and "0.0.0.0" in line]
        assert warning, "".join(lines)
        assert _reachable("127.0.0.1", port)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
