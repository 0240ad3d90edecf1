"""The dashboard's lifecycle: the viser server, its panels, the publisher thread, ``serve()``.

Threads and data flow::

    ControlLoop (1 kHz thread)  --snapshot()/history()-->  publisher thread (>= 30 Hz)
          ^                                                   |  scene poses, arrows
          |  set_*() commands (never block)                   v  plots, status (10 Hz)
    viser callbacks (event loop)  <--- browser ---  viser server (websocket)

Contract: the dashboard never touches the plant or the controller; it only
posts commands to :class:`app.runtime.loop.ControlLoop` and reads its
snapshots.  It binds 127.0.0.1 unless told otherwise; bound beyond
loopback it needs a token and limits the replay box and uploads
(``access``), and binding every interface logs a warning
(:func:`~app.dashboard.hosting.warn_if_public`).  Malformed browser messages
are refused before viser applies them (``_viser_guard``).
"""

from __future__ import annotations

import logging
import socket
import threading
import time

from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT
from controller.validation import finite_number

from app.choices import DASHBOARD_CONTROLLER, DEFAULT_FORCE_SOURCE, dashboard_rendering

from ._viser_guard import install_message_guard
from .access import AccessPolicy, access_policy, is_loopback_host
from .admittance_panel import AdmittancePanel
from .controller_panel import ControllerPanel
from .bench_panel import BenchPanel
from .controls import Controls
from .drag import Drag
from .envelope_panel import EnvelopePanel
from .hosting import is_public_host, start_viser, url_for, wait_until_interrupted
from .plot_export import build_export_folder
from .plots import Plots
from .push_panel import build_push_panel
from .presets import load_presets, presets_for
from .replay import Replayer
from .scene import SceneView
from .status import StatusLine, status_markdown
from .styles import legend_markdown
from .widgets import Widgets

log = logging.getLogger(__name__)


class Dashboard:
    """viser server showing one :class:`app.runtime.loop.ControlLoop`.

    Args:
        loop: the control loop (started and stopped by its owner).
        host: interface to bind; 127.0.0.1 keeps it on this machine.
        port: TCP port (0 = any free port; viser also moves up from a busy one).
        publish_hz: scene update rate [Hz] (>= 30 recommended).
        plot_hz: plot and status update rate [Hz].
        plot_seconds: time window of the plots [s].
        presets_path: presets file (default ``assets/presets.json``, of which
            the menu lists those the arm's description names, ``presets_for``).
        meshes: load the arm's meshes (False: frames only, for quick tests).
            The arm is the loop's (``loop.sim.robot``).
        switch_interval: Python's thread switch interval [s] set on start
            (None leaves it); a short one bounds how long the publisher and
            viser's threads hold the GIL while the 1 kHz thread waits
            (README, "Real time").
        access: who may connect and what the replay box opens (default
            ``access_policy(host)``: open on loopback, a random token beyond).
    """

    def __init__(self, loop, host: str = "127.0.0.1", port: int = 8080, *,
                 publish_hz: float = 30.0, plot_hz: float = 10.0, plot_seconds: float = 10.0,
                 presets_path: str | None = None, meshes: bool = True,
                 switch_interval: float | None = 5e-4, access: AccessPolicy | None = None) -> None:
        self.loop = loop
        self.access = access_policy(host) if access is None else access
        self.switch_interval = (None if switch_interval is None
                                else finite_number(switch_interval, "switch_interval", 1e-5, 0.1))
        self.host = str(host)
        self.port = int(port)
        self.publish_hz = finite_number(publish_hz, "publish_hz", 1.0, 240.0)
        self.plot_hz = finite_number(plot_hz, "plot_hz", 0.5, 60.0)
        self.plot_seconds = finite_number(plot_seconds, "plot_seconds", 1.0, 120.0)
        #: The arm drawn (``controller.robot.RobotDescription``).
        self.robot = loop.sim.robot
        self.presets = (load_presets(presets_path) if presets_path is not None
                        else presets_for(load_presets(), self.robot))
        self._meshes = bool(meshes)
        self.server = None
        self.widgets = Widgets(on_refused=self._show_status)
        self._publish_lock = threading.Lock()
        # The publisher thread and a direct caller both redraw the plots: one
        # at a time, each on a snapshot read inside, so that the later one never
        # shows an older law or admittance than the earlier one did.
        self._plots_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_snapshot = None
        self._last_plot = 0.0
        self.publish_errors = 0

    # ------------------------------------------------------------ lifecycle
    @property
    def url(self) -> str:
        """Address to open in a browser."""
        return url_for(self.host, self.server.get_port() if self.server is not None else self.port,
                       self.access)

    def start(self) -> None:
        """Start the viser server, build the scene and GUI, start publishing."""
        if self.server is not None:
            return
        self.server = start_viser(self.host, self.port, self.switch_interval, self.access)
        install_message_guard(self.server, self.widgets.refuse, self.access.upload_limit,
                              edit_lock=self.widgets.edit_lock)
        try:
            snap = self.loop.snapshot()
            self._build(snap)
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

    def _build(self, snap) -> None:
        server, gui = self.server, self.server.gui
        self.scene = SceneView(server, snap, robot=self.robot, meshes=self._meshes,
                               between_ticks=self._between_ticks)
        self.drag = Drag(server, self.loop, self.widgets.refuse, snap.tool_position)
        gui.configure_theme(control_width="large", show_share_button=False)
        self.status = StatusLine(gui)
        self.legend = gui.add_markdown(legend_markdown(self.scene.arrow_scale))
        tabs = gui.add_tab_group()
        with tabs.add_tab("Control"):
            self.controller_panel = ControllerPanel(gui, self.loop, self.widgets, snap,
                                              on_law=self._on_law)
            self.controls = Controls(self.loop, self.widgets, self.scene, self.legend, snap)
            self.controls.drag_folder(gui)
            self.admittance = AdmittancePanel(gui, self.loop, self.widgets, self.presets,
                                              snap.admittance,
                                              on_refused=lambda p: self.envelope.refused(p))
            self.envelope = EnvelopePanel(gui, getattr(self.loop, "envelope", None),
                                          snap.admittance, between_ticks=self._between_ticks,
                                          whose=f"{snap.controller} on the {self.robot.name}")
            self.push = build_push_panel(gui, self.loop, self.widgets)
            self.controller_panel.grey_unrendered()
            self.bench = BenchPanel(gui, self.loop, self.widgets, snap)
            self.controls.simulation_folder(gui, snap)
            self.controls.record_folder(gui)
            replay_folder = gui.add_folder("Replay a recording", expand_by_default=False)
            self.controls.view_folder(gui)
        plots_tab = tabs.add_tab("Plots")
        with plots_tab:
            self.plots = Plots(gui, snap.power_flows.keys(), ring=int(self.plot_seconds * 40),
                               between_ticks=self._between_ticks, robot=self.robot)
        with replay_folder:
            self.replayer = Replayer(gui, self.scene, self.plots, self.widgets,
                                     plot_seconds=self.plot_seconds, on_open=self._on_replay,
                                     access=self.access)
            self.live_button = gui.add_button("Back to live", visible=False)
            self.live_button.on_click(lambda event: self.back_to_live())
        with plots_tab:
            build_export_folder(gui, self.exportable_plots, self.widgets)

    def exportable_plots(self) -> dict:
        """Every plot panel by title (the "Export a plot" folder lists them)."""
        handles = [*self.plots.handles.values(), self.push.motion_plot, self.push.frf_plot,
                   *self.replayer.overlay_plots()]
        return {h.title: h for h in handles}

    def _on_law(self, snap) -> None:
        """The loop runs a new law: the envelope map and the refusals are its own."""
        self.envelope.use(getattr(self.loop, "envelope", None), snap.admittance,
                          whose=f"{snap.controller} on the {self.robot.name}")

    def _on_replay(self, run) -> None:
        """A recording was opened: the loop pauses and the scene shows the log."""
        if not self.controls.paused:
            self.controls.toggle_pause()
        self.drag.gizmo.visible = False
        self.live_button.visible = True

    def back_to_live(self) -> None:
        """Leave the replay: the scene shows the (paused) loop again; Resume to go on."""
        self.replayer.close()
        self.drag.gizmo.visible = True
        self.live_button.visible = False
        self._last_snapshot = None
        self.scene.redraw_all()

    def _raise_threads(self) -> None:
        """Viser's threads and ours share the GIL with the control thread:
        they join its real-time class when it has one (``app.runtime.realtime``)."""
        raise_threads = getattr(self.loop, "raise_companion_threads", None)
        if raise_threads is not None:
            raise_threads()

    def _between_ticks(self) -> None:
        """Wait for a gap between control ticks before the next piece of work
        (each piece is well under the gap; ``ControlLoop.wait_between_ticks``)."""
        wait = getattr(self.loop, "wait_between_ticks", None)
        if wait is not None:
            wait()

    def stop(self) -> None:
        """Stop publishing and the server (the loop keeps its own lifecycle)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if hasattr(self, "envelope"):
            self.envelope.stop()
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
                now = time.perf_counter()
                plot = now - self._last_plot >= 1.0 / self.plot_hz
                if self.replayer.active:
                    self.replayer.advance(period)
                    self.replayer.draw(plots=plot)
                else:
                    self.publish()
                if plot:
                    self._last_plot = now
                    self.update_plots()
                if now - last_raise >= 1.0:  # viser starts pool threads on demand
                    last_raise = now
                    self._raise_threads()
            except Exception:  # the publisher must outlive any bad snapshot
                self.publish_errors += 1
                if self.publish_errors <= 5 or self.publish_errors % 100 == 0:
                    log.exception("dashboard publish failed (%d)", self.publish_errors)
            next_t += period
            delay = next_t - time.perf_counter()
            if delay < -period:
                next_t = time.perf_counter()  # fell behind: do not burst
            elif delay > 0:
                self._stop.wait(delay)

    # ------------------------------------------------------- the published
    # Shorthands for the handles that tests and tools look at.
    @property
    def fields(self):
        return self.widgets.fields

    @property
    def arrows(self):
        return self.scene.arrows

    @property
    def gizmo(self):
        return self.drag.gizmo

    @property
    def lambdas(self):
        return self.admittance.lambdas

    @property
    def pause_button(self):
        return self.controls.pause_button

    def publish(self, snap=None) -> None:
        """Copy one snapshot into the scene (called by the publisher thread)."""
        with self._publish_lock:
            snap = snap if snap is not None else self.loop.snapshot()
            if snap is self._last_snapshot and not self.scene.stale:
                return
            self._last_snapshot = snap
            self.plots.sample_power(snap.t, snap.power_flows)
            self.scene.draw(snap, inside_atomic=self.drag.follow)

    def sync_widgets(self, snap) -> None:
        """Copy values changed behind our back (reset, API) into the widgets."""
        force, self.controls.force_sync = self.controls.force_sync, False
        observed = {**self.admittance.observed(snap.admittance), **self.controls.observed(snap),
                    **self.controller_panel.observed(snap), **self.bench.observed(snap)}
        changed = self.widgets.sync(observed, force)
        if force or changed & set(self.admittance.observed(snap.admittance)):
            self.admittance.changed_behind_our_back(snap.admittance)
        self.controls.sync_pause(snap)
        self.controller_panel.follow(snap)

    def _show_status(self, snap=None) -> None:
        if self.server is None or not hasattr(self, "controls"):
            return  # not built yet
        snap = snap if snap is not None else self.loop.snapshot()
        realtime = None
        if getattr(getattr(self.loop, "config", None), "realtime", None) is not None:
            realtime = getattr(self.loop, "realtime_status", None)
        text = status_markdown(snap, paused=self.controls.paused, realtime=realtime,
                               error=self.widgets.recent_error())
        replayer = getattr(self, "replayer", None)
        if replayer is not None and replayer.active:
            text = (f"**Replay** of `{replayer.run.name}` at t = {replayer.time:.3f} s "
                    "(the loop is paused; Back to live to leave)  \n" + text)
        self.status.show(text)

    def update_plots(self) -> None:
        """Resend the plot windows and the status (10-20 Hz)."""
        with self._plots_lock:
            snap = self.loop.snapshot()
            self._between_ticks()
            self.sync_widgets(snap)
            self.envelope.show(snap.admittance)
            self.bench.show(snap)
            self._between_ticks()
            self._show_status(snap)
            if not self.replayer.active:
                self._between_ticks()
                self.plots.show(self.loop.history(self.plot_seconds))
            self._between_ticks()
            self.push.show()


def dashboard_loop_config(realtime: bool = True, rendering: str | None = None,
                          force_source: str = DEFAULT_FORCE_SOURCE,
                          controller: str = DASHBOARD_CONTROLLER, robot: str = DEFAULT_ROBOT):
    """The loop settings of ``vdc-lab`` (and of its browser benchmark) on the
    arm ``robot`` (``controller.robot.ROBOTS``):
    defaults, plus real-time scheduling unless ``realtime`` is False, running
    law ``controller`` (``app.controllers``) with the admittance rendered as
    ``rendering`` (``app.rendering``; the dashboard's defaults,
    ``app.choices.DASHBOARD_*``; None: ``app.choices.dashboard_rendering(robot)``)
    and fed by ``force_source`` at start ("observer", "sensor" or "truth")."""
    from app.runtime.loop import LoopConfig
    from app.runtime.realtime import RealtimeConfig
    from app.simulation import SimulationConfig

    from app.rendering import COMPENSATED_OBSERVER_DEAD_BAND

    if rendering is None:
        rendering = dashboard_rendering(robot)
    # Compensated, the observer's error at rest moves the Gen3 without the band
    # (``app.rendering.COMPENSATED_OBSERVER_DEAD_BAND``, sized on the Gen3 only).
    band = (COMPENSATED_OBSERVER_DEAD_BAND if rendering == "compensated" and robot == "gen3"
            else None)
    return LoopConfig(simulation=SimulationConfig(rendering=rendering, force_source=force_source,
                                                  controller=controller, robot=robot,
                                                  observer_dead_band=band),
                      realtime=RealtimeConfig() if realtime else None)


def serve(host: str = "127.0.0.1", port: int = 8080, *, loop=None, open_seconds: float | None = None,
          realtime: bool = True, rendering: str | None = None,
          force_source: str = DEFAULT_FORCE_SOURCE, token: str | None = None,
          recordings: str | None = None, foxglove_port: int | None = None,
          controller: str = DASHBOARD_CONTROLLER, foxglove_public: bool = False,
          robot: str = DEFAULT_ROBOT) -> int:
    """Run the loop and the dashboard until Ctrl-C (the ``vdc-lab`` command).

    Args:
        host: interface to bind (127.0.0.1 by default; 0.0.0.0 warns).
        port: TCP port.
        loop: an existing ControlLoop (default: a new one, ``dashboard_loop_config``).
        open_seconds: stop after this long (None: run until interrupted).
        realtime: ask for real-time scheduling (``app.runtime.realtime``;
            ignored with ``loop``).
        rendering: ``"paper"`` or ``"compensated"`` (``app.rendering``;
            None: the arm's, ``app.choices.dashboard_rendering``; ignored with ``loop``).
        force_source: what feeds the admittance at start (ignored with
            ``loop``); a compensated loop keeps the F/T sensor apart for its life.
        token, recordings: the token to require and the replay folder
            (``access.access_policy``; by default a random token and
            ``./recordings`` beyond loopback, neither on loopback).
        foxglove_port: also stream the loop to Foxglove on this port
            (``app.foxglove_live``; None: no stream).
        controller: the control law at start (``app.controllers``; ignored with ``loop``).
        foxglove_public: allow the Foxglove stream on a host other than
            loopback (it has no token; ``app.foxglove_live``, "Access").
        robot: the arm (``controller.robot.ROBOTS``; ignored with ``loop``).
    """
    from app.foxglove_live import FoxgloveStream, check_port, check_stream_host
    from app.runtime.loop import ControlLoop

    access = access_policy(host, token=token, recordings=recordings)  # a bad token: before any loop
    if foxglove_port is not None:
        check_port(foxglove_port)
        check_stream_host(host, foxglove_public)  # before any loop starts
        if foxglove_port == port and port != 0:
            raise InvalidParameter(f"--foxglove {foxglove_port} is the dashboard's --port: "
                                   "give Foxglove another port (default 8765)")
    loop = loop or ControlLoop(dashboard_loop_config(realtime, rendering, force_source, controller,
                                                     robot))
    loop.start()
    dashboard = Dashboard(loop, host=host, port=port, access=access)
    stream = None if foxglove_port is None else FoxgloveStream(loop, host=host, port=foxglove_port,
                                                                 public=foxglove_public)
    try:
        if stream is not None:
            if not is_loopback_host(host):
                log.warning("Foxglove stream bound to %s (--foxglove-public): anyone on the "
                            "network can watch the loop; the stream has no token", host or "''")
            stream.start()
            url = "ws" + url_for(host, stream.port)[len("http"):]
            print(f"vdc-lab Foxglove stream: {url} (Foxglove: Open connection, "
                  "Foxglove WebSocket)", flush=True)
        dashboard.start()
        print(f"vdc-lab dashboard: {dashboard.url}", flush=True)
        if is_public_host(host):  # every interface: the URL from elsewhere
            elsewhere = url_for(socket.gethostname(), dashboard.server.get_port(), access)
            print(f"  from another machine: {elsewhere}", flush=True)
        wait_until_interrupted(open_seconds)
    finally:
        dashboard.stop()
        if stream is not None:
            stream.stop()
        loop.stop()
    return 0


__all__ = ["Dashboard", "dashboard_loop_config", "serve"]
