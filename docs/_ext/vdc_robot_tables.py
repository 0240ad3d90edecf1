"""The robots' tables (docs/robots.md): their descriptions from ``assets/robots/*.json``,
the constant push on each from ``vdc-lab study arms`` and the FRF on each from
``vdc-lab experiment frf --robot NAME``."""

from __future__ import annotations

from itertools import groupby

from app.experiments import report, report_sections
from app.experiments.report_sections import frf_band_table

#: The arms with a page of their own measurements (docs/robots/NAME.md).
ARMS = ("fr3", "ur5")
#: FRF sets and runs measured on each arm (docs/robots/NAME.md).
ARM_FRF = "--sets table1,section53,stiff,light --conditions free --sources truth"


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
    entries += [(f"filters.{k}", v) for k, v in doc.get("filters", {}).items() if isinstance(v, dict)]
    for key, entry in entries:
        lines.append(f"| `{key}` | {entry.get('source', '')} | {entry.get('assumption', '')} |")
    for key, text in doc["sensors"].items():
        if isinstance(text, str):
            lines.append(f"| sensors: {key} | | {text} |")
    return lines


def push(study: dict, only: str | None = None) -> list[str]:
    """The constant push per arm (``only``: that arm) and robot seed: drift at
    rest, error per axis with its window range."""
    lines = ["| arm | robot seed | joints | drift at rest, 5 s [mm] | K_d x / f - 1: x | y | z |",
             "|---|---|---|---|---|---|---|"]
    for robot, seeds in study["push"].items():
        if only is not None and robot != only:
            continue
        for seed, r in seeds.items():
            cells = [f"{100 * e:+.2f} % ({100 * lo:+.2f} .. {100 * hi:+.2f})"
                     for e, lo, hi in zip(r["error"], r["window_min"], r["window_max"])]
            lines.append(f"| {robot} | {seed} | {r['n_joints']} | {r['drift_mm']:.3f} | "
                         + " | ".join(cells) + " |")
    return lines


def frf(*summaries: dict) -> list[str]:
    """The FRF band table per arm (``frf_band_table``'s rows, the arm first), then
    what each arm ran with (observer model, envelope check)."""
    lines = ["| arm | set | condition | source | x | y | z |", "|---|---|---|---|---|---|---|"]
    for summary in summaries:
        lines += [f"| {summary['robot']} " + row for row in frf_band_table(summary)[2:]]
    lines.append("")
    for summary in summaries:
        lines.append(f"* {summary['robot']}: seed {summary['seed']}, {summary['periods']} periods, "
                     f"{summary['controller']} law, {summary['rendering']} rendering; observer "
                     f"model {summary['observer_model']}; envelope check {summary['envelope']}.")
    return lines


def long_contact(summary: dict) -> list[str]:
    """The 60 s contact run's table and notes (``report_sections``)."""
    return (report_sections.long_contact_table(summary) + [""]
            + report_sections.long_contact_notes(summary))


def arm_frf(summary: dict) -> list[str]:
    """One arm's FRF band table, the saturation of each run beside it, and what it ran with."""
    lines = frf(summary)
    lines.append("")
    lines.append("| set | condition | source | ticks with a motor at its peak torque |")
    lines.append("|---|---|---|---|")
    for s, conditions in summary["runs"].items():
        for c, sources in conditions.items():
            for src, run in sources.items():
                lines.append(f"| {s} | {c} | {src} | {100 * run['saturated_tick_fraction']:.1f} % |")
    return lines


#: Per-arm tables: (table suffix, report folder, experiment arguments, formatter).
PER_ARM_PARTS = (
    ("table2", "estimation", "estimation", report.table2_lines),
    ("long-contact", "contact_long", "contact --duration 60", long_contact),
    ("frf", "frf", f"frf {ARM_FRF}", arm_frf),
    ("estimation6", "estimation6", "estimation6 --seed 0", report.estimation6_lines),
)


def saturation_cause(study: dict) -> list[str]:
    """``vdc-lab study saturation_cause``: per case, when and where a motor first
    reaches its peak torque, the terms of that joint's command then, and each
    joint's largest |tau| / peak."""
    lines = ["| case | first at peak torque | oscillation (zero crossings) / largest joint speed "
             "after 0.2 s [rad/s] | gravity / tau_link / rotor ff / "
             "motor vel. fb / motor pos. fb -> commanded [N m] | largest abs(tau) / peak, joints 1-n |",
             "|---|---|---|---|---|"]
    for name, r in study["cases"].items():
        first = r["first_saturation"]
        if first is None:
            when, terms = "never", "-"
        else:
            t = first["terms_Nm"]
            when = f"{first['t_s']:.3f} s, joint {first['joint']}"
            terms = (" / ".join(f"{t[k]:.1f}" for k in ("gravity (plant)", "tau_link (VDC required)",
                                                         "rotor feed-forward Y_b theta_b",
                                                         "motor velocity feedback",
                                                         "motor position feedback"))
                     + f" -> {t['commanded (before the limit)']:.1f}")
        osc = (f"{r['oscillation_hz']:.1f} Hz" if "oscillation_hz" in r else "-") + \
            f" / {r['max_joint_speed_after_approach_rad_s']:.2f}"
        lines.append(f"| {name} | {when} | {osc} | {terms} | "
                     + ", ".join(f"{v:.2f}" for v in r["max_tau_over_peak"]) + " |")
    return lines


def identified(doc: dict) -> list[str]:
    """An arm's identified observer model (``vdc-lab identify --robot NAME``): per joint."""
    n = len(doc["friction"]["viscous"])
    fit, held = doc["fit"], doc["held_out_validation"]["residual_rms_Nm"]
    val = doc["validation"]
    rows = (("viscous [N m s/rad]", doc["friction"]["viscous"]),
            ("Coulomb [N m]", doc["friction"]["coulomb"]),
            ("load term [-]", doc["friction"]["load"]),
            ("fit residual RMS [N m]", fit["residual_rms_identified"]),
            ("held-out residual RMS [N m]", held["load"]["identified"]),
            ("gravity error RMS, identified [N m]", val["gravity_error_rms_identified_Nm"]),
            ("gravity error RMS, nominal URDF [N m]", val["gravity_error_rms_nominal_Nm"]))
    lines = ["| joint | " + " | ".join(str(j) for j in range(1, n + 1)) + " |",
             "|---|" + "---|" * n]
    for label, values in rows:
        lines.append(f"| {label} | " + " | ".join(f"{v:.3f}" for v in values) + " |")
    lines += ["", f"Excitation {doc['provenance']['duration_s']:g} s, seed "
              f"{doc['provenance']['seed']}; held out: {doc['held_out_validation']['duration_s']:g} s "
              f"of seed {doc['held_out_validation']['excitation_seed']}; gravity graded at "
              f"{val['poses']} random poses ({val['relative_to']})."]
    return lines
