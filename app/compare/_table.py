"""The comparison as Markdown: one table of every protocol, the FRF table, figure links.

Each function takes the comparison document (``comparison.json``) and
returns Markdown lines; ``comparison.md`` and the docs page
(``{vdc-table} comparison``, docs/_ext/) both use them.
"""

from __future__ import annotations

from app.experiments.frf import AXES, PERIOD

#: The comparison table's rows: label, protocol, dotted key, scale, digits,
#: which way is better ("lower", "higher", "closer_to_zero").
ROWS = [
    *[(f"push along {a}: statics error, f/K_d off by [%]", "push", f"{a}.statics_error", 100.0, 2,
       "closer_to_zero") for a in "xyz"],
    *[(f"push along {a}: largest mean force off the axis [N]", "push", f"{a}.off_axis_n", 1.0, 3,
       "lower") for a in "xyz"],
    ("free-space tracking of the section 5.3 path: RMS error [mm]", "tracking", "rms_mm", 1.0, 3,
     "lower"),
    ("free-space tracking: largest error [mm]", "tracking", "max_mm", 1.0, 3, "lower"),
    *[row for src in ("sensor", "observer") for row in (
        (f"section 5.3 contact, {src}-fed: 20-80 Hz band RMS, worst contact [N]", "contact",
         f"{src}.chatter_band_rms_n.max", 1.0, 3, "lower"),
        (f"section 5.3 contact, {src}-fed: largest y error in contact [mm]", "contact",
         f"{src}.max_y_error_mm", 1.0, 2, "lower"),
        *[(f"section 5.3 contact, {src}-fed: Table 3 {p}, worst error over every window [%]",
           "contact", f"{src}.table3_worst_error_pct.{p}", 1.0, 1, "lower") for p in "MDK"])],
    ("one tick (plant, observer, law), median [µs]", "bench", "whole_tick_median_us", 1.0, 0, "lower"),
    ("the control law alone, median [µs]", "bench", "law_median_us", 1.0, 0, "lower"),
]


def _f(x: float, digits: int) -> str:
    return f"{x:.{digits}f}"


def cell(entry: dict | None, key: str, scale: float, digits: int) -> str:
    """``mean [p5, p95]`` of ``entry["spread"][key]`` (n < seeds noted; errors named)."""
    if entry is None:
        return "not run"
    s = entry.get("spread", {}).get(key)
    if s is None:
        return "failed" if entry.get("errors") else "n/a"
    text = _f(scale * s["mean"], digits)
    if s["n"] > 1:
        text += f" [{_f(scale * s['p5'], digits)}, {_f(scale * s['p95'], digits)}]"
    if entry.get("errors"):
        text += f" ({len(entry['errors'])} run(s) failed)"
    return text


def envelope_cell(entry: dict | None) -> str:
    if entry is None:
        return "not run"
    if entry.get("errors"):
        return "failed: " + "; ".join(sorted(set(entry["errors"].values())))[:120]
    return f"{entry['admissible_nodes']} of {entry['points']}"


def comparison_table(doc: dict) -> list[str]:
    """Rows: every protocol's figures; columns: the controllers."""
    names = doc["controllers"]
    prot = doc["protocols"]
    lines = ["| | " + " | ".join(f"`{c}`" for c in names) + " |", "|---" * (len(names) + 1) + "|"]
    for label, protocol, key, scale, digits, _ in ROWS:
        lines.append(f"| {label} | " + " | ".join(cell(prot[protocol].get(c), key, scale, digits)
                                                for c in names) + " |")
    env = doc["settings"]["envelope"]
    lines.append(f"| stability envelope on z: admissible nodes (stable in free space and up to "
                 f"{_design(prot) / 1e3:g} kN/m; the Z-width) | "
                 + " | ".join(envelope_cell(prot["envelope"].get(c)) for c in names) + " |")
    lines += ["", _settings_line(doc, env)]
    lines += _errors(doc)
    return lines


def _design(prot: dict) -> float:
    for entry in prot["envelope"].values():
        if "design_stiffness" in entry:
            return entry["design_stiffness"]
    from app.sweep.envelope_sweep import DESIGN_STIFFNESS

    return DESIGN_STIFFNESS


def frf_period(doc: dict) -> float:
    """The FRF runs' multisine period [s] (a comparison that names none has the default)."""
    return doc["settings"].get("frf_period_s", PERIOD)


def _settings_line(doc: dict, env: dict) -> str:
    s = doc["settings"]
    text = (f"Grid `{doc['grid']}`: push, tracking, contact and tick cost on robots (seeds) "
            f"{s['seeds']}; a {10:g} N push from {s['push_start_s']:g} s, averaged over "
            f"{s['push_settled_s']:g}-{s['push_s']:g} s; tracking error over {s['tracking_from_s']:g}-"
            f"{s['tracking_s']:g} s; contact {s['contact_s']:g} s per force source; FRF seeds "
            f"{s['frf_seeds']}, {s['frf_periods']} periods of {frf_period(doc):g} s; envelope D_d {env['D_d']} N s/m x "
            f"M_d/D_d {env['Lambda_b']} s x K_d/D_d {env['Lambda_a']} 1/s against "
            f"{', '.join(f'{k / 1e3:g}' for k in env['stiffness'])} kN/m, seeds {env['seeds']}. "
            "Cells: mean [5 %, 95 %] over the seeds.")
    runs = doc["runs"]
    if runs["done"] < runs["total"]:
        text += (f" **Incomplete: {runs['done']} of {runs['total']} runs made** (not made: "
                 + ", ".join(f"{n} {k}" for k, n in doc["missing"].items())
                 + "; a figure then stands on the seeds that were).")
    if doc.get("not_built"):
        text += " Not built on this code, so not compared: " + ", ".join(
            f"`{c}`" for c in doc["not_built"]) + "."
    return text


def _errors(doc: dict) -> list[str]:
    lines = []
    for protocol, entries in doc["protocols"].items():
        for c, entry in entries.items():
            for label, msg in entry.get("errors", {}).items():
                lines.append(f"- `{c}`, {protocol} ({label}): {msg}")
    return (["", "Runs that could not finish:", ""] + lines) if lines else []


def laws_table(doc: dict) -> list[str]:
    """Each law: what it is, and the admittance terms it does not render as asked."""
    lines = ["| law | what it is | does not render |", "|---|---|---|"]
    for c in doc["controllers"]:
        law = doc.get("laws", {}).get(c, {})
        cannot = "; ".join(law.get("limitations", [])) or "(renders every term)"
        lines.append(f"| `{c}` | {law.get('summary', '')} | {cannot} |")
    return lines


def frf_table(doc: dict) -> list[str]:
    """Per set, condition and source: each controller's x / y / z band within 1 dB and 5 deg [Hz]."""
    names = doc["controllers"]
    s = doc["settings"]
    lines = ["| set | condition | force | " + " | ".join(f"`{c}`" for c in names) + " |",
             "|---" * (len(names) + 3) + "|"]
    for st in s["frf_sets"]:
        for cond in s["frf_conditions"]:
            for src in s["frf_sources"]:
                cells = []
                for c in names:
                    entry = doc["protocols"]["frf"].get(c)
                    cells.append(" / ".join(cell(entry, f"{st}.{cond}.{src}.{a}.valid_up_to_hz", 1.0, 1)
                                            for a in AXES) if entry else "not run")
                lines.append(f"| {st} | {cond} | {src} | " + " | ".join(cells) + " |")
    return lines + ["", "Each cell: x / y / z, the frequency [Hz] up to which every line of the "
                    "rendered admittance is within 1 dB and 5° of the desired one (0: not even the "
                    f"first line at {1 / frf_period(doc):g} Hz); mean [5 %, 95 %] over the FRF seeds."]
