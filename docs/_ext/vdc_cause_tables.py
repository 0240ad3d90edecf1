"""The arms' cause studies (docs/robots/fr3.md, docs/robots/ur5.md): ``vdc-lab study
identified_saturation`` and ``vdc-lab study contact_growth``, one change at a time."""

from __future__ import annotations

IDENTIFIED_ARMS = ("gen3", "fr3", "ur5")


def identified_models(study: dict) -> list[str]:
    """Each arm's identified observer model against its nominal URDF, at home."""
    lines = ["| arm | bodies with a negative principal moment (smallest per body) [kg m^2] | "
             "M(q_home): smallest eigenvalue / diagonal identified over nominal | apparent "
             "inertia added at the tool, eigenvalues: translation [kg] / rotation [kg m^2] |",
             "|---|---|---|---|"]
    for arm in IDENTIFIED_ARMS:
        if arm not in study:
            continue
        m = study[arm]["model"]
        smallest = ", ".join(f"{v:.4f}" for v in m["smallest_principal_moment_per_body_kg_m2"])
        diag = ", ".join(f"{v:.2f}" for v in m["mass_matrix_diagonal_identified_over_nominal"])
        tr = ", ".join(f"{v:.2f}" for v in m["tool_apparent_inertia_added_translation_eigenvalues_kg"])
        rot = ", ".join(f"{v:.3f}" for v in m["tool_apparent_inertia_added_rotation_eigenvalues_kg_m2"])
        lines.append(f"| {arm} | {m['bodies_with_a_negative_principal_moment']} of "
                     f"{len(m['smallest_principal_moment_per_body_kg_m2'])} ({smallest}) | "
                     f"{m['mass_matrix_smallest_eigenvalue_at_home']:.4f} / {diag} | {tr} / {rot} |")
    return lines


def identified_cases(study: dict) -> list[str]:
    """Per case and arm: ticks with a motor at its peak torque, the first one after the
    start, and the observer's largest error."""
    arms = [a for a in IDENTIFIED_ARMS if a in study]
    lines = [f"First {study['seconds']:g} s of the six-axis protocol; each cell: ticks with a "
             f"motor at its peak torque after the first {1e3 * study['start_left_out_s']:g} ms "
             "(first such tick, joints) / largest observer error, force [N] and moment [N m].", "",
             "| case | " + " | ".join(arms) + " |", "|---|" + "---|" * len(arms)]
    for name in study[arms[0]]:
        if name == "model":
            continue
        cells = []
        for arm in arms:
            r = study[arm][name]
            first = r["first_at_peak_after_start"]
            when = ("" if first is None else
                    f" ({first['t_s']:.3f} s, {', '.join(map(str, first['joints']))})")
            cells.append(f"{100 * r['saturated_tick_fraction']:.1f} %{when} / "
                         f"{r['max_force_error_N']:.1f} N, {r['max_moment_error_Nm']:.2f} N m")
        lines.append(f"| {study[arms[0]][name]['case']} | " + " | ".join(cells) + " |")
    return lines


def identified_saturation(study: dict) -> list[str]:
    """``vdc-lab study identified_saturation``: the models, then the cases."""
    start = {arm: {r["start_ticks_at_peak"] for n, r in study[arm].items() if n != "model"}
             for arm in IDENTIFIED_ARMS if arm in study}
    note = ("Ticks with a motor at its peak torque in the first "
            f"{1e3 * study['start_left_out_s']:g} ms, over the cases: "
            + "; ".join(f"{arm} {', '.join(map(str, sorted(v)))}" for arm, v in start.items()) + ".")
    return identified_models(study) + [""] + identified_cases(study) + ["", note]


def contact_growth(study: dict) -> list[str]:
    """``vdc-lab study contact_growth``: per case the chatter of each contact, the largest
    y error, and the adapted families at a bound at the end."""
    lines = ["| case | source | chatter per contact [N] | largest y error [mm] | entries at a "
             "bound at the end, per family | inertia family: lower margin at half run / "
             "smallest margin over the run |", "|---|---|---|---|---|---|"]
    for name, r in study.items():
        if not isinstance(r, dict) or "case" not in r:
            continue
        chatter = ", ".join(f"{v:.2f}" for v in r["chatter_band_rms_per_contact_N"])
        bounds = ", ".join(f"{k} {v}" for k, v in r["at_bound_at_end"].items()) or "none"
        inertia = r["families"].get("link_object_inertia")
        margin = ("-" if inertia is None else
                  f"{inertia['lower_margin_at_half_run']:.2f} / "
                  f"{min(inertia['min_lower_margin_over_run'], inertia['min_upper_margin_over_run']):.2f}")
        lines.append(f"| {r['case']} | {r['force_source']} | {chatter} | "
                     f"{max(r['max_y_error_per_contact_mm']):.2f} | {bounds} | {margin} |")
    return lines + ["", f"{study['robot']}, {study['seconds']:g} s, seed {study['seed']}; chatter: "
                    "the 20-80 Hz band RMS of the true contact force per contact phase (a contact "
                    "the tool bounced off counts twice)."]


def _joints(values, digits=2) -> str:
    return ", ".join(f"{v:.{digits}f}" for v in values)


def torque_feedback_saturation(study: dict) -> list[str]:
    """``vdc-lab study torque_feedback_saturation``: the envelope node as swept, then its
    first seconds one change at a time (docs/controllers.md)."""
    node = study["node"]
    first = node["first_saturation"]
    note = (f"The node as swept ({node['seconds']:g} s): {node['verdict']}, "
            f"{100 * node['saturated_fraction']:.1f} % of the ticks with a motor at 99 % of its "
            f"peak torque, the longest run {node['classifier']['longest_saturation_s']:.3f} s; "
            f"first at {first['t_s']:.3f} s on joint {first['joint']} (the approach starts at "
            f"0.2 s); share per joint 1-n {_joints(node['saturated_fraction_per_joint'], 3)}; "
            f"Welch peak of that joint's torque {node['oscillation_hz']:.0f} Hz.")
    lines = [f"| case (first {study['seconds']:g} s) | ticks at a limit | first at a limit | "
             "Welch peak [Hz] | motor-side damping per tick, joints 1-n [-] | largest "
             "abs(tau) / peak, joints 1-n |", "|---|---|---|---|---|---|"]
    for name, r in study["cases"].items():
        first = r["first_saturation"]
        when = "never" if first is None else f"{first['t_s']:.3f} s, joint {first['joint']}"
        hz = f"{r['oscillation_hz']:.0f}" if "oscillation_hz" in r else "-"
        lines.append(f"| {name} | {100 * r['saturated_fraction']:.1f} % | {when} | {hz} | "
                     f"{_joints(r['motor_damping_per_tick'])} | {_joints(r['max_tau_over_peak'])} |")
    return lines + ["", note]


def torque_feedback_nodes(study: dict) -> list[str]:
    """``vdc-lab study torque_feedback_saturation --only nodes``: the envelope grid's
    verdicts with the law at another ``B_th / B``."""
    nodes = study["nodes"]
    verdicts = ("stable", "limit_cycle", "saturated", "diverged")
    lines = [f"| environment [N/m] (B_th / B = {nodes['inertia_ratio']:g}) | "
             + " | ".join(v.replace("_", " ") for v in verdicts) + " |",
             "|---|" + "---|" * len(verdicts)]
    for k, counts in nodes["verdict_counts"].items():
        lines.append(f"| {k} | " + " | ".join(str(counts.get(v, 0)) for v in verdicts) + " |")
    return lines
