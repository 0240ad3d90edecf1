"""Where the measured admittance envelopes live: one file per arm, rendering and force source.

``vdc-lab sweep envelope [--robot NAME] [--rendering R] [--force-source S]``
writes them into ``assets/``; a loop reads the one for its arm, rendering and
source (``app.simulation.Simulation``), each file once per process. An arm
without a file has no measured envelope: its hand-set ``AdmittanceLimits``
apply, and ``envelope_note`` says so. The refusals ``MAP_REFUSALS`` lists for
a file (``controller.envelope_refusal``: boxes its grid admits that a use the
sweep did not run showed unstable) are added to it as it is read; the file
itself is left as the sweep wrote it.
"""

from __future__ import annotations

import functools
import logging

from controller.envelope import AdmittanceEnvelope, load_envelope
from controller.envelope_refusal import load_refusals
from controller.robot import DEFAULT_ROBOT, ROBOTS
from controller.validation import choice

from app.choices import DEFAULT_FORCE_SOURCE, DEFAULT_RENDERING
from app.paths import asset_path

log = logging.getLogger(__name__)

#: The refusals beside the maps, by envelope file, in ``assets/``.
MAP_REFUSALS = "map_refusals.json"


def envelope_asset_name(rendering: str = DEFAULT_RENDERING,
                        force_source: str = DEFAULT_FORCE_SOURCE,
                        robot: str = DEFAULT_ROBOT) -> str:
    """File name in ``assets/`` of the envelope ``vdc-lab sweep envelope``
    measures for ``robot`` with ``rendering`` fed by ``force_source``:
    ``envelope.json`` for the Gen3 with the paper's rendering fed by the
    observer; ``_<robot>`` after ``envelope`` for another arm (``envelope_fr3.json``),
    ``_<rendering>`` for another rendering, ``_sensor`` before ``.json`` when
    the sensor feeds it."""
    stem = "envelope" if choice(robot, "robot", ROBOTS) == DEFAULT_ROBOT else f"envelope_{robot}"
    stem = stem if rendering == DEFAULT_RENDERING else f"{stem}_{rendering}"
    return stem + ("" if force_source == DEFAULT_FORCE_SOURCE else f"_{force_source}") + ".json"


def measured_envelope(rendering: str = DEFAULT_RENDERING,
                      force_source: str = DEFAULT_FORCE_SOURCE,
                      robot: str = DEFAULT_ROBOT) -> AdmittanceEnvelope | None:
    """The envelope measured on ``robot`` for ``rendering`` fed by
    ``force_source`` (``envelope_asset_name``); the observer-fed one when none
    was measured for that source; None if neither exists. Each file is read
    once per process."""
    for source in dict.fromkeys((force_source, "observer")):
        envelope = envelope_measured_for(rendering, source, robot)
        if envelope is not None:
            return envelope
    return None


def envelope_measured_for(rendering: str, force_source: str,
                          robot: str = DEFAULT_ROBOT) -> AdmittanceEnvelope | None:
    """The envelope measured on ``robot`` for exactly ``rendering`` fed by ``force_source``, or None."""
    return _envelope_asset(envelope_asset_name(rendering, force_source, robot))


def envelope_note(rendering: str = DEFAULT_RENDERING, force_source: str = DEFAULT_FORCE_SOURCE,
                  robot: str = DEFAULT_ROBOT) -> str:
    """One sentence on which envelope a loop of ``robot`` with ``rendering``
    fed by ``force_source`` refuses admittances by: the file, or that none was
    measured and the hand-set limits apply."""
    for source in dict.fromkeys((force_source, "observer")):
        if envelope_measured_for(rendering, source, robot) is not None:
            return f"the {robot}'s measured envelope assets/{envelope_asset_name(rendering, source, robot)}"
    return (f"no measured envelope of the {robot} for the {rendering} rendering "
            f"(assets/{envelope_asset_name(rendering, DEFAULT_FORCE_SOURCE, robot)}, made by "
            f"vdc-lab sweep envelope --robot {robot}): the hand-set admittance limits apply")


def warn_no_envelope(rendering: str = DEFAULT_RENDERING, force_source: str = DEFAULT_FORCE_SOURCE,
                     robot: str = DEFAULT_ROBOT) -> None:
    """Log (WARNING, once per arm and rendering) the ``envelope_note`` of a
    loop being built without a measured envelope."""
    _warn_once(robot, rendering, envelope_note(rendering, force_source, robot))


@functools.lru_cache(maxsize=32)
def _warn_once(robot: str, rendering: str, note: str) -> None:
    log.warning("%s", note)


def envelope_asset(name: str) -> AdmittanceEnvelope | None:
    """The envelope file ``name`` in ``assets/`` with the refusals ``MAP_REFUSALS`` lists
    for it (module docstring); None if there is no such file. Read once per process."""
    return _envelope_asset(name)


@functools.lru_cache(maxsize=16)
def _envelope_asset(name: str) -> AdmittanceEnvelope | None:
    path = asset_path(name)
    if not path.exists():
        return None
    refusals = asset_path(MAP_REFUSALS)
    envelope = load_envelope(path)
    return envelope.with_refusals(load_refusals(refusals, name)) if refusals.exists() else envelope


__all__ = ["MAP_REFUSALS", "envelope_asset", "envelope_asset_name", "envelope_measured_for", "envelope_note", "measured_envelope",
           "warn_no_envelope"]
