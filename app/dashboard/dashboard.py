"""The browser dashboard: the live Gen3, wrench arrows, drag to push, admittance controls.

Threads and data flow::

    ControlLoop (1 kHz thread)  --snapshot()/history()-->  publisher thread (>= 30 Hz)
          ^                                                   |  scene poses, arrows
          |  set_*() commands (never block)                   v  plots, status (10 Hz)
    viser callbacks (event loop)  <--- browser ---  viser server (websocket)

The dashboard never touches the plant or the controller: it only posts
commands to :class:`app.runtime.loop.ControlLoop` and reads its snapshots.

Widget state.  Each input widget keeps the last value the loop accepted
(its *good* value).  A callback whose widget already shows the good value is
an echo of our own assignment (viser runs update callbacks on assignment
too) and does nothing.  Anything else is validated; refused input is
reverted to the good value and reported with a notification and in the
status line.  Values changed behind the dashboard's back (reset, another
program) are copied from the snapshot into the widgets, except values we
sent ourselves and the loop has not applied yet, so a slider never jumps
under the user's hand.  viser shares GUI handles between all browsers, so
every browser shows the same values.
"""

from __future__ import annotations

import collections
import json
import logging
import math
import os
import sys
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter, VdcError
from controller.model import GEN3_JOINT_STIFFNESS

from app.paths import asset_path

from .scene import ANCHOR_LINKS, load_gen3_visuals

log = logging.getLogger(__name__)

PRESETS_PATH = str(asset_path("presets.json"))

#: Arrow colours (RGB 0-255) and their legend names; none of them is a
#: frame-axis colour (red, green, blue) or the x_d yellow.
ARROW_STYLE = {
    "est": ((245, 130, 0), "estimated force (observer)"),
    "true": ((175, 40, 200), "true force (ground truth)"),
    "sensor": ((0, 170, 170), "F/T sensor"),
    "human": ((70, 70, 70), "human (drag spring)"),
}
#: Default arrow scale [m/N]: 1 cm per newton.
DEFAULT_ARROW_SCALE = 0.01
_MIN_ARROW_LENGTH = 0.002  # [m] shorter arrows are hidden (no direction to draw)
#: Sideways shift [m] of the arrows at {E} (see ``_side``): estimate and
#: truth side by side instead of one hiding the other.
ARROW_OFFSET = {"est": 0.006, "true": -0.006, "sensor": 0.018, "human": 0.0}


def _side(f: np.ndarray) -> np.ndarray:
    """A unit vector across ``f``: horizontal where possible (world x for vertical forces)."""
    s = np.array([f[1], -f[0], 0.0])  # f x z_world
    n = math.hypot(s[0], s[1])
    if n < 1e-6 * (abs(f[2]) + 1e-12):
        return np.array([1.0, 0.0, 0.0])
    return s / n

FORCE_SOURCE_LABELS = {
    "observer": "observer (estimate)",
    "sensor": "F/T sensor",
    "truth": "ground truth",
}
SCENARIO_LABELS = {
    "free_drag": "free drag",
    "trajectory": "trajectory with obstacle",
}
_CUSTOM = "(custom)"


@dataclass(frozen=True)
class ParameterSpec:
    """One admittance widget: a field of AdmittanceParameters and its range.

    Attributes:
        field: ``M_d``, ``D_d``, ``K_d``, ``M_rot``, ``D_rot`` or ``K_rot``.
        axis: 0, 1, 2 for one axis; None sets all three (rotation).
        label: widget label (units in brackets).
        low, high, step: slider range; values outside are refused.
    """

    field: str
    axis: int | None
    label: str
    low: float
    high: float
    step: float


_AXES = "xyz"
_TRANSLATION_RANGES = {
    "M_d": ("[kg]", 0.0, 1000.0, 0.5),
    "D_d": ("[N s/m]", 1.0, 5000.0, 1.0),
    "K_d": ("[N/m]", 0.0, 20000.0, 10.0),
}
_ROTATION_RANGES = {
    "M_rot": ("M_rot [kg m²]", 0.0, 2.0, 0.01),
    "D_rot": ("D_rot [N m s/rad]", 0.05, 30.0, 0.05),
    "K_rot": ("K_rot [N m/rad]", 0.0, 200.0, 0.5),
    "hold_gain": ("Hold gain [1/s]", 0.0, 50.0, 0.5),
}
PARAMETER_SPECS: tuple[ParameterSpec, ...] = tuple(
    ParameterSpec(name, axis, f"{name} {_AXES[axis]} {unit}", lo, hi, step)
    for name, (unit, lo, hi, step) in _TRANSLATION_RANGES.items()
    for axis in range(3)
) + tuple(
    ParameterSpec(name, None, label, lo, hi, step)
    for name, (label, lo, hi, step) in _ROTATION_RANGES.items()
)
_PARAM_FIELDS = ("M_d", "D_d", "K_d", "M_rot", "D_rot", "K_rot", "hold_gain")
ORIENTATION_LABELS = {
    "hold": "hold (P on orientation)",
    "compliant": "compliant (M_rot, D_rot, K_rot)",
}


@dataclass(frozen=True)
class Preset:
    """A named set of admittance parameters read from ``assets/presets.json``."""

    name: str
    note: str
    params: AdmittanceParameters


def load_presets(path: str | None = None) -> tuple[Preset, ...]:
    """Read the presets file.

    Raises:
        VdcError: the file is missing, not JSON, or a preset is invalid
            (the message names the preset).
    """
    path = path or PRESETS_PATH
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as exc:
        raise InvalidParameter(f"cannot read presets {path}: {exc}") from None
    entries = data.get("presets") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        raise InvalidParameter(f"{path}: expected a non-empty list under 'presets'")
    presets = []
    for entry in entries:
        name = entry.get("name") if isinstance(entry, dict) else None
        if not isinstance(name, str) or not name:
            raise InvalidParameter(f"{path}: every preset needs a name, got {entry!r}")
        try:
            values = {k: np.array(entry[k], dtype=float).reshape(3)
                      for k in _PARAM_FIELDS if k in entry}
            for k in ("M_d", "D_d", "K_d"):
                if k not in values:
                    raise InvalidParameter(f"{k} is missing")
            if "orientation" in entry:
                values["orientation"] = entry["orientation"]
            params = AdmittanceParameters(**values)
        except (TypeError, ValueError) as exc:
            raise InvalidParameter(f"preset {name!r}: {exc}") from None
        presets.append(Preset(name=name, note=str(entry.get("note", "")), params=params))
    names = [p.name for p in presets]
    if len(set(names)) != len(names) or _CUSTOM in names:
        raise InvalidParameter(f"{path}: preset names must be unique, got {names}")
    return tuple(presets)


def parameter_value(params: AdmittanceParameters, spec: ParameterSpec) -> float:
    """The value a widget shows for ``params`` (rotation: the x axis)."""
    return float(np.asarray(getattr(params, spec.field), dtype=float).reshape(3)[spec.axis or 0])


def with_parameter(params: AdmittanceParameters, spec: ParameterSpec, value: float) -> AdmittanceParameters:
    """``params`` with one widget's value changed (validated by AdmittanceParameters)."""
    axes = np.array(getattr(params, spec.field), dtype=float).reshape(3)
    if spec.axis is None:
        axes[:] = value
    else:
        axes[spec.axis] = value
    return params.replace(**{spec.field: axes})


def finite_number(value: Any, what: str, low: float | None = None, high: float | None = None) -> float:
    """``value`` as a finite float within [low, high], else VdcError."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidParameter(f"{what} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InvalidParameter(f"{what} must be finite, got {value!r}")
    if (low is not None and x < low) or (high is not None and x > high):
        raise InvalidParameter(f"{what} must be within [{low:g}, {high:g}], got {x:g}")
    return x


def lambda_markdown(params: AdmittanceParameters) -> str:
    """The derived Lambda_a, Lambda_b, Lambda_c (eq. 20) as a markdown table."""
    lam = np.asarray(params.lambdas(), dtype=float)  # rows La, Lb, Lc; x y z then rotation
    mode = params.orientation
    rows = []
    for i, (name, unit) in enumerate((("Λa", "[1/s]"), ("Λb", "[s]"), ("Λc", "[m/(N s)]"))):
        cells = " | ".join(f"{x:.4g}" for x in lam[i, :3])
        rows.append(f"| {name} {unit} | {cells} | {lam[i, 3]:.4g} |")
    return "\n".join([
        "Derived gains (eq. 20): Λa = K_d D_d⁻¹, Λb = M_d D_d⁻¹, Λc = D_d⁻¹; "
        f"rotation ({mode}, x axis shown)",
        "",
        "| | x | y | z | rot |",
        "|---|---|---|---|---|",
        *rows,
    ])


def _swatch(rgb: tuple[int, int, int]) -> str:
    return (
        '<span style="display:inline-block;width:0.8em;height:0.8em;border-radius:2px;'
        f'vertical-align:middle;background:rgb{tuple(rgb)}"></span>'
    )


def legend_markdown(scale: float) -> str:
    """Arrow legend with coloured swatches and the stated scale [m/N]."""
    lines = [f"{_swatch(rgb)} {text}  " for rgb, text in ARROW_STYLE.values()]
    lines.append("Forces on the tool; the arrow heads are at the tool point {E} "
                 f"(side by side, 6 mm apart). Scale: **{scale * 100:g} cm per N**.")
    return "\n".join(lines)


def is_public_host(host: str) -> bool:
    """True when ``host`` binds every interface (reachable from other machines)."""
    return host.strip() in ("0.0.0.0", "", "::", "[::]", "*")


def warn_if_public(host: str) -> bool:
    """Log a warning when ``host`` exposes the dashboard beyond this machine."""
    if is_public_host(host):
        log.warning(
            "dashboard bound to %s (all interfaces): anyone on the network can drive the "
            "simulated robot; there is no authentication. Use --host 127.0.0.1 to keep it local.",
            host or "''",
        )
        return True
    return False


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = ((m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s)
    q = np.array(q)
    return q / np.linalg.norm(q)


class _Field:
    """An input widget, its last accepted value and the values in flight to the loop."""

    def __init__(self, handle, good) -> None:
        self.handle = handle
        self.good = good
        self.sent: collections.deque = collections.deque(maxlen=32)
        self.last_seen = good


def _numbers(value, n: int) -> bool:
    """``value`` is a sequence of ``n`` real numbers (NaN allowed: refused later, visibly)."""
    return (isinstance(value, (list, tuple)) and len(value) == n
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value))


def _same(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        try:
            return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
        except (TypeError, ValueError):
            return False
    return a == b


class Dashboard:
    """viser server showing one :class:`app.runtime.loop.ControlLoop`.

    Args:
        loop: the control loop (started and stopped by its owner).
        host: interface to bind; 127.0.0.1 keeps it on this machine.
        port: TCP port (0 = any free port; viser also moves up from a busy one).
        publish_hz: scene update rate [Hz] (>= 30 recommended).
        plot_hz: plot and status update rate [Hz].
        plot_seconds: time window of the plots [s].
        presets_path: presets file (default ``assets/presets.json``).
        meshes: load the Gen3 meshes (False: frames only, for quick tests).
        switch_interval: Python's thread switch interval [s] set on start
            (None leaves it).  The default 5 ms lets the publisher and viser's
            threads hold the GIL for up to 5 ms while the 1 kHz control thread
            waits; 0.5 ms bounds that stall (measured here: tick p99 5.5 ms ->
            1.9 ms with the dashboard running).
    """

    def __init__(
        self,
        loop,
        host: str = "127.0.0.1",
        port: int = 8080,
        *,
        publish_hz: float = 30.0,
        plot_hz: float = 10.0,
        plot_seconds: float = 10.0,
        presets_path: str | None = None,
        meshes: bool = True,
        switch_interval: float | None = 5e-4,
    ) -> None:
        self.loop = loop
        self.switch_interval = (None if switch_interval is None
                                else finite_number(switch_interval, "switch_interval", 1e-5, 0.1))
        self.host = str(host)
        self.port = int(port)
        self.publish_hz = finite_number(publish_hz, "publish_hz", 1.0, 240.0)
        self.plot_hz = finite_number(plot_hz, "plot_hz", 0.5, 60.0)
        self.plot_seconds = finite_number(plot_seconds, "plot_seconds", 1.0, 120.0)
        self.presets = load_presets(presets_path)
        self._meshes = bool(meshes)
        self.server = None
        self.gizmo = None
        self.arrows: dict[str, Any] = {}
        self.frames: dict[str, Any] = {}
        self.fields: dict[str, _Field] = {}
        self.plots: dict[str, Any] = {}
        self._lock = threading.RLock()  # widget values (callbacks vs publisher)
        self._publish_lock = threading.Lock()
        self._drag_clients: set = set()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_snapshot = None
        self._redraw = False
        self._base_stale = True  # viser replays the last pose to later clients
        self._last_plot = 0.0
        self._last_error: tuple[float, str] | None = None
        self._force_sync = False
        self._trajectory_key = None
        self._power_names: tuple[str, ...] = ()
        self._power_ring: collections.deque = collections.deque(maxlen=int(self.plot_seconds * 40))
        self._arrow_scale = DEFAULT_ARROW_SCALE
        self._show = {"sensor": False, "human": True}
        self._publish_errors = 0
        self._paused = False
        self._seen_paused = False

    # ------------------------------------------------------------ lifecycle
    @property
    def url(self) -> str:
        """Address to open in a browser."""
        port = self.server.get_port() if self.server is not None else self.port
        host = self.host
        if is_public_host(host):
            host = "127.0.0.1"
        if ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{port}"

    def start(self) -> None:
        """Start the viser server, build the scene and GUI, start publishing."""
        if self.server is not None:
            return
        import viser

        warn_if_public(self.host)
        if self.switch_interval is not None and sys.getswitchinterval() > self.switch_interval:
            sys.setswitchinterval(self.switch_interval)
        self.server = viser.ViserServer(host=self.host, port=self.port, verbose=False)
        self._guard_client_messages()
        try:
            snap = self.loop.snapshot()
            self._paused = bool(snap.paused)
            self._seen_paused = self._paused
            self._build_scene(snap)
            self._build_gui(snap)
            self.publish(snap)
            self.update_plots()
        except BaseException:
            self.server.stop()
            self.server = None
            raise
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="vdc-dashboard-publish", daemon=True)
        self._thread.start()
        self._raise_threads()
        log.info("dashboard at %s", self.url)

    def _raise_threads(self) -> None:
        """Viser's threads and ours share the GIL with the control thread:
        they join its real-time class when it has one (``app.realtime``)."""
        raise_threads = getattr(self.loop, "raise_companion_threads", None)
        if raise_threads is not None:
            raise_threads()

    def _between_ticks(self) -> None:
        """Wait for a gap between control ticks before the next piece of work
        (each piece is well under the gap; ``ControlLoop.wait_between_ticks``)."""
        wait = getattr(self.loop, "wait_between_ticks", None)
        if wait is not None:
            wait()

    def _guard_client_messages(self) -> None:
        """Refuse malformed client messages before viser applies them.

        viser 1.1 trusts the browser (``tests/e2e/test_hostile_input.py``): it
        ``setattr``s every key of a ``GuiUpdateMessage``'s ``updates`` onto
        the widget's internal state (``{"update_cb": []}`` unhooks a slider
        from the dashboard for every user, ``{"removed": true}`` kills it);
        it applies and broadcasts values from a client that has not sent its
        first camera pose without running any callback (nothing validates
        them); and it stores a gizmo pose of the wrong length, after which
        every ``gizmo.position`` assignment raises (the publisher stops).
        The real client only ever sends ``{"value": ...}``.
        """
        from viser import _messages as vmsg

        server = self.server
        websock = server._websock_server  # viser has no public hook for this
        dispatch = websock._handle_incoming_message

        async def guarded(client_id, message) -> None:
            reason = None
            if isinstance(message, vmsg.GuiUpdateMessage):
                updates = message.updates
                if not (isinstance(message.uuid, str) and isinstance(updates, dict)
                        and list(updates) == ["value"]):
                    reason = "only a widget's value can be changed"
                elif client_id not in server.get_clients():
                    reason = "GUI input before the client's first camera pose"
            elif isinstance(message, vmsg.TransformControlsUpdateMessage):
                if not (_numbers(message.position, 3) and _numbers(message.wxyz, 4)):
                    reason = "a gizmo pose needs 3 position and 4 quaternion numbers"
            if reason is None:
                await dispatch(client_id, message)
                return
            self._refuse(server.get_clients().get(client_id), "Malformed message refused",
                         f"{type(message).__name__}: {reason}")

        websock._handle_incoming_message = guarded

    def stop(self) -> None:
        """Stop publishing and the server (the loop keeps its own lifecycle)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self.server is not None:
            self.server.stop()
            self.server = None

    def __enter__(self) -> "Dashboard":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def _run(self) -> None:
        period = 1.0 / self.publish_hz
        next_t = time.perf_counter()
        last_raise = next_t
        while not self._stop.is_set():
            try:
                self.publish()
                now = time.perf_counter()
                if now - self._last_plot >= 1.0 / self.plot_hz:
                    self._last_plot = now
                    self.update_plots()
                if now - last_raise >= 1.0:  # viser starts pool threads on demand
                    last_raise = now
                    self._raise_threads()
            except Exception:  # the publisher must outlive any bad snapshot
                self._publish_errors += 1
                if self._publish_errors <= 5 or self._publish_errors % 100 == 0:
                    log.exception("dashboard publish failed (%d)", self._publish_errors)
            next_t += period
            delay = next_t - time.perf_counter()
            if delay < -period:
                next_t = time.perf_counter()  # fell behind: do not burst
            elif delay > 0:
                self._stop.wait(delay)

    # ---------------------------------------------------------------- scene
    def _build_scene(self, snap) -> None:
        scene = self.server.scene
        self.server.initial_camera.position = (0.98, -0.82, 0.62)
        self.server.initial_camera.look_at = (0.24, 0.06, 0.26)
        self.server.initial_camera.up = (0.0, 0.0, 1.0)
        scene.set_up_direction("+z")
        # Shadow maps render the scene again per light: on a software-WebGL
        # browser (no GPU) that competes with the 1 kHz thread for the CPU.
        scene.configure_default_lights(cast_shadow=False)
        scene.add_grid("/floor", width=2.0, height=2.0, cell_size=0.1, section_size=0.5,
                       plane_color=(235, 235, 235), plane_opacity=0.6)
        for name in ANCHOR_LINKS:
            self.frames[name] = scene.add_frame(f"/robot/{name}", show_axes=False)
        if self._meshes:
            for mesh in load_gen3_visuals():
                scene.add_mesh_simple(
                    f"/robot/{mesh.anchor}/{mesh.name}", mesh.vertices, mesh.faces,
                    color=tuple(int(round(255 * c)) for c in mesh.color),
                    flat_shading=False,
                )
        self.tool_frame = scene.add_frame("/tool", axes_length=0.04, axes_radius=0.002,
                                          origin_radius=0.005)
        self.xd_marker = scene.add_icosphere("/x_d", radius=0.012, color=(240, 200, 0))
        self.trajectory = scene.add_line_segments(
            "/trajectory", np.zeros((1, 2, 3)), colors=(240, 200, 0), thickness=0.004, visible=False)
        home = np.asarray(snap.tool_position, float)
        # The obstacle is the plane z = obstacle_height touched by {E}; drawn as
        # the plant's visual slab (app.plant), top face at that height.
        try:
            from app.plant import OBSTACLE_CENTER_XY, OBSTACLE_HALF_SIZE
        except ImportError:  # pragma: no cover - plant without the constants
            OBSTACLE_CENTER_XY, OBSTACLE_HALF_SIZE = (0.45, 0.0), (0.35, 0.35, 0.005)
        self._obstacle_center = np.asarray(OBSTACLE_CENTER_XY, float)
        self._obstacle_size = 2.0 * np.asarray(OBSTACLE_HALF_SIZE, float)
        self.obstacle = scene.add_box(
            "/obstacle", color=(150, 120, 90), dimensions=tuple(self._obstacle_size),
            opacity=0.4, position=(*self._obstacle_center, 0.0), visible=False)
        for key, (rgb, _) in ARROW_STYLE.items():
            self.arrows[key] = scene.add_arrows(
                f"/arrows/{key}", points=np.zeros((1, 2, 3)), colors=rgb,
                shaft_radius=0.005, head_radius=0.013, head_length=0.03, visible=False)
        self.gizmo = scene.add_transform_controls(
            "/drag", scale=0.12, disable_rotations=True, depth_test=False,
            position=tuple(home))
        self.gizmo.on_update(self._on_gizmo)

    def publish(self, snap=None) -> None:
        """Copy one snapshot into the scene (called by the publisher thread)."""
        with self._publish_lock:
            self._publish(snap if snap is not None else self.loop.snapshot())

    def _publish(self, snap) -> None:
        if snap is self._last_snapshot and not self._redraw:
            return
        self._last_snapshot = snap
        self._redraw = False
        poses = [np.asarray(T, dtype=float) for T in snap.link_poses]
        p = np.asarray(snap.tool_position, dtype=float)
        x_d = np.asarray(snap.x_d, dtype=float)
        arrows = {}
        for key, attr in (("est", "f_est"), ("true", "f_true"), ("sensor", "f_sensor"), ("human", "f_human")):
            f = np.asarray(getattr(snap, attr), dtype=float)[:3]
            # The head touches {E}: the force acts on the tool there (a contact
            # from below stays visible under the gripper, a pull trails the tool).
            # Estimate and truth sit side by side, ARROW_OFFSET apart, so that
            # both show when they agree.
            head = p + ARROW_OFFSET.get(key, 0.0) * _side(f)
            tail = head - self._arrow_scale * f
            ok = bool(np.all(np.isfinite(tail))) and float(np.linalg.norm(tail - head)) > _MIN_ARROW_LENGTH
            arrows[key] = (np.stack([tail, head])[None].astype(np.float32), ok and self._show.get(key, True))
        self._sample_power(snap)
        # One atomic group (the browser applies it at once), built in pieces
        # of ~0.1-0.2 ms between control ticks: waiting inside only delays
        # the send.  The base never moves: its pose is sent on redraws only.
        redraw, self._base_stale = self._base_stale, False
        with self.server.atomic():
            for i, (name, T) in enumerate(zip(ANCHOR_LINKS, poses)):
                if i == 0 and not redraw:
                    continue
                if i % 2 == 1:
                    self._between_ticks()
                frame = self.frames[name]
                frame.wxyz = _quat_wxyz(T[:3, :3])
                frame.position = T[:3, 3]
            self._between_ticks()
            self.tool_frame.wxyz = _quat_wxyz(np.asarray(snap.tool_rotation, float))
            self.tool_frame.position = p
            if np.all(np.isfinite(x_d)):
                self.xd_marker.position = x_d
            self._between_ticks()
            for key, (points, visible) in arrows.items():
                handle = self.arrows[key]
                if visible:
                    handle.points = points
                if handle.visible != visible:
                    handle.visible = visible
            if not self._drag_clients:
                # While nobody drags, the gizmo rides on the tool.
                self.gizmo.position = p
        self._between_ticks()
        self._update_trajectory(snap)
        self._update_obstacle(snap)

    def _update_trajectory(self, snap) -> None:
        pts = np.asarray(snap.trajectory_points, dtype=float).reshape(-1, 3)
        key = (pts.shape, float(pts.sum()) if pts.size else 0.0)
        if key == self._trajectory_key:
            return
        self._trajectory_key = key
        if len(pts) >= 2 and np.all(np.isfinite(pts)):
            self.trajectory.points = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)
            self.trajectory.visible = True
        else:
            self.trajectory.visible = False

    def _update_obstacle(self, snap) -> None:
        enabled = bool(snap.obstacle_enabled)
        h = float(snap.obstacle_height)
        visible = enabled and math.isfinite(h)
        if visible:
            position = (*self._obstacle_center, h - self._obstacle_size[2] / 2.0)
            if not np.allclose(self.obstacle.position, position):
                self.obstacle.position = position
            color = (220, 80, 70) if snap.in_contact else (150, 120, 90)
            if tuple(self.obstacle.color) != color:
                self.obstacle.color = color
        if self.obstacle.visible != visible:
            self.obstacle.visible = visible

    # ----------------------------------------------------------------- drag
    async def _on_gizmo(self, event) -> None:
        """Gizmo events, in order on viser's event loop (no awaits: atomic)."""
        client = event.client_id
        try:
            if event.phase == "end":
                self._end_drag(client)
                return
            position = np.asarray(event.target.position, dtype=float)
            self.loop.set_drag_target(position)
            self._drag_clients.add(client)
        except Exception as exc:  # VdcError from the loop, or a malformed pose
            if not isinstance(exc, VdcError):
                log.exception("gizmo callback failed")
            self._end_drag(client)  # a refused pose releases: the force ramps down
            self._refuse(event.client, "Drag refused", str(exc))

    def _end_drag(self, client) -> None:
        self._drag_clients.discard(client)
        if self._drag_clients:
            return  # another browser still drags
        self.loop.set_drag_target(None)
        snap = self.loop.snapshot()
        self.gizmo.position = np.asarray(snap.tool_position, dtype=float)

    # ------------------------------------------------------------------ GUI
    def _build_gui(self, snap) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        # No panel label: the header keeps viser's "Connecting..."/"Connected" state.
        self.status = gui.add_markdown("Starting...")
        self.legend = gui.add_markdown(legend_markdown(self._arrow_scale))
        tabs = gui.add_tab_group()
        with tabs.add_tab("Control"):
            self._build_controls(snap)
        with tabs.add_tab("Plots"):
            self._build_plots(snap)

    def _add_field(self, key: str, handle, good, on_change: Callable) -> _Field:
        field = _Field(handle, good)
        self.fields[key] = field

        async def callback(event) -> None:
            try:
                self._changed(field, event, on_change)
            except Exception as exc:  # a callback must never die silently
                log.exception("GUI callback %s failed", key)
                self._refuse(event.client, "Input error", f"{key}: {exc}")

        handle.on_update(callback)
        return field

    def _changed(self, field: _Field, event, on_change: Callable) -> None:
        with self._lock:
            value = field.handle.value
            if _same(value, field.good):
                return  # echo of our own assignment
            try:
                accepted = on_change(value)
            except VdcError as exc:
                self._set_widget(field, field.good)
                self._refuse(event.client, f"{field.handle.label}: refused", f"{exc} (kept {field.good!r})")
                return
            field.good = accepted
            field.sent.append(accepted)
            if not _same(field.handle.value, accepted):
                self._set_widget(field, accepted)

    def _set_widget(self, field: _Field, value) -> None:
        """Show ``value`` (the callback it triggers sees value == good: a no-op)."""
        field.good = value
        field.handle.value = value

    def _refuse(self, client, title: str, body: str) -> None:
        log.info("refused input: %s: %s", title, body)
        self._last_error = (time.monotonic(), f"{title}: {body}")
        if client is not None:
            try:
                client.add_notification(title, body, color="red", auto_close_seconds=6.0)
            except Exception:  # the client may be gone
                log.debug("notification failed", exc_info=True)
        self._update_status(self.loop.snapshot())

    def _build_controls(self, snap) -> None:
        gui = self.server.gui
        with gui.add_folder("Drag"):
            gui.add_markdown(
                "Drag the gizmo at the tool: a spring between gizmo and {E} pushes the arm "
                "(the human wrench); the controller feels it only through the chosen force source.")
            k0 = float(getattr(getattr(self.loop, "config", None), "drag_stiffness", 400.0))
            self._add_field(
                "drag_stiffness",
                gui.add_slider("Drag spring [N/m]", min=50.0, max=2000.0, step=10.0,
                               initial_value=min(max(k0, 50.0), 2000.0)),
                k0, self._set_drag_stiffness)

        with gui.add_folder("Admittance"):
            names = (_CUSTOM, *(p.name for p in self.presets))
            self.preset = gui.add_dropdown("Preset", names, initial_value=_CUSTOM)
            self.preset_note = gui.add_markdown("")
            self._add_field("preset", self.preset, _CUSTOM, self._apply_preset)
            self.lambdas = gui.add_markdown(lambda_markdown(snap.admittance))
            with gui.add_folder("Translation (world x, y, z)"):
                for spec in PARAMETER_SPECS[:9]:
                    self._add_param_widget(spec, snap.admittance)
            with gui.add_folder("Rotation (all axes)"):
                label = ORIENTATION_LABELS.get(snap.admittance.orientation, ORIENTATION_LABELS["hold"])
                self._add_field(
                    "orientation",
                    gui.add_dropdown("Orientation", tuple(ORIENTATION_LABELS.values()),
                                     initial_value=label),
                    label, self._set_orientation)
                for spec in PARAMETER_SPECS[9:]:
                    self._add_param_widget(spec, snap.admittance)

        with gui.add_folder("Simulation"):
            labels = tuple(FORCE_SOURCE_LABELS.values())
            self._add_field(
                "force_source",
                gui.add_dropdown("Force source", labels,
                                 initial_value=FORCE_SOURCE_LABELS.get(snap.force_source, labels[0])),
                FORCE_SOURCE_LABELS.get(snap.force_source, labels[0]),
                self._set_force_source)
            labels = tuple(SCENARIO_LABELS.values())
            self._add_field(
                "scenario",
                gui.add_dropdown("Scenario", labels,
                                 initial_value=SCENARIO_LABELS.get(snap.scenario, labels[0])),
                SCENARIO_LABELS.get(snap.scenario, labels[0]),
                self._set_scenario)
            self._add_field(
                "obstacle_enabled",
                gui.add_checkbox("Obstacle", initial_value=bool(snap.obstacle_enabled)),
                bool(snap.obstacle_enabled), self._set_obstacle_enabled)
            h0 = float(snap.obstacle_height)
            self._add_field(
                "obstacle_height",
                gui.add_slider("Obstacle height [m]", min=0.0, max=0.6, step=0.005,
                               initial_value=min(max(h0, 0.0), 0.6)),
                h0, self._set_obstacle_height)
            self.pause_button = gui.add_button("Resume" if snap.paused else "Pause", icon=None)
            self.pause_button.on_click(self._on_pause)
            self._add_field(
                "steps", gui.add_number("Ticks per step", initial_value=10, min=1, max=10000, step=1),
                10, self._set_steps)
            gui.add_button("Single step").on_click(self._on_step)
            gui.add_button("Reset", color="red").on_click(self._on_reset)

        with gui.add_folder("Record"):
            limit = float(getattr(getattr(self.loop, "config", None), "record_seconds", 30.0))
            self._record_limit = limit
            self._add_field(
                "record_seconds",
                gui.add_number("Last N seconds", initial_value=min(10.0, limit), min=0.1, max=limit, step=0.1),
                min(10.0, limit), self._set_record_seconds)
            gui.add_button("Record and download (.npz)").on_click(self._on_record)

        with gui.add_folder("View"):
            self._add_field(
                "arrow_scale",
                gui.add_slider("Arrow scale [cm/N]", min=0.1, max=5.0, step=0.1,
                               initial_value=self._arrow_scale * 100),
                self._arrow_scale * 100, self._set_arrow_scale)
            self._add_field(
                "show_sensor", gui.add_checkbox("F/T sensor arrow", initial_value=False),
                False, lambda v: self._set_show("sensor", v))
            self._add_field(
                "show_human", gui.add_checkbox("Human force arrow", initial_value=True),
                True, lambda v: self._set_show("human", v))

    def _add_param_widget(self, spec: ParameterSpec, params: AdmittanceParameters) -> None:
        value = parameter_value(params, spec)
        handle = self.server.gui.add_slider(
            spec.label, min=spec.low, max=spec.high, step=spec.step,
            initial_value=min(max(value, spec.low), spec.high))
        self._add_field(spec.label, handle, value, lambda v, s=spec: self._set_parameter(s, v))

    # Each setter validates, posts to the loop and returns the accepted value,
    # or raises VdcError (then the widget is reverted).
    def _current_params(self) -> AdmittanceParameters:
        """What the widgets show (accepted values), as AdmittanceParameters."""
        base = self.loop.snapshot().admittance
        values = {k: np.array(getattr(base, k), float).reshape(3) for k in _PARAM_FIELDS}
        for spec in PARAMETER_SPECS:
            good = self.fields[spec.label].good
            if spec.axis is None:
                values[spec.field][:] = good
            else:
                values[spec.field][spec.axis] = good
        orientation = {v: k for k, v in ORIENTATION_LABELS.items()}.get(
            self.fields["orientation"].good, base.orientation)
        return base.replace(orientation=orientation, **values)

    def _send_admittance(self, params: AdmittanceParameters) -> None:
        """Post hand-edited parameters; the preset menu then reads "(custom)"."""
        self.loop.set_admittance(params)
        self.lambdas.content = lambda_markdown(params)
        preset = self.fields["preset"]
        if preset.good != _CUSTOM:
            self._set_widget(preset, _CUSTOM)
            self.preset_note.content = ""

    def _set_parameter(self, spec: ParameterSpec, value) -> float:
        x = finite_number(value, spec.label, spec.low, spec.high)
        self._send_admittance(with_parameter(self._current_params(), spec, x))
        return x

    def _set_orientation(self, label) -> str:
        mode = {v: k for k, v in ORIENTATION_LABELS.items()}.get(label)
        if mode is None:
            raise InvalidParameter(f"unknown orientation mode {label!r}")
        self._send_admittance(self._current_params().replace(orientation=mode))
        return label

    def _apply_preset(self, name) -> str:
        if name == _CUSTOM:
            self.preset_note.content = ""
            return name
        preset = next((p for p in self.presets if p.name == name), None)
        if preset is None:
            raise InvalidParameter(f"unknown preset {name!r}")
        for spec in PARAMETER_SPECS:
            v = parameter_value(preset.params, spec)
            if not spec.low <= v <= spec.high:
                raise InvalidParameter(f"preset {name!r}: {spec.label} = {v:g} is outside the slider range")
        self.loop.set_admittance(preset.params)
        for spec in PARAMETER_SPECS:
            field = self.fields[spec.label]
            v = parameter_value(preset.params, spec)
            field.sent.append(v)
            self._set_widget(field, v)
        field = self.fields["orientation"]
        label = ORIENTATION_LABELS[preset.params.orientation]
        field.sent.append(label)
        self._set_widget(field, label)
        self.lambdas.content = lambda_markdown(preset.params)
        self.preset_note.content = preset.note
        return name

    def _set_force_source(self, label) -> str:
        source = {v: k for k, v in FORCE_SOURCE_LABELS.items()}.get(label)
        if source is None:
            raise InvalidParameter(f"unknown force source {label!r}")
        self.loop.set_force_source(source)
        return label

    def _set_scenario(self, label) -> str:
        scenario = {v: k for k, v in SCENARIO_LABELS.items()}.get(label)
        if scenario is None:
            raise InvalidParameter(f"unknown scenario {label!r}")
        self.loop.set_scenario(scenario)
        return label

    def _set_obstacle_enabled(self, value) -> bool:
        if not isinstance(value, (bool, np.bool_)):
            raise InvalidParameter(f"obstacle switch must be true or false, got {value!r}")
        self.loop.set_obstacle(bool(value), self.fields["obstacle_height"].good)
        return bool(value)

    def _set_obstacle_height(self, value) -> float:
        h = finite_number(value, "obstacle height [m]", 0.0, 0.6)
        self.loop.set_obstacle(self.fields["obstacle_enabled"].good, h)
        return h

    def _set_drag_stiffness(self, value) -> float:
        k = finite_number(value, "drag spring [N/m]", 50.0, 2000.0)
        self.loop.set_drag_stiffness(k)
        return k

    def _set_steps(self, value) -> int:
        n = finite_number(value, "ticks per step", 1, 10000)
        if n != int(n):
            raise InvalidParameter(f"ticks per step must be a whole number, got {n:g}")
        return int(n)

    def _set_record_seconds(self, value) -> float:
        return finite_number(value, "record length [s]", 0.1, self._record_limit)

    def _set_arrow_scale(self, value) -> float:
        cm = finite_number(value, "arrow scale [cm/N]", 0.1, 5.0)
        self._arrow_scale = cm / 100.0
        self.legend.content = legend_markdown(self._arrow_scale)
        self._redraw = True  # redraw the arrows now
        return cm

    def _set_show(self, key: str, value) -> bool:
        if not isinstance(value, (bool, np.bool_)):
            raise InvalidParameter(f"switch must be true or false, got {value!r}")
        self._show[key] = bool(value)
        self._redraw = True
        return bool(value)

    # A paused loop publishes no snapshots, so the dashboard keeps its own
    # idea of "paused" and takes the snapshot's only when that changes.
    async def _on_pause(self, event) -> None:
        snap = self.loop.snapshot()
        if self._paused or snap.fault:
            self.loop.resume()  # also leaves the safe hold after a fault
            self._paused = False
        else:
            self.loop.pause()
            self._paused = True
        self.pause_button.label = "Resume" if self._paused else "Pause"
        self._update_status(snap)

    async def _on_step(self, event) -> None:
        try:
            self.loop.single_step(int(self.fields["steps"].good))
        except VdcError as exc:
            self._refuse(event.client, "Single step refused", str(exc))
            return
        self._paused = True
        self.pause_button.label = "Resume"

    async def _on_reset(self, event) -> None:
        self.loop.reset()
        self._force_sync = True

    def _on_record(self, event) -> None:
        # Plain def: compressing the log runs in viser's thread pool.
        seconds = self.fields["record_seconds"].good
        try:
            data = self.loop.record(seconds)
        except VdcError as exc:
            self._refuse(event.client, "Record refused", str(exc))
            return
        name = f"vdc-lab-{time.strftime('%Y%m%d-%H%M%S')}-{seconds:g}s.npz"
        if event.client is not None:
            event.client.send_file_download(name, data, save_immediately=True)

    # ------------------------------------------------- sync from the loop
    def sync_widgets(self, snap) -> None:
        """Copy values changed behind our back (reset, API) into the widgets."""
        adm = snap.admittance
        observed = {spec.label: parameter_value(adm, spec) for spec in PARAMETER_SPECS}
        observed["orientation"] = ORIENTATION_LABELS.get(adm.orientation)
        observed["force_source"] = FORCE_SOURCE_LABELS.get(snap.force_source)
        observed["scenario"] = SCENARIO_LABELS.get(snap.scenario)
        observed["obstacle_enabled"] = bool(snap.obstacle_enabled)
        observed["obstacle_height"] = float(snap.obstacle_height)
        force = self._force_sync
        self._force_sync = False
        changed_params = False
        with self._lock:
            for key, value in observed.items():
                field = self.fields[key]
                if value is None:
                    continue
                if not force and _same(value, field.last_seen):
                    continue
                field.last_seen = value
                if not force and any(_same(value, s) for s in field.sent):
                    continue  # our own command arriving; the widget already shows it
                if not _same(value, field.good):
                    field.sent.clear()
                    self._set_widget(field, value)
                    changed_params |= key == "orientation" or key in {s.label for s in PARAMETER_SPECS}
            if changed_params or force:
                self.lambdas.content = lambda_markdown(adm)
                if self.fields["preset"].good != _CUSTOM:
                    self._set_widget(self.fields["preset"], _CUSTOM)
                    self.preset_note.content = ""
        if bool(snap.paused) != self._seen_paused:
            self._seen_paused = self._paused = bool(snap.paused)
        label = "Resume" if self._paused or snap.fault else "Pause"
        if self.pause_button.label != label:
            self.pause_button.label = label

    # ---------------------------------------------------------------- plots
    def _build_plots(self, snap) -> None:
        gui = self.server.gui
        x = {"x": {"time": False, "auto": True}}
        t0 = np.zeros(2)

        def plot(key: str, title: str, series: list[dict], unit: str) -> None:
            self.plots[key] = gui.add_uplot(
                data=(t0, *[np.zeros(2) for _ in series]),
                series=({"label": "t [s]"}, *series),
                title=title, scales=x, legend={"show": True}, aspect=2.0,
                axes=({"label": "t [s]"}, {"label": unit}),
            )

        est, true = (f"rgb{ARROW_STYLE[k][0]}".replace(" ", "") for k in ("est", "true"))
        for i, axis in enumerate(_AXES):
            plot(f"f{axis}", f"Force {axis}: estimated vs true", [
                {"label": f"f{axis} est", "stroke": est, "width": 1.5},
                {"label": f"f{axis} true", "stroke": true, "width": 1.5, "dash": (6, 4)},
            ], "[N]")
        colors = ("rgb(215,50,40)", "rgb(40,160,60)", "rgb(40,90,220)")
        plot("position", "Tool position vs desired", [
            s for i, axis in enumerate(_AXES) for s in (
                {"label": axis, "stroke": colors[i], "width": 1.5},
                {"label": f"{axis}_d", "stroke": colors[i], "width": 1, "dash": (6, 4)},
            )
        ], "[m]")
        plot("contact", "Contact force z", [{"label": "f_c z", "stroke": "rgb(200,40,40)", "width": 1.5}], "[N]")
        palette = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
        plot("kf", "Adaptation: k_f_hat / k_f (paper)", [
            {"label": f"j{i + 1}", "stroke": palette[i], "width": 1.2} for i in range(7)
        ], "[-]")
        self._power_names = tuple(snap.power_flows.keys())
        plot("power", "Virtual power flows at the cutting points", self._power_series(), "[W]")

    def _power_series(self) -> list[dict]:
        palette = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                   "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
        names = self._power_names or ("(none)",)
        return [{"label": str(n), "stroke": palette[i % len(palette)], "width": 1.2}
                for i, n in enumerate(names)]

    def _sample_power(self, snap) -> None:
        """Power flows from snapshots, for when the loop's history has none."""
        names = tuple(snap.power_flows.keys())
        if names != self._power_names:
            self._power_names = names
            self._power_ring.clear()
            if "power" in self.plots:
                self.plots["power"].series = ({"label": "t [s]"}, *self._power_series())
        values = [float(snap.power_flows[n]) for n in names] or [0.0]
        self._power_ring.append((float(snap.t), values))

    def update_plots(self) -> None:
        """Resend the plot windows and the status (10-20 Hz)."""
        snap = self.loop.snapshot()
        self._between_ticks()
        self.sync_widgets(snap)
        self._between_ticks()
        self._update_status(snap)
        self._between_ticks()
        h = self.loop.history(self.plot_seconds)
        t = np.asarray(h.get("t", ()), dtype=float)
        if len(t) < 2:
            return
        f_est = np.asarray(h["f_est"], float)
        f_true = np.asarray(h["f_true"], float)
        x = np.asarray(h["x"], float)
        x_d = np.asarray(h["x_d"], float)
        for i, axis in enumerate(_AXES):
            self._between_ticks()
            self.plots[f"f{axis}"].data = (t, f_est[:, i], f_true[:, i])
        self._between_ticks()
        self.plots["position"].data = (t, *[c for i in range(3) for c in (x[:, i], x_d[:, i])])
        self._between_ticks()
        self.plots["contact"].data = (t, np.asarray(h["contact_force"], float)[:, 2])
        kf = np.asarray(h["kf_hat"], float) / GEN3_JOINT_STIFFNESS
        self._between_ticks()
        self.plots["kf"].data = (t, *kf.T)
        self._between_ticks()
        power = h.get("power_flows")
        if isinstance(power, np.ndarray) and power.ndim == 2 and power.shape[1] == len(self._power_names):
            self.plots["power"].data = (t, *power.T)
        elif len(self._power_ring) >= 2:
            tp = np.array([r[0] for r in self._power_ring])
            pv = np.array([r[1] for r in self._power_ring])
            self.plots["power"].data = (tp, *pv.T)

    def _update_status(self, snap) -> None:
        parts = [
            f"**{snap.rate_hz:.0f} Hz** control · tick p50 **{snap.tick_p50_us:.0f} µs** / "
            f"p99 **{snap.tick_p99_us:.0f} µs** · real-time factor **{snap.real_time_factor:.2f}** · "
            f"t = {snap.t:.2f} s" + (" · **paused**" if self._paused else ""),
        ]
        missed = getattr(snap, "missed_deadlines", 0)
        if missed:
            parts.append(f"missed deadlines: {missed}")
        rt = getattr(self.loop, "realtime_status", None)
        if rt is not None and self.loop.config.realtime is not None:
            parts.append("scheduling: " + ("real-time" if rt.realtime else "normal priority")
                         + (f" ({rt.reasons[0]})" if rt.reasons else ""))
        if snap.in_contact:
            parts.append("in contact with the obstacle")
        if snap.fault:
            parts.append(f"⛔ **fault: {snap.fault}**: safe damped hold; press Resume to continue")
        for w in snap.warnings[-3:]:
            parts.append(f"⚠️ {w}")
        if self._last_error is not None and time.monotonic() - self._last_error[0] < 15.0:
            parts.append(f"❌ refused: {self._last_error[1]}")
        content = "  \n".join(parts)
        if self.status.content != content:
            self.status.content = content


def serve(host: str = "127.0.0.1", port: int = 8080, *, loop=None, open_seconds: float | None = None,
          realtime: bool = True) -> int:
    """Run the loop and the dashboard until Ctrl-C (the ``vdc-lab`` command).

    Args:
        host: interface to bind (127.0.0.1 by default; 0.0.0.0 warns).
        port: TCP port.
        loop: an existing ControlLoop (default: a new one, ``dashboard_loop_config``).
        open_seconds: stop after this long (None: run until interrupted).
        realtime: ask for real-time scheduling (``app.realtime``; ignored
            with ``loop``).
    """
    from app.runtime.loop import ControlLoop

    loop = loop or ControlLoop(dashboard_loop_config(realtime))
    loop.start()
    dashboard = Dashboard(loop, host=host, port=port)
    try:
        dashboard.start()
        print(f"vdc-lab dashboard: {dashboard.url}", flush=True)
        deadline = None if open_seconds is None else time.monotonic() + open_seconds
        while deadline is None or time.monotonic() < deadline:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        dashboard.stop()
        loop.stop()
    return 0


def dashboard_loop_config(realtime: bool = True):
    """The loop settings of ``vdc-lab`` (and of its browser benchmark):
    defaults, plus real-time scheduling unless ``realtime`` is False."""
    from app.runtime.loop import LoopConfig
    from app.runtime.realtime import RealtimeConfig

    return LoopConfig(realtime=RealtimeConfig() if realtime else None)


__all__ = [
    "ARROW_OFFSET", "ARROW_STYLE", "DEFAULT_ARROW_SCALE", "Dashboard", "dashboard_loop_config", "PARAMETER_SPECS", "ParameterSpec",
    "Preset", "finite_number", "is_public_host", "lambda_markdown", "legend_markdown", "load_presets",
    "parameter_value", "serve", "warn_if_public", "with_parameter",
]
