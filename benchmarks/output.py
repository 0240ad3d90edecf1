"""How a benchmark command ends: its report printed, its figures also written as JSON."""

from __future__ import annotations

import json


def report(text: str, result: dict, json_path: str | None) -> int:
    """Print ``text``; with ``json_path``, also write ``result`` there. Returns 0 (the exit status)."""
    print(text)
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(result, fh, indent=2)
    return 0
