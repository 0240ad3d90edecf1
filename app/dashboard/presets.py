"""Named admittance parameter sets, read from ``assets/presets.json``.

An entry holds ``name``, ``note``, ``M_d``, ``K_d``, and either ``D_d``
[N s/m] or the damping ratio ``zeta`` [-] per axis; optionally the
rotation fields and ``orientation``.

Contract: :func:`load_presets` returns every preset as validated
``AdmittanceParameters`` or raises :class:`~controller.errors.InvalidParameter`
naming the file and the preset that is wrong; :func:`matching_preset` names
the first preset whose values the dashboard's admittance widgets would show
for given parameters, or :data:`CUSTOM`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.damping import damping_from_ratio
from controller.errors import InvalidParameter

from app.paths import asset_path

from .parameters import PARAM_FIELDS

PRESETS_PATH = str(asset_path("presets.json"))
#: The preset menu's entry for hand-edited parameters.
CUSTOM = "(custom)"


@dataclass(frozen=True)
class Preset:
    """A named set of admittance parameters read from ``assets/presets.json``."""

    name: str
    note: str
    params: AdmittanceParameters


def _preset_params(entry: dict) -> AdmittanceParameters:
    """A preset gives D_d directly, or the damping ratio ``zeta`` per axis
    (then D_d = 2 zeta sqrt(M_d K_d), ``controller.damping``)."""
    values = {k: np.array(entry[k], dtype=float).reshape(3) for k in PARAM_FIELDS if k in entry}
    if "zeta" in entry:
        if "D_d" in entry:
            raise InvalidParameter("give D_d or zeta, not both")
        for k in ("M_d", "K_d"):
            if k not in values:
                raise InvalidParameter(f"zeta needs {k}")
        values["D_d"] = damping_from_ratio(np.broadcast_to(np.asarray(entry["zeta"], float), (3,)),
                                           values["M_d"], values["K_d"])
    for k in ("M_d", "D_d", "K_d"):
        if k not in values:
            raise InvalidParameter(f"{k} is missing")
    if "orientation" in entry:
        values["orientation"] = entry["orientation"]
    return AdmittanceParameters(**values)


def load_presets(path: str | None = None) -> tuple[Preset, ...]:
    """Read the presets file.

    Raises:
        InvalidParameter: the file is missing, not JSON, or a preset is
            invalid (the message names the preset).
    """
    path = path or PRESETS_PATH
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as exc:
        raise InvalidParameter(f"cannot read presets {path}: {exc}") from None
    entries = data.get("presets") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        raise InvalidParameter(f"{path}: expected a non-empty list under 'presets'")
    presets = []
    for entry in entries:
        name = entry.get("name") if isinstance(entry, dict) else None
        if not isinstance(name, str) or not name:
            raise InvalidParameter(f"{path}: every preset needs a name, got {entry!r}")
        try:
            params = _preset_params(entry)
        except (TypeError, ValueError) as exc:
            raise InvalidParameter(f"preset {name!r}: {exc}") from None
        presets.append(Preset(name=name, note=str(entry.get("note", "")), params=params))
    names = [p.name for p in presets]
    if len(set(names)) != len(names) or CUSTOM in names:
        raise InvalidParameter(f"{path}: preset names must be unique, got {names}")
    return tuple(presets)


def presets_for(presets: tuple[Preset, ...], robot) -> tuple[Preset, ...]:
    """The ``presets`` that ``robot``'s description names (``RobotDescription.presets``),
    in the file's order; all of them if it names none.

    Raises:
        InvalidParameter: the description names a preset the file lacks (the
            message lists the file's presets).
    """
    from controller.robot import load_robot

    robot = load_robot(robot)
    wanted = set(robot.presets)
    missing = sorted(wanted - {p.name for p in presets})
    if missing:
        raise InvalidParameter(f"robot {robot.name!r} names presets {missing} that the presets "
                               f"file lacks; it has {[p.name for p in presets]}")
    return tuple(p for p in presets if p.name in wanted) if wanted else presets


def matching_preset(presets: tuple[Preset, ...], params: AdmittanceParameters) -> Preset | None:
    """The first of ``presets`` whose per-axis fields (``PARAM_FIELDS``) and
    orientation mode equal those of ``params`` (to 1e-9 relative: values
    that went through a slider's float), or None."""
    for preset in presets:
        if preset.params.orientation == params.orientation and all(
                np.allclose(getattr(preset.params, k), getattr(params, k), rtol=1e-9, atol=1e-12)
                for k in PARAM_FIELDS):
            return preset
    return None


__all__ = ["CUSTOM", "PRESETS_PATH", "Preset", "load_presets", "matching_preset", "presets_for"]
