"""The one place that touches viser's internals: guards on incoming requests and browser messages.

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
:func:`install_message_guard` refuses everything else before viser sees it;
given an upload limit, it also refuses an upload declared larger, or whose
parts add up to more than it declared.  Given ``edit_lock``, it dispatches a
widget's value under the lock that function returns for the widget's handle
(looked up by the message's uuid in viser's registry of input handles): viser
sets the value and then runs the widget's callback, and another thread's
assignment between the two (the dashboard's publisher copying a reset value)
would otherwise be what the callback reads.

viser has no authentication either: :func:`start_guarded_viser` starts a
``ViserServer`` whose websockets server checks every HTTP request and
websocket handshake with a given function before viser's own
``process_request`` (websockets' public hook; viser 1.1 builds the server
inside its background thread with ``websockets.asyncio.server.serve``,
which is wrapped while, and only while, the ``ViserServer`` is constructed).

Contract: :func:`check_viser_version` raises :class:`UnsupportedViser`,
naming the supported range, on any viser outside :data:`SUPPORTED_VISER`;
both functions below call it first.  Nothing else in vdc-lab may use a
private attribute of viser.
"""

from __future__ import annotations

import asyncio
import threading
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


class UploadBudget:
    """Refuses uploads over ``limit`` [bytes]: declared larger, or sending more than declared."""

    def __init__(self, limit: int) -> None:
        self.limit = int(limit)
        self._left: dict[str, int] = {}  # transfer uuid -> bytes it may still send

    def refusal_reason(self, message) -> str | None:
        from viser import _messages as vmsg

        if isinstance(message, vmsg.FileTransferStartUpload):
            size = message.size_bytes
            if not isinstance(size, int) or isinstance(size, bool) or not 0 <= size <= self.limit:
                return (f"an upload of {size!r} bytes is over the {self.limit / 2**20:g} MiB "
                        "limit of a dashboard served beyond this machine")
            self._left[str(message.transfer_uuid)] = size
        elif isinstance(message, vmsg.FileTransferPart):
            left = self._left.get(str(message.transfer_uuid))
            size = len(message.content) if isinstance(message.content, bytes) else None
            if left is None or size is None or size > left:
                return "upload data beyond what the upload declared"
            self._left[str(message.transfer_uuid)] = left - size
            if left == size:
                del self._left[str(message.transfer_uuid)]
        return None


def install_message_guard(server, refuse: Callable[[Any, str, str], None],
                          upload_limit: int | None = None,
                          edit_lock: Callable[[Any], Any] | None = None) -> None:
    """Put the guard in front of ``server``'s dispatch of client messages.

    Args:
        server: a started ``viser.ViserServer``.
        refuse: ``refuse(client_handle_or_None, title, body)`` is called for
            every refused message (the dashboard notifies and shows it).
        upload_limit: the largest upload [bytes] (None: viser's own limits).
        edit_lock: ``edit_lock(handle)``, the lock (a context manager) to hold
            while viser applies a client's value of input ``handle`` and runs
            its callbacks, or None for no lock (module docstring).
    """
    check_viser_version()
    from viser import _messages as vmsg

    websock = server._websock_server  # no public hook (module docstring)
    dispatch = websock._handle_incoming_message
    uploads = None if upload_limit is None else UploadBudget(upload_limit)
    inputs = server.gui._gui_input_handle_from_uuid  # viser's own lookup of a message's widget

    def lock_for(message):
        if edit_lock is None or not isinstance(message, vmsg.GuiUpdateMessage):
            return None
        handle = inputs.get(message.uuid)
        return None if handle is None else edit_lock(handle)

    async def guarded(client_id, message) -> None:
        clients = server.get_clients()
        title, reason = "Malformed message refused", refusal_reason(message, client_id, clients)
        if reason is None and uploads is not None:
            title, reason = "Upload refused", uploads.refusal_reason(message)
        if reason is None:
            lock = lock_for(message)
            if lock is None:
                await dispatch(client_id, message)
            else:
                with lock:
                    await dispatch(client_id, message)
            return
        refuse(clients.get(client_id), title, f"{type(message).__name__}: {reason}")

    websock._handle_incoming_message = guarded


_START_LOCK = threading.Lock()
#: The handler viser 1.1 gives ``websockets.asyncio.server.serve``.
_VISER_HANDLER = "WebsockServer._background_worker.<locals>.ws_handler"


def start_guarded_viser(host: str, port: int, check: Callable[[str, Any], Any]):
    """A started ``viser.ViserServer`` whose every request passes ``check`` first.

    Args:
        host, port: where to listen (as ``viser.ViserServer``).
        check: ``check(path, headers)`` for every HTTP request and websocket
            handshake: None lets viser handle it, else a
            :class:`~app.dashboard.access.Decision` (status, body, headers)
            is sent instead and no websocket is opened.

    Raises:
        UnsupportedViser: viser is outside :data:`SUPPORTED_VISER`, or did not
            start its server the way this guard expects (then it is stopped).
    """
    check_viser_version()
    import viser
    import websockets.asyncio.server as ws_server

    def guarded_request(inner):
        def process_request(connection, request):
            decision = check(request.path, request.headers)
            if decision is None:
                return None if inner is None else inner(connection, request)
            response = connection.respond(decision.status, decision.body)
            for name, value in decision.headers:
                response.headers[name] = value
            return response
        return process_request

    original = ws_server.serve
    wrapped: list[bool] = []

    def serve(handler, *args, **kwargs):
        if getattr(handler, "__qualname__", "") == _VISER_HANDLER:
            kwargs["process_request"] = guarded_request(kwargs.get("process_request"))
            wrapped.append(True)
        return original(handler, *args, **kwargs)

    with _START_LOCK:
        ws_server.serve = serve
        try:
            server = viser.ViserServer(host=host, port=port, verbose=False)
        finally:
            ws_server.serve = original
    if not wrapped:
        server.stop()
        raise UnsupportedViser(f"viser {viser.__version__} did not start its websocket server "
                               "through websockets.asyncio.server.serve: the token check "
                               "(app/dashboard/_viser_guard.py) cannot be installed; port it")
    return server


def dispatch_client_message(server, client_id: int, message, timeout: float = 5.0) -> None:
    """Handle ``message`` as if client ``client_id`` had sent it over the
    websocket (the guard, then viser's dispatch, on viser's event loop); for
    tests that drive the dashboard without a browser.  Blocks until done."""
    check_viser_version()
    future = asyncio.run_coroutine_threadsafe(
        server._websock_server._handle_incoming_message(client_id, message), server._event_loop)
    future.result(timeout=timeout)


__all__ = ["SUPPORTED_VISER", "UnsupportedViser", "UploadBudget", "check_viser_version",
           "dispatch_client_message", "install_message_guard", "start_guarded_viser"]
