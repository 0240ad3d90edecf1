"""Replay a recorded run in the dashboard's scene: a timeline, play/pause and speed.

Contract: no control loop runs for a replay.  :class:`Replayer` draws the
log's tick at the timeline's time with the live dashboard's own
:class:`~app.dashboard.scene.SceneView` and :class:`~app.dashboard.plots.Plots`
(the arm placed from the logged ``q`` by
:class:`~app.runtime.recording.ArmKinematics`, as the loop places it).
Playing advances the time by ``speed`` × the wall-clock time (0.1× to 4×)
and stops at the end.  Another log is opened from a path on the server's
machine (beyond loopback: only under the recordings folder, ``access``) or
uploaded from the browser; a bad file is refused with a notification and
the current log stays.  A log is drawn on the arm it was recorded on
(``RunLog.robot``): ``vdc-lab replay LOG`` builds its scene for that arm, and
a log of another arm than the scene's is refused with a message naming both.
:func:`replay` is ``vdc-lab replay LOG``; the live dashboard embeds a
:class:`Replayer` too.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable

from controller.errors import InvalidParameter, VdcError
from controller.validation import finite_number

from ._viser_guard import install_message_guard
from .access import OPEN, AccessPolicy, access_policy, replay_path
from .hosting import start_viser, url_for, wait_until_interrupted
from .overlay import build_overlay
from .plot_export import build_export_folder
from .plots import Plots
from app.runtime.recording import ArmKinematics, RunLog, load_log
from .scene import SceneView
from .status import StatusLine
from .styles import legend_markdown
from .widgets import Widgets

log = logging.getLogger(__name__)

SPEED_RANGE = (0.1, 4.0)


class Replayer:
    """The Replay folder (built in the current GUI container) and the playback state.

    Args:
        gui: ``server.gui``.
        scene, plots: where frames are drawn.
        widgets: where the widgets are registered (refusals go through it).
        run: the log to show first (None: nothing until one is opened).
        plot_seconds: the plots' window [s].
        on_open: called after a log was opened (the live dashboard pauses).
        access: limits the path box to the recordings folder, if it names one.
    """

    def __init__(self, gui, scene: SceneView, plots: Plots, widgets: Widgets,
                 run: RunLog | None = None, *, plot_seconds: float = 10.0,
                 on_open: Callable[[RunLog], None] | None = None,
                 access: AccessPolicy = OPEN) -> None:
        self.scene, self.plots, self.widgets = scene, plots, widgets
        self.access = access
        self.plot_seconds = plot_seconds
        self.on_open = on_open
        self.kinematics = ArmKinematics(scene.robot)
        self.run: RunLog | None = None
        self.time = 0.0
        self.speed = 1.0
        self.playing = False
        self._lock = threading.RLock()
        self._drawn = None
        self._plotted = None
        add = widgets.add
        self.title = gui.add_markdown("No log open.")
        where = ("on this machine" if access.recordings_dir is None
                 else f"in {access.recordings_dir}")
        add("replay_path", gui.add_text(f"Log file (.npz) {where}", initial_value=""),
            "", lambda v: v if isinstance(v, str) else "")
        gui.add_button("Open file").on_click(lambda event: self._open_path(event.client))
        self.upload = gui.add_upload_button("Upload a log (.npz)", mime_type="*/*")
        self.upload.on_upload(lambda event: self._open_upload(event.client))
        self.timeline = gui.add_slider("Time [s]", min=0.0, max=1.0, step=0.001, initial_value=0.0)
        add("replay_time", self.timeline, 0.0, self.seek)
        self.play_button = gui.add_button("Play")
        self.play_button.on_click(lambda event: self.toggle_play())
        add("replay_speed", gui.add_slider("Speed [×]", min=SPEED_RANGE[0], max=SPEED_RANGE[1],
                                           step=0.1, initial_value=1.0),
            1.0, self._set_speed)
        self.overlay = build_overlay(gui, widgets, lambda: self.run)
        if run is not None:
            self.show(run)

    def overlay_plots(self) -> list:
        """The overlay's plot handle(s) (for export)."""
        return [self.overlay.plot]

    @property
    def active(self) -> bool:
        """A log is open."""
        return self.run is not None

    # ------------------------------------------------------------ opening
    def show(self, run: RunLog) -> None:
        """Put ``run`` on the timeline at its start, paused (``check_robot`` first)."""
        self.check_robot(run)
        with self._lock:
            self.run = run
            self.playing = False
            self.play_button.label = "Play"
            self.timeline.min, self.timeline.max = run.start, max(run.end, run.start + 1e-3)
            self.time = run.start
            self.widgets.show("replay_time", round(run.start, 3))
            laws = ", ".join(run.controller_names) or "not recorded"
            self.title.content = (f"**Replay** of `{run.name}`: {len(run)} ticks, "
                                  f"{run.start:.3f} to {run.end:.3f} s, controller: {laws}")
            self._drawn = self._plotted = None
        self.scene.redraw_all()
        if self.overlay.second is not None:
            try:
                self.overlay.redraw()
            except VdcError as exc:  # B lacks a field A has: say so, keep A open
                self.widgets.refuse(None, "Overlay refused", str(exc))
        if self.on_open is not None:
            self.on_open(run)

    def close(self) -> None:
        """Forget the log (the live dashboard goes back to the loop)."""
        with self._lock:
            self.run = None
            self.playing = False
            self.play_button.label = "Play"
            self.title.content = "No log open."

    def open(self, source, name: str | None = None) -> RunLog:
        """Load ``source`` (path or bytes) and show it; raises InvalidParameter
        (also for a log of another arm than the scene's)."""
        run = load_log(source, name)
        self.show(run)
        return run

    def check_robot(self, run: RunLog) -> None:
        """Refuse ``run`` unless it was recorded on the arm the scene draws."""
        drawn = self.scene.robot.name
        if run.robot != drawn:
            raise InvalidParameter(
                f"log {run.name} was recorded on the {run.robot}, this scene draws the {drawn}: "
                f"replay it on its own arm with `vdc-lab replay {run.name}`")

    def _open_path(self, client) -> None:
        path = self.widgets["replay_path"].good.strip()
        try:
            if not path:
                raise VdcError("type the path of a log.npz first")
            self.open(replay_path(self.access, path))
        except VdcError as exc:
            self.widgets.refuse(client, "Open refused", str(exc))

    def _open_upload(self, client) -> None:
        upload = self.upload.value
        try:
            self.open(bytes(upload.content), upload.name or "upload")
        except VdcError as exc:
            self.widgets.refuse(client, "Upload refused", str(exc))

    # ----------------------------------------------------------- timeline
    def seek(self, value) -> float:
        """Move the timeline to ``value`` [s] (within the log)."""
        if self.run is None:
            raise VdcError("no log is open")
        t = finite_number(value, "replay time [s]", self.run.start, max(self.run.end, self.run.start + 1e-3))
        with self._lock:
            self.time = t
        return value

    def _set_speed(self, value) -> float:
        self.speed = finite_number(value, "replay speed [×]", *SPEED_RANGE)
        return self.speed

    def toggle_play(self) -> bool:
        """Play or pause (playing from the end restarts). Returns playing."""
        with self._lock:
            if self.run is None:
                return False
            if not self.playing and self.time >= self.run.end:
                self.time = self.run.start
            self.playing = not self.playing
            self.play_button.label = "Pause" if self.playing else "Play"
            return self.playing

    def advance(self, wall_seconds: float) -> None:
        """Playing: move on by ``speed`` × ``wall_seconds``; stop at the end."""
        with self._lock:
            if self.run is None or not self.playing:
                return
            self.time = min(self.time + self.speed * wall_seconds, self.run.end)
            if self.time >= self.run.end:
                self.playing = False
                self.play_button.label = "Play"
            self.widgets.show("replay_time", round(self.time, 3))

    # -------------------------------------------------------------- draw
    def current_frame(self):
        """The frame at the timeline's time (None without a log)."""
        with self._lock:
            if self.run is None:
                return None
            return self.run.frame(self.run.index_at(self.time), self.kinematics)

    def draw(self, plots: bool = True) -> None:
        """Draw the tick at the timeline's time (and the plots up to it)."""
        with self._lock:
            run = self.run
            if run is None:
                return
            i = run.index_at(self.time)
        if (run, i) != self._drawn or self.scene.stale:
            self._drawn = (run, i)
            self.scene.draw(run.frame(i, self.kinematics))
        if plots and (run, i) != self._plotted:
            self._plotted = (run, i)
            self.plots.show(run.history(i, self.plot_seconds))


class ReplayApp:
    """``vdc-lab replay``: a viser server showing one log (module docstring).

    Args:
        run: the log.
        host, port: where to serve (127.0.0.1 keeps it on this machine).
        fps: redraw rate [Hz].
        meshes: load the meshes of the log's arm (``run.robot``).
        access: who may connect (default ``access_policy(host)``).
    """

    def __init__(self, run: RunLog, host: str = "127.0.0.1", port: int = 8080, *,
                 fps: float = 30.0, plot_hz: float = 5.0, meshes: bool = True,
                 access: AccessPolicy | None = None) -> None:
        self.fps = finite_number(fps, "fps", 1.0, 120.0)
        self.plot_hz = finite_number(plot_hz, "plot_hz", 0.5, 30.0)
        self.access = access_policy(host) if access is None else access
        self.server = start_viser(host, port, None, self.access)
        self.url = url_for(host, self.server.get_port(), self.access)
        self.widgets = Widgets()
        install_message_guard(self.server, self.widgets.refuse, self.access.upload_limit,
                              edit_lock=self.widgets.edit_lock)
        gui = self.server.gui
        self.scene = SceneView(self.server, robot=run.robot, meshes=meshes)
        gui.configure_theme(control_width="large", show_share_button=False)
        self.status = StatusLine(gui)
        gui.add_markdown(legend_markdown(self.scene.arrow_scale))
        tabs = gui.add_tab_group()
        with tabs.add_tab("Replay"):
            replay_tab = gui.add_folder("Replay")
        plots_tab = tabs.add_tab("Plots")
        with plots_tab:
            self.plots = Plots(gui, robot=run.robot)
        with replay_tab:
            self.replayer = Replayer(gui, self.scene, self.plots, self.widgets, run,
                                     access=self.access)
        with plots_tab:
            build_export_folder(gui, self._exportable_plots, self.widgets)
        self.scene.frame_camera(self.replayer.current_frame())
        self.replayer.draw()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="vdc-replay", daemon=True)
        self._thread.start()

    def _exportable_plots(self) -> dict:
        handles = [*self.plots.handles.values(), *self.replayer.overlay_plots()]
        return {h.title: h for h in handles}

    def _run(self) -> None:
        period = 1.0 / self.fps
        last = last_plot = time.perf_counter()
        while not self._stop.wait(period):
            now = time.perf_counter()
            try:
                self.replayer.advance(now - last)
                plot = now - last_plot >= 1.0 / self.plot_hz
                self.replayer.draw(plots=plot)
                if plot:
                    last_plot = now
                r = self.replayer
                law = r.run.controller_at(r.run.index_at(r.time)) if r.run is not None else None
                self.status.show(f"replay · t = {r.time:.3f} s · {r.speed:g}× · "
                                 + (f"{law} · " if law else "")
                                 + ("playing" if r.playing else "paused")
                                 + (f"  \n❌ refused: {self.widgets.recent_error()}"
                                    if self.widgets.recent_error() else ""))
            except Exception:  # the replay must outlive a bad frame
                log.exception("replay draw failed")
            last = now

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.server.stop()


def replay(path: str, host: str = "127.0.0.1", port: int = 8080,
           open_seconds: float | None = None, token: str | None = None,
           recordings: str | None = None) -> int:
    """Serve the replay of the log at ``path`` until Ctrl-C (``vdc-lab
    replay``); ``token``, ``recordings``: as ``access.access_policy``."""
    app = ReplayApp(load_log(path), host=host, port=port,
                    access=access_policy(host, token=token, recordings=recordings))
    print(f"vdc-lab replay: {app.url}", flush=True)
    try:
        wait_until_interrupted(open_seconds)
    finally:
        app.stop()
    return 0


__all__ = ["ReplayApp", "Replayer", "SPEED_RANGE", "replay"]
