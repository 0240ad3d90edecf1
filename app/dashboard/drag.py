"""Drag to push: the gizmo at the tool, and the human wrench it commands.

Contract: while some browser drags the gizmo, its position is the loop's
drag target (``ControlLoop.set_drag_target``: a spring between the gizmo
and {E} pushes the arm); when the last browser lets go, or sends a pose the
loop refuses, the target is released (the force ramps down) and the gizmo
returns to the tool.  While nobody drags, the gizmo rides on the tool.
"""

from __future__ import annotations

import logging

import numpy as np

from controller.errors import VdcError

log = logging.getLogger(__name__)


class Drag:
    """The ``/drag`` gizmo of one scene.

    Args:
        server: the viser server.
        loop: the control loop (``set_drag_target``, ``snapshot``).
        refuse: ``refuse(client, title, body)`` for refused poses.
        home: the tool position to start at [m].
    """

    def __init__(self, server, loop, refuse, home: np.ndarray) -> None:
        self.loop = loop
        self.refuse = refuse
        self._clients: set = set()
        self.gizmo = server.scene.add_transform_controls(
            "/drag", scale=0.12, disable_rotations=True, depth_test=False,
            position=tuple(np.asarray(home, float)))
        self.gizmo.on_update(self._on_gizmo)

    @property
    def active(self) -> bool:
        """Some browser is dragging."""
        return bool(self._clients)

    def follow(self, tool_position: np.ndarray) -> None:
        """Put the gizmo on the tool unless somebody drags it."""
        if not self._clients:
            self.gizmo.position = tool_position

    async def _on_gizmo(self, event) -> None:
        """Gizmo events, in order on viser's event loop (no awaits: atomic)."""
        client = event.client_id
        try:
            if event.phase == "end":
                self._end(client)
                return
            self.loop.set_drag_target(np.asarray(event.target.position, dtype=float))
            self._clients.add(client)
        except Exception as exc:  # VdcError from the loop, or a malformed pose
            if not isinstance(exc, VdcError):
                log.exception("gizmo callback failed")
            self._end(client)  # a refused pose releases: the force ramps down
            self.refuse(event.client, "Drag refused", str(exc))

    def _end(self, client) -> None:
        self._clients.discard(client)
        if self._clients:
            return  # another browser still drags
        self.loop.set_drag_target(None)
        self.gizmo.position = np.asarray(self.loop.snapshot().tool_position, dtype=float)


__all__ = ["Drag"]
