"""The robots' tables (docs/robots.md): their descriptions from ``assets/robots/*.json``
and the constant push on each from ``vdc-lab study arms``."""

from __future__ import annotations

from itertools import groupby


def _joints(values, fmt="{:g}") -> str:
    """Per-joint values, runs of equal ones shortened: ``16000 x4, 7100 x3``."""
    if values is None:
        return "-"
    parts = []
    for value, run in groupby(values):
        count = len(list(run))
        text = "cont." if value is None else fmt.format(value)
        parts.append(text if count == 1 else f"{text} x{count}")
    return ", ".join(parts)


_ROWS = (("joints", lambda d: str(len(d["urdf_joints"]))),
         ("URDF", lambda d: f"`{d['urdf']['file']}`"),
         ("flange {T_O} / tool {E} [m]", lambda d: f"`{d['flange_link']}` / {d['tool_offset']['value']:g}"),
         ("home [deg]", lambda d: _joints(d["home"]["value"])),
         ("lower limit [rad]", lambda d: _joints(d["joint_limits"]["value"]["lower"])),
         ("upper limit [rad]", lambda d: _joints(d["joint_limits"]["value"]["upper"])),
         ("k_f [N m/rad]", lambda d: _joints(d["joint_stiffness"]["value"])),
         ("rotor inertia [kg m^2]", lambda d: _joints(d["rotor_inertia"]["value"])),
         ("peak torque [N m]", lambda d: _joints(d["peak_torque"]["value"])),
         ("continuous torque [N m]", lambda d: _joints(d["continuous_torque"]["value"])),
         ("controller saturation [N m]", lambda d: _joints(d["hard_torque_limit"]["value"])),
         ("link viscous / Coulomb", lambda d: _joints(d["link_viscous"]["value"]) + " / "
          + _joints(d["link_coulomb"]["value"])),
         ("motor viscous / Coulomb", lambda d: _joints(d["motor_viscous"]["value"]) + " / "
          + _joints(d["motor_coulomb"]["value"])),
         ("k_pphi / k_vphi", lambda d: _joints(d["gains"]["k_pphi"]["value"]) + " / "
          + _joints(d["gains"]["k_vphi"]["value"])),
         ("joint torque sensors", lambda d: "yes" if d["sensors"]["joint_torque_sensors"]
          else "none (simulated: assumed)"))


def descriptions(*docs: dict) -> list[str]:
    """One column per robot, one row per entry."""
    lines = ["| | " + " | ".join(d["name"] for d in docs) + " |",
             "|---|" + "---|" * len(docs)]
    for label, cell in _ROWS:
        lines.append(f"| {label} | " + " | ".join(cell(d) for d in docs) + " |")
    return lines


def sources(doc: dict) -> list[str]:
    """Where each number of one robot comes from: entry | source or assumption."""
    lines = ["| entry | source | assumption |", "|---|---|---|"]
    entries = [(k, v) for k, v in doc.items() if isinstance(v, dict) and "value" in v]
    entries += [(f"gains.{k}", v) for k, v in doc["gains"].items() if isinstance(v, dict)]
    for key, entry in entries:
        lines.append(f"| `{key}` | {entry.get('source', '')} | {entry.get('assumption', '')} |")
    for key, text in doc["sensors"].items():
        if isinstance(text, str):
            lines.append(f"| sensors: {key} | | {text} |")
    return lines


def push(study: dict) -> list[str]:
    """The constant push per arm and robot seed: drift at rest, error per axis with its window range."""
    lines = ["| arm | robot seed | joints | drift at rest, 5 s [mm] | K_d x / f - 1: x | y | z |",
             "|---|---|---|---|---|---|---|"]
    for robot, seeds in study["push"].items():
        for seed, r in seeds.items():
            cells = [f"{100 * e:+.2f} % ({100 * lo:+.2f} .. {100 * hi:+.2f})"
                     for e, lo, hi in zip(r["error"], r["window_min"], r["window_max"])]
            lines.append(f"| {robot} | {seed} | {r['n_joints']} | {r['drift_mm']:.3f} | "
                         + " | ".join(cells) + " |")
    return lines
