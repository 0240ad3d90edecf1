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
