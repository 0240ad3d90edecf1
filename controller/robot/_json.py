"""A robot description from its JSON document (``assets/robots/<name>.json``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ._checks import _is_numeric
from ._description import RobotDescription
from ._entries import _TEXT, ADAPTATION_ENTRIES, FILTER_ENTRIES, GAIN_ENTRIES, IDENTIFICATION_ENTRIES, JOINT_ENTRIES


def _entry(data: Mapping, key: str, problems: list[str], sources: dict[str, str]):
    """The value of entry ``key`` (``{"value", "unit", "source"|"assumption"}``)."""
    entry = data.get(key)
    if not isinstance(entry, Mapping) or "value" not in entry:
        problems.append(f"{key} is missing (an entry {{\"value\", \"unit\", \"source\"}})")
        return None
    note = entry.get("source") or entry.get("assumption")
    if not isinstance(note, str) or not note.strip():
        problems.append(f"{key} has no source or assumption")
    else:
        sources[key] = ("assumption: " if "source" not in entry else "") + note
    value = entry["value"]
    if key == "home" and entry.get("unit") == "deg":
        value = np.deg2rad(np.array(value, dtype=float)) if _is_numeric(value) else value
    return value


def _section(data: Mapping, name: str, entries: Mapping, holds: str, known: str,
             problems: list[str], sources: dict[str, str]) -> dict:
    """The values of section ``name`` (a group of ``entries``, which ``holds`` what
    it holds), each read by ``_entry``; its ``about`` text is passed over."""
    section = data.get(name)
    if not isinstance(section, Mapping):
        problems.append(f"{name} is missing ({holds})")
        section = {}
    values = {}
    for key in section:
        if key == "about":
            continue
        if key not in entries:
            problems.append(f"{name}.{key} is unknown; {known} are {', '.join(entries)}")
            continue
        values[key] = _entry(section, key, problems, sources)
    return values


def _optional_section(data: Mapping, name: str, entries: Mapping, known: str,
                      problems: list[str], sources: dict[str, str]) -> dict:
    """The entries of the optional section ``name`` (settings an arm changes from the
    controller's defaults), each read by ``_entry``; the names are checked with the
    values (``_checks``), so an unknown one is reported with the others."""
    section = data.get(name, {})
    if not isinstance(section, Mapping):
        problems.append(f"{name} must be an object of entries ({known} are "
                        f"{', '.join(entries)}), got {type(section).__name__}")
        return {}
    return {key: _entry(section, key, problems, sources) for key in section if key != "about"}


def robot_from_dict(data: Mapping[str, Any]) -> RobotDescription:
    """A :class:`RobotDescription` from the JSON document of ``assets/robots/<name>.json``.

    Raises:
        InvalidParameter: one message listing every missing or non-physical entry.
    """
    if not isinstance(data, Mapping):
        raise InvalidParameter(f"a robot description must be a JSON object, got {type(data).__name__}")
    problems: list[str] = []
    sources: dict[str, str] = {}
    kwargs: dict[str, Any] = {}
    for key in (*_TEXT, "urdf", "urdf_joints", "links", "object_links"):
        if key not in data:
            problems.append(f"{key} is missing")
    for key in ("tool_offset", "home", *JOINT_ENTRIES):
        kwargs[key] = _entry(data, key, problems, sources)
    limits = _entry(data, "joint_limits", problems, sources)
    if limits is not None:
        if not isinstance(limits, Mapping) or not {"lower", "upper"} <= set(limits):
            problems.append("joint_limits.value must be {\"lower\": [...], \"upper\": [...]}")
        else:
            # null: a continuous joint.
            kwargs["joint_lower"] = [-np.inf if v is None else v for v in limits["lower"]]
            kwargs["joint_upper"] = [np.inf if v is None else v for v in limits["upper"]]
    gain_values = _section(data, "gains", GAIN_ENTRIES, "the controller's per-joint defaults",
                           "the gains", problems, sources)
    ident_values = _section(data, "identification", IDENTIFICATION_ENTRIES,
                            "the identification's tracker gains and excitation amplitude",
                            "the entries", problems, sources)
    filter_values = _optional_section(data, "filters", FILTER_ENTRIES, "the filters", problems,
                                      sources)
    adaptation_values = _optional_section(data, "adaptation", ADAPTATION_ENTRIES,
                                          "the adaptation entries", problems, sources)
    sensors = data.get("sensors", {})
    if problems:
        raise InvalidParameter(f"robot description {data.get('name', '?')!r} is refused: "
                               + "; ".join(problems))
    return RobotDescription(
        name=data["name"], title=data["title"], urdf=data["urdf"],
        base_link=data["base_link"], flange_link=data["flange_link"],
        urdf_joints=tuple(data["urdf_joints"]), links=tuple(data["links"]),
        object_links=tuple(data["object_links"]),
        tool_offset=kwargs.pop("tool_offset"), home=kwargs.pop("home"),
        gains=gain_values, identification=ident_values, filters=filter_values,
        adaptation=adaptation_values,
        joint_torque_sensors=bool(sensors.get("joint_torque_sensors", True)),
        sensors={k: str(v) for k, v in sensors.items()},
        presets=tuple(data.get("presets", ())), contact_preset=data.get("contact_preset"),
        sources=sources, **kwargs,
    )
