"""Which bind addresses keep a server on this machine (the dashboard's token, the Foxglove stream)."""

from __future__ import annotations

import ipaddress


def is_loopback_host(host: str) -> bool:
    """True when binding ``host`` keeps the server on this machine."""
    host = host.strip().strip("[]")
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a name, or every interface ("", "0.0.0.0", "::")


__all__ = ["is_loopback_host"]
