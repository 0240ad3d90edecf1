"""The FRF's runs: every (set, condition, source), the names checked, and the runs a
rendering refuses."""

from __future__ import annotations

from controller.errors import InvalidParameter

from ._protocol import HELD, HELD_SOURCES
from ._sets import KNOWN_SETS


def _jobs(sets, conditions, sources):
    # Source by source (the observer first: the target is observer-fed).
    for src in sources:
        for s in sets:
            for c in conditions:
                if c != HELD or src in HELD_SOURCES:
                    yield s, c, src


def _check(name, values, options):
    bad = [v for v in values if v not in options]
    if bad:
        raise InvalidParameter(f"unknown {name} {bad}; valid: {', '.join(options)}")


def refused_jobs(jobs, rendering: str):
    """``jobs`` split into the runnable ones and ``{"set/condition/source": reason}``
    for those the rendering refuses (``Rendering.refusal``): not run, reported."""
    from app.rendering import rendering as named_rendering

    r = named_rendering(rendering)
    keep, refused = [], {}
    for s, c, src in jobs:
        reason = r.refusal(KNOWN_SETS[s].admittance(), src)
        if reason is None:
            keep.append((s, c, src))
        else:
            refused[f"{s}/{c}/{src}"] = reason
    return keep, refused
