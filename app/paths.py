"""Where vdc-lab's data files live: the one place that finds ``assets/``.

In a source checkout ``assets/`` is the folder beside ``app/``; an installed
wheel carries the same files as ``app/_assets`` (``pyproject.toml``).
"""

from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve().parent
_CHECKOUT_ASSETS = _HERE.parent / "assets"
_WHEEL_ASSETS = _HERE / "_assets"

#: The folder holding presets, plant parameters and identified models.
ASSETS_DIR = _CHECKOUT_ASSETS if _CHECKOUT_ASSETS.is_dir() else _WHEEL_ASSETS


def asset_path(name: str) -> Path:
    """Path of the data file ``name`` inside :data:`ASSETS_DIR` (it need not exist yet)."""
    return ASSETS_DIR / name


__all__ = ["ASSETS_DIR", "asset_path"]
