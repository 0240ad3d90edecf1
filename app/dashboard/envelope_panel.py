"""The Stability envelope folder: the measured map with the current point, and why a value was refused.

Contract.  :meth:`EnvelopePanel.show` gets the loop's posted admittance
(the publisher calls it at the plot rate); only when the envelope's
coordinates of it changed does it ask for a new map.  The admittance panel
calls :meth:`EnvelopePanel.refused` with an admittance the loop refused:
when the envelope is what refused it, its reason
(``EnvelopeVerdict.reason``) is shown under the map and the point is
crossed on it, until the posted admittance next changes.  Maps are drawn
(``envelope_image``) on the panel's own thread, never on the 1 kHz
thread, the publisher or viser's event loop; only the newest request is
drawn.  matplotlib draws each D_d slice once (it holds the GIL for about
0.1 s, which the 1 kHz thread feels as late ticks); the points are then
marked with numpy.  Without an envelope covering the axis the folder says so.
:meth:`EnvelopePanel.use` changes the envelope when the loop's law changes.
"""

from __future__ import annotations

import logging
import threading
from typing import Callable

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.envelope import AdmittanceEnvelope

from .envelope_image import MapView, SliceImage, draw_view, map_view, render_slice

log = logging.getLogger(__name__)
MAP_SIZE = (420, 360)  # width, height [px]


def _no_wait() -> None:
    return None


class LatestOnly:
    """A daemon thread running the newest job submitted (pending older ones are dropped)."""

    def __init__(self, name: str) -> None:
        self._cond = threading.Condition()
        self._job: Callable[[], None] | None = None
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Callable[[], None]) -> None:
        with self._cond:
            self._job = job
            self._cond.notify()

    def stop(self, timeout: float = 2.0) -> None:
        with self._cond:
            self._stopped = True
            self._cond.notify()
        self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._job is None and not self._stopped:
                    self._cond.wait()
                if self._stopped:
                    return
                job, self._job = self._job, None
            try:
                job()
            except Exception:  # a bad map must not end the thread
                log.exception("envelope map failed")


def note_markdown(s: MapView) -> str:
    """The text under the map: where the current point is, and the last refusal."""
    D, Lb, La = s.point
    lines = [f"Current {s.slice.axis}: D_d = {D:.4g} N s/m, M_d/D_d = {Lb:.4g} s, "
             f"K_d/D_d = {La:.4g} 1/s: "
             + ("**inside the envelope**" if s.current.accepted
                else f"**outside the envelope**: {s.current.reason}")]
    if s.refused_reason:
        lines.append(f"❌ **Refused** (the old admittance stays): {s.refused_reason}")
    return "  \n".join(lines)


class EnvelopePanel:
    """Builds the "Stability envelope" folder in the current GUI container.

    Args:
        gui: ``server.gui``.
        envelope: the controller's measured envelope (None: none in force).
        params: the loop's admittance at start.
        axis: the axis whose map is shown.
        between_ticks: called before drawing and before sending (``ControlLoop``).
        whose: the law (and arm) the envelope is of, for the note when there is none.
    """

    def __init__(self, gui, envelope: AdmittanceEnvelope | None, params: AdmittanceParameters,
                 axis: str = "z", between_ticks: Callable[[], None] = _no_wait,
                 whose: str = "the controller") -> None:
        self.envelope = envelope
        self.axis = axis
        self.between_ticks = between_ticks
        self.requests = 0  # maps asked for
        self.renders = 0  # maps sent
        self.view: MapView | None = None
        self.rgb: np.ndarray | None = None
        self._slices: dict[int, SliceImage] = {}
        self._lock = threading.Lock()
        self._posted: AdmittanceParameters | None = None
        self._posted_key = None
        self._refused: AdmittanceParameters | None = None
        with gui.add_folder("Stability envelope"):
            width, height = MAP_SIZE
            self.image = gui.add_image(np.full((height, width, 3), 255, np.uint8),
                                       label=f"Measured envelope, {axis} axis", format="png",
                                       visible=False)
            self.note = gui.add_markdown("")
        self._worker = LatestOnly("vdc-envelope-map")
        self.use(envelope, params, whose)

    @property
    def covered(self) -> bool:
        """A measured envelope covers the shown axis."""
        return self.envelope is not None and self.axis in self.envelope.axes

    def use(self, envelope: AdmittanceEnvelope | None, params: AdmittanceParameters,
            whose: str = "the controller") -> None:
        """Show ``envelope`` (``whose``: the law it is the envelope of; None:
        none measured) from now on, with the loop's ``params``: the law changed."""
        with self._lock:  # a map of the old envelope still being drawn is not sent
            self.envelope = envelope
            self._slices = {}  # drawn from the old envelope
            self._posted = self._posted_key = self._refused = None
            self.image.visible = self.covered
            if not self.covered:
                self.note.content = (
                    f"No measured envelope of {whose} covers {self.axis} (`assets/envelope*.json`, "
                    "made by `vdc-lab sweep envelope [--robot NAME]`; a map of an arm is of "
                    "that arm only): its hand-set limits apply.")
                return
            self.note.content = "Drawing the map..."
        self.show(params)

    def _key(self, params: AdmittanceParameters) -> tuple:
        """What the envelope sees of ``params``: its coordinates on every axis it judges."""
        return tuple(self.envelope.axes[a].ratios(params) for a in self.envelope.covers)

    def show(self, params: AdmittanceParameters) -> None:
        """The loop's posted admittance: redraw if the envelope's view of it changed."""
        if not self.covered:
            return
        key = self._key(params)
        with self._lock:
            if key == self._posted_key:
                return
            self._posted, self._posted_key, self._refused = params, key, None
            self._request(lambda: self._draw(params, None))

    def refused(self, params: AdmittanceParameters) -> None:
        """The loop refused ``params``: show the envelope's reason, if it is what refused it."""
        if not self.covered or self.envelope.verdict(params).accepted:
            return
        with self._lock:
            self._refused = params
            posted = self._posted
            self._request(lambda: self._draw(posted, params))

    def _request(self, job: Callable[[], None]) -> None:
        self.requests += 1
        self._worker.submit(job)

    def slice_image(self, index: int) -> SliceImage | None:
        """The drawn D_d slice ``index``, if it was drawn."""
        return self._slices.get(index)

    def _draw(self, params: AdmittanceParameters, refused: AdmittanceParameters | None) -> None:
        envelope, slices = self.envelope, self._slices
        if envelope is None:
            return  # the law changed to one without an envelope since this was asked
        view = map_view(envelope.map_data(params, self.axis),
                        None if refused is None else envelope.map_data(refused, self.axis))
        image = slices.get(view.slice.index)
        if image is None:
            self.between_ticks()
            image = slices[view.slice.index] = render_slice(view.slice, *MAP_SIZE)
        rgb = draw_view(image, view)
        self.between_ticks()
        with self._lock:
            if self.envelope is not envelope:
                return  # the law changed while this was drawn
            self.image.image = rgb
            self.note.content = note_markdown(view)
            self.view, self.rgb = view, rgb
            self.renders += 1

    def stop(self) -> None:
        """End the drawing thread."""
        self._worker.stop()


__all__ = ["EnvelopePanel", "LatestOnly", "note_markdown"]
