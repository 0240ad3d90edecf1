"""``vdc-lab --foxglove [PORT]``: the running loop streamed live to Foxglove.

Threads and data flow::

    ControlLoop (1 kHz thread)  --recent_snapshots()-->  stream thread "vdc-foxglove"
                                                          |  builds the messages
                                                          v  (app.foxglove_topics)
    Foxglove app  <--- websocket ---  foxglove-sdk's server (its own threads)

Contract: the control thread only publishes its read-only snapshots (every
10th tick, 100 Hz of simulated time); it never serializes or sends. The
stream thread reads every snapshot (``ControlLoop.recent_snapshots`` keeps
the last 0.64 s), and streams each topic group at its rate of
:class:`StreamRates` in simulated time, each group only while a client
subscribes to one of its topics, a snapshot's messages in a gap between two
ticks (``ControlLoop.wait_between_ticks``, waited for at most ``WAIT_S``). The topics and schemas are those
of the MCAP export of the loop's record (``RECORD_FIELDS``); the messages
carry the snapshot's time as log time and stamp.

Access: foxglove-sdk's WebSocket server (``foxglove.start_server``) takes a
bind host and, optionally, a TLS certificate, but no token, password or
per-client check, and the Foxglove WebSocket protocol has no authentication
step; the dashboard's token (``app.dashboard.access``) cannot protect it. So
the stream binds to a loopback address only, unless its owner opts in with
``public=True`` (``vdc-lab --foxglove-public``): then anyone who can reach the
host can watch the loop (watch only: the server offers no publishing,
parameters or services).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass

import numpy as np

from controller.errors import InvalidParameter, RefusedCommand
from controller.validation import finite_number

from app.foxglove_topics import TickChannels, frame_arrays, nanoseconds
from app.hosts import is_loopback_host
from app.runtime.record import CONTROLLER_INDEX, RECORD_FIELDS

log = logging.getLogger(__name__)

#: The loop publishes a snapshot every this many ticks (1 ms each): 100 Hz.
SNAPSHOT_TICKS = 10
#: The Foxglove app's default port for a live connection.
DEFAULT_PORT = 8765
#: The stream thread looks for new snapshots this often [s] (it streams all it finds).
POLL_S = 0.005
#: Longest wait for a gap between two ticks before streaming a snapshot [s].
WAIT_S = 0.002
#: The snapshot attribute holding each streamed record field.
SNAPSHOT_FIELDS = {"t": "t", "q": "q", "dq": "dq", "phi": "phi", "tau_t": "tau_t",
                   "tau_motor": "tau_motor", "f_true": "f_true", "f_sensor": "f_sensor",
                   "f_est": "f_est", "f_human": "f_human", "x": "tool_position", "x_d": "x_d",
                   "contact": "in_contact"}


@dataclass(frozen=True)
class StreamRates:
    """Messages per second of simulated time of each topic group [Hz].

    Each rate divides the snapshot rate, 100 Hz (100, 50, 25, 20, 10, ...).

    Attributes:
        transforms_hz: ``/tf`` (nine frames; a 3D view needs no more).
        joints_hz: ``/joint_states`` and ``/motor_states``.
        wrenches_hz: ``/wrench/<name>``.
        series_hz: ``/series/<field>`` (tool position, desired position, contact).
    """

    transforms_hz: float = 50.0
    joints_hz: float = 100.0
    wrenches_hz: float = 100.0
    series_hz: float = 100.0

    def __post_init__(self) -> None:
        for name in ("transforms_hz", "joints_hz", "wrenches_hz", "series_hz"):
            period_ticks(finite_number(getattr(self, name), name, 0.0, 100.0, low_open=True), name)

    def periods(self) -> dict[str, int]:
        """Ticks between two messages of each group."""
        return {"transforms": period_ticks(self.transforms_hz), "joints": period_ticks(self.joints_hz),
                "wrenches": period_ticks(self.wrenches_hz), "series": period_ticks(self.series_hz)}


def period_ticks(hz: float, name: str = "rate") -> int:
    """Ticks (1 ms) between messages at ``hz``; refused unless a whole number of snapshots."""
    ticks = 1000.0 / hz
    snapshots = round(ticks / SNAPSHOT_TICKS)
    if snapshots < 1 or abs(snapshots * SNAPSHOT_TICKS - ticks) > 1e-6:
        valid = ", ".join(f"{100 / k:g}" for k in (1, 2, 4, 5, 10, 20))
        raise InvalidParameter(f"{name} must divide the 100 Hz snapshot rate ({valid}, ... Hz), "
                               f"got {hz:g}")
    return snapshots * SNAPSHOT_TICKS


def check_port(port) -> int:
    """``port`` if it is a TCP port (0..65535, 0: any free one), else InvalidParameter."""
    if isinstance(port, bool) or not isinstance(port, (int, np.integer)) or not 0 <= port <= 65535:
        raise InvalidParameter(f"Foxglove port must be an integer in 0..65535, got {port!r}")
    return int(port)


def check_stream_host(host: str, public: bool = False) -> None:
    """Refuse a host other than loopback unless ``public`` (module docstring, "Access")."""
    if not is_loopback_host(str(host)) and public is not True:
        raise RefusedCommand(
            f"refusing to stream to Foxglove on {host or 'all interfaces'}: foxglove-sdk's "
            "WebSocket server has no token or authentication, so anyone on the network could "
            "watch the loop. Serve on loopback (--host 127.0.0.1; from another machine: "
            "ssh -L 8765:127.0.0.1:8765 HOST), or pass --foxglove-public to stream there anyway")


def snapshot_row(snap) -> dict[str, np.ndarray]:
    """The record fields of one snapshot (``SNAPSHOT_FIELDS`` and the law), for ``TickChannels``."""
    row = {field: getattr(snap, attr) for field, attr in SNAPSHOT_FIELDS.items()}
    row["controller"] = CONTROLLER_INDEX[snap.controller]  # the record's number for the law
    return row


def snapshot_frames(snap) -> tuple[np.ndarray, np.ndarray]:
    """``/tf``'s translations and quaternions (``frame_names`` order) of one snapshot."""
    poses = np.zeros((len(snap.link_poses) + 1, 4, 4))
    poses[:-1] = snap.link_poses
    poses[-1, :3, :3], poses[-1, :3, 3], poses[-1, 3, 3] = snap.tool_rotation, snap.tool_position, 1.0
    return frame_arrays(poses)


class FoxgloveStream:
    """foxglove-sdk's live server streaming one :class:`ControlLoop`.

    Args:
        loop: the control loop (started and stopped by its owner).
        host: interface to bind (127.0.0.1: this machine only).
        port: TCP port (0: any free one; see :attr:`port`).
        rates: per-topic-group rates (:class:`StreamRates`).
        public: allow a host other than loopback (the stream has no token;
            module docstring).

    Raises:
        RefusedCommand: ``host`` is not loopback and ``public`` is not set.
    """

    def __init__(self, loop, host: str = "127.0.0.1", port: int = DEFAULT_PORT, *,
                 rates: StreamRates | None = None, public: bool = False) -> None:
        check_port(port)
        check_stream_host(host, public)
        self.rates = rates or StreamRates()
        if not isinstance(self.rates, StreamRates):
            raise InvalidParameter(f"rates must be StreamRates, got {type(self.rates).__name__}")
        self.loop, self.host, self._port = loop, str(host), int(port)
        self._periods = self.rates.periods()
        self._server = self._context = None
        self._channels: TickChannels | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._last_snap = None
        self._last_tick = dict.fromkeys(self._periods, -1)
        #: Snapshots the stream thread has taken.
        self.seen = 0
        #: Ticks streamed per group (to at least one subscribed client).
        self.sent = dict.fromkeys(self._periods, 0)
        self.errors = 0

    @property
    def port(self) -> int:
        """The port the server listens on (the requested one until started)."""
        return self._server.port if self._server is not None else self._port

    @property
    def url(self) -> str:
        """``ws://HOST:PORT`` of the server, as bound (Foxglove: "Open connection")."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    @property
    def topics(self) -> list[str]:
        return self._channels.topics() if self._channels is not None else []

    def start(self) -> None:
        """Start the server and the stream thread.

        Raises:
            RefusedCommand: the server cannot listen there (port in use, no
                such interface); the message says which address.
        """
        if self._server is not None:
            return
        import foxglove

        context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name="vdc-lab", host=self.host, port=self._port,
                                                 context=context)
        except Exception as exc:  # foxglove-sdk raises its own RuntimeError subclasses
            raise RefusedCommand(f"cannot stream to Foxglove on {self.host}:{self._port}: {exc} "
                                 "(choose another --foxglove PORT, or 0 for any free port)") from None
        self._context = context  # the server streams the channels of a live context only
        self._channels = TickChannels.open(RECORD_FIELDS, context, robot=self.loop.sim.robot)
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="vdc-foxglove", daemon=True)
        self._thread.start()
        raise_threads = getattr(self.loop, "raise_companion_threads", None)
        if raise_threads is not None:
            raise_threads()  # the stream thread shares the GIL with the control thread
        log.info("Foxglove stream at %s", self.url)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self._server is not None:
            self._server.stop()
            self._server = None
            self._channels = self._context = None

    def __enter__(self) -> "FoxgloveStream":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    # ------------------------------------------------------------ streaming
    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                for snap in self._new_snapshots():
                    self.stream(snap)
                    self.seen += 1
            except Exception:  # the stream must outlive any bad snapshot
                self.errors += 1
                if self.errors <= 5 or self.errors % 100 == 0:
                    log.exception("Foxglove stream failed (%d)", self.errors)
            self._stop.wait(POLL_S)

    def _new_snapshots(self) -> list:
        """Snapshots published since the last call, oldest first (the newest
        alone on the first call, or after falling more than 0.64 s behind)."""
        recent = self.loop.recent_snapshots()
        if not recent or recent[-1] is self._last_snap:
            return []
        new = []
        for snap in reversed(recent):
            if snap is self._last_snap:
                break
            new.append(snap)
        else:
            if self._last_snap is None:
                new = new[:1]
        self._last_snap = recent[-1]
        return new[::-1]

    def stream(self, snap) -> None:
        """Send the groups due at ``snap``'s tick (each tick once, per group)."""
        channels = self._channels
        if channels is None:
            return
        tick = int(round(snap.t * 1000.0))
        due = []
        for group, period in self._periods.items():
            if tick < self._last_tick[group]:
                self._last_tick[group] = -1  # the loop was reset: time restarts
            if tick % period == 0 and tick > self._last_tick[group]:
                self._last_tick[group] = tick
                due.append(group)
        groups = channels.groups()
        due = [g for g in due if any(c.has_sinks() for c in groups[g])]  # a client listens
        if not due:
            return
        ns, row = nanoseconds(snap.t), snapshot_row(snap)
        between_ticks = getattr(self.loop, "wait_between_ticks", None)
        if between_ticks is not None:
            # All groups of one snapshot take ~0.2 ms, one gap between ticks; a
            # loop that leaves no gap (running late) is not waited for long.
            between_ticks(timeout=WAIT_S)
        for group in due:
            if group == "transforms":
                channels.log_transforms(ns, *snapshot_frames(snap))
            elif group == "joints":
                channels.log_joint_states(ns, row)
            elif group == "wrenches":
                channels.log_wrenches(ns, row)
            else:
                channels.log_series(ns, row)
            self.sent[group] += 1


__all__ = ["DEFAULT_PORT", "FoxgloveStream", "check_port", "check_stream_host", "SNAPSHOT_FIELDS", "StreamRates", "period_ticks",
           "snapshot_frames", "snapshot_row"]
