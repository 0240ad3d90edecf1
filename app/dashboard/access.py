"""Who may use a dashboard served beyond this machine: token, replay folder, upload limit.

A server bound to a loopback address (127.0.0.0/8, ::1, ``localhost``) is
open, as before.  Bound to anything else it needs a token, as Jupyter
does: a random one (:mod:`secrets`) unless one is given, put in the URL
printed at start.  Every HTTP request and every websocket handshake is
checked before viser sees it (``_viser_guard.start_guarded_viser``):

* ``?token=T`` on the page sets a cookie (HttpOnly, SameSite=Strict) and
  redirects to the same address without the token; the browser's websocket
  then carries the cookie (from the page's own origin only);
* ``?token=T`` on a websocket address is accepted as is (scripts);
* anything else gets ``403 Forbidden`` and a line saying what is missing:
  no websocket is opened, nothing of the scene is sent.

Beyond loopback the replay box opens only files under the recordings folder
(relative names are taken inside it) and uploads are limited in size.

Contract: :func:`access_policy` builds the :class:`AccessPolicy` for a
host; :func:`check_request` decides one request; :func:`replay_path`
returns the file a typed path may open or raises
:class:`~controller.errors.RefusedCommand` naming the folder.
"""

from __future__ import annotations

import hashlib
import os
import re
import secrets
from dataclasses import dataclass
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qsl, urlencode, urlsplit

from app.hosts import is_loopback_host
from controller.errors import InvalidParameter, RefusedCommand

#: Where the replay box looks when the dashboard is served beyond loopback
#: (relative to the working directory; ``--recordings``).
DEFAULT_RECORDINGS_DIR = "recordings"
#: The largest upload beyond loopback [bytes] (docs/dashboard.md: what a recording weighs).
DEFAULT_UPLOAD_LIMIT = 64 * 1024 * 1024
_TOKEN_CHARS = re.compile(r"[A-Za-z0-9_.~-]{16,256}")


def validate_token(token: str) -> str:
    """``token`` if it is 16-256 URL-safe characters (A-Z a-z 0-9 _ . ~ -), else raise."""
    if not isinstance(token, str) or not _TOKEN_CHARS.fullmatch(token):
        raise InvalidParameter("a token needs 16 to 256 characters from A-Z a-z 0-9 _ . ~ - "
                               "(it goes into the URL; a short one is easy to guess)")
    return token


@dataclass(frozen=True)
class AccessPolicy:
    """What a dashboard server lets a connection do.

    Attributes:
        token: required by every request (None: the server is open).
        recordings_dir: the folder the replay box opens files under (None: any path).
        upload_limit: the largest upload [bytes] (None: viser's own limits).
    """

    token: str | None = None
    recordings_dir: str | None = None
    upload_limit: int | None = None

    def __post_init__(self) -> None:
        if self.token is not None:
            validate_token(self.token)
        if self.upload_limit is not None and not (isinstance(self.upload_limit, int)
                                                  and self.upload_limit > 0):
            raise InvalidParameter(f"upload_limit must be a positive number of bytes, "
                                   f"got {self.upload_limit!r}")

    @property
    def cookie_name(self) -> str:
        """The token's cookie: named after the token, so servers on other ports keep theirs."""
        return "vdc_lab_" + hashlib.sha256(str(self.token).encode()).hexdigest()[:12]

    def url(self, base: str) -> str:
        """``base`` (``http://host:port``) with the token to open it, if one is needed."""
        return base if self.token is None else f"{base}/?token={self.token}"


OPEN = AccessPolicy()


def access_policy(host: str, token: str | None = None, recordings: str | None = None,
                  upload_limit: int = DEFAULT_UPLOAD_LIMIT) -> AccessPolicy:
    """The policy for a server bound to ``host`` (module docstring).

    Args:
        host: the interface to bind.
        token: the token to require (default: a random one beyond loopback,
            none on loopback; given, it is required on loopback too).
        recordings: the replay folder beyond loopback (default
            :data:`DEFAULT_RECORDINGS_DIR` in the working directory).
        upload_limit: the largest upload beyond loopback [bytes].
    """
    if token is not None:
        validate_token(token)
    if is_loopback_host(host):
        return AccessPolicy(token=token)
    return AccessPolicy(token=token or secrets.token_urlsafe(24),
                        recordings_dir=os.path.abspath(recordings or DEFAULT_RECORDINGS_DIR),
                        upload_limit=upload_limit)


@dataclass(frozen=True)
class Decision:
    """The answer to one request that viser must not handle itself.

    Attributes:
        status: HTTP status (303 redirect or 403 refusal).
        body: the text shown to the client.
        headers: extra response headers (``Location``, ``Set-Cookie``).
    """

    status: int
    body: str
    headers: tuple[tuple[str, str], ...] = ()


def _same(a: str, b: str) -> bool:
    return secrets.compare_digest(a.encode("utf-8", "replace"), b.encode("utf-8", "replace"))


def check_request(policy: AccessPolicy, path: str, headers) -> Decision | None:
    """None when the request may go on to viser, else the response to send instead.

    Args:
        policy: the server's policy.
        path: the request target (path and query).
        headers: the request headers (``.get(name)``; names case-insensitive).
    """
    if policy.token is None:
        return None
    parts = urlsplit(path)
    query = parse_qsl(parts.query, keep_blank_values=True)
    given = [v for k, v in query if k == "token"]
    websocket = (headers.get("Upgrade") or "").lower() == "websocket"
    if given and all(_same(v, policy.token) for v in given):
        if websocket:
            return None
        rest = urlencode([(k, v) for k, v in query if k != "token"])
        location = (parts.path or "/") + (f"?{rest}" if rest else "")
        cookie = f"{policy.cookie_name}={policy.token}; Path=/; HttpOnly; SameSite=Strict"
        return Decision(303, "token accepted\n", (("Location", location), ("Set-Cookie", cookie)))
    try:
        jar = SimpleCookie(headers.get("Cookie") or "")
    except CookieError:
        jar = SimpleCookie()
    morsel = jar.get(policy.cookie_name)
    if not given and morsel is not None and _same(morsel.value, policy.token):
        origin = headers.get("Origin")
        if websocket and origin is not None and urlsplit(origin).netloc != headers.get("Host"):
            return Decision(403, "refused: a websocket from another site's page\n")
        return None
    what = "a wrong token" if given else "no token"
    return Decision(403, f"refused: {what}. This vdc-lab dashboard is served beyond this "
                    "machine and needs the token: open the URL with ?token=... that vdc-lab "
                    "printed at start.\n")


def replay_path(policy: AccessPolicy, path: str) -> str:
    """The file the replay box may open for the typed ``path``.

    Without a recordings folder in ``policy``: ``path`` itself.  With one:
    ``path`` taken inside it when relative, symbolic links resolved, and
    refused unless the result lies under the folder.

    Raises:
        RefusedCommand: the path leads outside the recordings folder.
    """
    if policy.recordings_dir is None:
        return path
    root = os.path.realpath(policy.recordings_dir)
    full = os.path.realpath(os.path.join(root, os.path.expanduser(path)))
    if os.path.commonpath([root, full]) != root:
        raise RefusedCommand(f"{path!r} is outside the recordings folder {root}: served beyond "
                             "this machine, the dashboard opens only files under it (vdc-lab "
                             "serve --recordings DIR)")
    return full


__all__ = ["AccessPolicy", "DEFAULT_RECORDINGS_DIR", "DEFAULT_UPLOAD_LIMIT", "Decision", "OPEN",
           "access_policy", "check_request", "is_loopback_host", "replay_path", "validate_token"]
