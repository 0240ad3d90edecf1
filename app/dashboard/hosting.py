"""Where a viser server listens: the bound address, its warning, the browser's URL.

Shared by the live dashboard (``server``) and the replay (``replay``), so
neither imports the other. Binding every interface logs a warning; a
server with a token (``access``: any host beyond loopback) checks it on
every request before viser sees one.
"""

from __future__ import annotations

import logging
import sys
import time

from ._viser_guard import check_viser_version, start_guarded_viser
from .access import OPEN, AccessPolicy, check_request

log = logging.getLogger(__name__)


def is_public_host(host: str) -> bool:
    """True when ``host`` binds every interface (reachable from other machines)."""
    return host.strip() in ("0.0.0.0", "", "::", "[::]", "*")


def warn_if_public(host: str) -> bool:
    """Log a warning when ``host`` exposes the dashboard beyond this machine."""
    if is_public_host(host):
        log.warning(
            "dashboard bound to %s (all interfaces): anyone on the network who has the "
            "token can drive the simulated robot. Use --host 127.0.0.1 to keep it local.",
            host or "''",
        )
        return True
    return False


def url_for(host: str, port: int, access: AccessPolicy = OPEN) -> str:
    """The address to open in a browser for a server bound to ``host`` (with
    the token ``access`` needs, if any)."""
    if is_public_host(host):
        host = "127.0.0.1"
    if ":" in host:
        host = f"[{host}]"
    return access.url(f"http://{host}:{port}")


def start_viser(host: str, port: int, switch_interval: float | None, access: AccessPolicy = OPEN):
    """A started ``viser.ViserServer`` (version-checked), logging a warning for
    a public host; with a token in ``access``, every request is checked first."""
    check_viser_version()
    import viser

    warn_if_public(host)
    if switch_interval is not None and sys.getswitchinterval() > switch_interval:
        sys.setswitchinterval(switch_interval)
    if access.token is None:
        return viser.ViserServer(host=host, port=port, verbose=False)
    return start_guarded_viser(host, port,
                               lambda path, headers: check_request(access, path, headers))


def wait_until_interrupted(open_seconds: float | None = None) -> None:
    """Block until Ctrl-C, or for ``open_seconds`` [s] if given (tests, benchmarks)."""
    deadline = None if open_seconds is None else time.monotonic() + open_seconds
    try:
        while deadline is None or time.monotonic() < deadline:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass


__all__ = ["is_public_host", "start_viser", "url_for", "wait_until_interrupted", "warn_if_public"]
