"""Run named studies and write their results as one JSON file (``vdc-lab study``)."""

from __future__ import annotations

import json
import logging
import os
from typing import Callable

from controller.errors import InvalidParameter

log = logging.getLogger(__name__)


def run_named_studies(out: str, studies, available: tuple[str, ...], run_one: Callable[[str], dict],
                      filename: str, header: dict) -> dict:
    """``run_one(name)`` for each of ``studies`` (all in ``available``, else
    ``InvalidParameter`` before anything runs); ``header`` and the results go
    to ``out/filename``, and are returned."""
    unknown = sorted(set(studies) - set(available))
    if unknown:
        raise InvalidParameter(f"unknown studies {unknown}; choose from {available}")
    results = dict(header)
    for name in studies:
        log.info("study: %s", name)
        results[name] = run_one(name)
        print(f"{name}: {json.dumps(results[name])}")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, filename), "w") as fh:
        json.dump(results, fh, indent=1)
    return results
