"""The one place that touches viser's internals: a guard on incoming browser messages.

viser has no public hook in front of its message dispatch, and viser 1.1
trusts the browser (``tests/e2e/test_hostile_input.py``):

* it ``setattr``s every key of a ``GuiUpdateMessage``'s ``updates`` onto the
  widget's internal state (``{"update_cb": []}`` unhooks a slider from the
  dashboard for every user, ``{"removed": true}`` kills it);
* it applies and broadcasts values from a client that has not sent its first
  camera pose, without running any callback (nothing validates them);
* it stores a gizmo pose of the wrong length, after which every
  ``gizmo.position`` assignment raises (the publisher would stop).

The real client only ever sends ``{"value": ...}`` and well-formed poses, so
:func:`install_message_guard` refuses everything else before viser sees it.

Contract: :func:`check_viser_version` raises :class:`UnsupportedViser`,
naming the supported range, on any viser outside :data:`SUPPORTED_VISER`;
both functions below call it first.  Nothing else in vdc-lab may use a
private attribute of viser.
"""

from __future__ import annotations

import asyncio
from typing import Any, Callable

from controller.errors import VdcError

#: The viser versions this module was written and tested for: [low, high).
SUPPORTED_VISER = ((1, 1, 0), (1, 2, 0))


class UnsupportedViser(VdcError, RuntimeError):
    """The installed viser is outside :data:`SUPPORTED_VISER`."""


def _version_tuple(text: str) -> tuple[int, ...]:
    parts = []
    for piece in text.split(".")[:3]:
        digits = "".join(c for c in piece if c.isdigit()) if not piece.isdigit() else piece
        if not digits:
            break
        parts.append(int(digits))
    return tuple(parts)


def check_viser_version(version: str | None = None) -> str:
    """Return viser's version if it is in :data:`SUPPORTED_VISER`, else raise.

    Args:
        version: the version to check (default: the installed viser's).
    """
    if version is None:
        import viser

        version = str(viser.__version__)
    low, high = SUPPORTED_VISER
    v = _version_tuple(version)
    if not (low <= v < high):
        lo, hi = ".".join(map(str, low)), ".".join(map(str, high))
        raise UnsupportedViser(
            f"viser {version} is not supported: the dashboard's message guard "
            f"(app/dashboard/_viser_guard.py) was written for viser >= {lo}, < {hi}; "
            f"install a viser in that range (uv sync) or port the guard")
    return version


def _numbers(value: Any, n: int) -> bool:
    """``value`` is a sequence of ``n`` real numbers (NaN allowed: refused later, visibly)."""
    return (isinstance(value, (list, tuple)) and len(value) == n
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value))


def refusal_reason(message, client_id, registered_clients) -> str | None:
    """Why ``message`` from ``client_id`` must not reach viser, or None when it may.

    Args:
        message: a decoded viser message from a client.
        client_id: the sender.
        registered_clients: ids of the clients that sent their first camera pose.
    """
    from viser import _messages as vmsg

    if isinstance(message, vmsg.GuiUpdateMessage):
        updates = message.updates
        if not (isinstance(message.uuid, str) and isinstance(updates, dict)
                and list(updates) == ["value"]):
            return "only a widget's value can be changed"
        if client_id not in registered_clients:
            return "GUI input before the client's first camera pose"
    elif isinstance(message, vmsg.TransformControlsUpdateMessage):
        if not (_numbers(message.position, 3) and _numbers(message.wxyz, 4)):
            return "a gizmo pose needs 3 position and 4 quaternion numbers"
    return None


def install_message_guard(server, refuse: Callable[[Any, str, str], None]) -> None:
    """Put the guard in front of ``server``'s dispatch of client messages.

    Args:
        server: a started ``viser.ViserServer``.
        refuse: ``refuse(client_handle_or_None, title, body)`` is called for
            every refused message (the dashboard notifies and shows it).
    """
    check_viser_version()
    websock = server._websock_server  # no public hook (module docstring)
    dispatch = websock._handle_incoming_message

    async def guarded(client_id, message) -> None:
        clients = server.get_clients()
        reason = refusal_reason(message, client_id, clients)
        if reason is None:
            await dispatch(client_id, message)
            return
        refuse(clients.get(client_id), "Malformed message refused",
               f"{type(message).__name__}: {reason}")

    websock._handle_incoming_message = guarded


def dispatch_client_message(server, client_id: int, message, timeout: float = 5.0) -> None:
    """Handle ``message`` as if client ``client_id`` had sent it over the
    websocket (the guard, then viser's dispatch, on viser's event loop); for
    tests that drive the dashboard without a browser.  Blocks until done."""
    check_viser_version()
    future = asyncio.run_coroutine_threadsafe(
        server._websock_server._handle_incoming_message(client_id, message), server._event_loop)
    future.result(timeout=timeout)


__all__ = ["SUPPORTED_VISER", "UnsupportedViser", "check_viser_version",
           "dispatch_client_message", "install_message_guard"]
