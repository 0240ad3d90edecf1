"""The FRF's runs: every (set, condition, source), the names checked, and the runs a
rendering or the arm's measured envelope refuses."""

from __future__ import annotations

from app.choices import DEFAULT_FORCE_SOURCE
from controller.errors import InvalidParameter, RefusedCommand
from controller.robot import DEFAULT_ROBOT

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


def refused_jobs(jobs, rendering: str, robot: str = DEFAULT_ROBOT):
    """``jobs`` split into the runnable ones and ``{"set/condition/source": reason}``
    for those the rendering refuses (``Rendering.refusal``) or the arm's measured
    envelope does (``app.envelope_assets.measured_envelope``, as ``Simulation``
    picks it; the held condition is outside it on purpose): not run, reported."""
    from app.rendering import rendering as named_rendering

    r = named_rendering(rendering)
    keep, refused = [], {}
    for s, c, src in jobs:
        reason = r.refusal(KNOWN_SETS[s].admittance(), src)
        if reason is None and c != HELD:
            reason = _envelope_refusal(KNOWN_SETS[s].admittance(), r, src, robot)
        if reason is None:
            keep.append((s, c, src))
        else:
            refused[f"{s}/{c}/{src}"] = reason
    return keep, refused


def _envelope_refusal(params, r, source: str, robot: str) -> str | None:
    """Why ``robot``'s measured envelope refuses ``params`` rendered by ``r`` fed by
    ``source`` (the envelope ``Simulation`` would pick), or None (inside it, or no map)."""
    from app.envelope_assets import measured_envelope

    envelope = measured_envelope(r.name, source if r.pins_force_source else DEFAULT_FORCE_SOURCE,
                                 robot)
    if envelope is None:
        return None
    try:
        envelope.check(r.admittance(params))
    except RefusedCommand as exc:
        return f"outside the {robot}'s measured envelope: {exc}"
    return None
