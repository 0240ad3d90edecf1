"""Tables of the estimates in use: the joint stiffness over soaks, where its steps came
from, and the static friction the observer cannot see. Rendered from their JSON files.

Each function takes the loaded files and returns Markdown lines;
``vdc_tables.TABLES`` names the files and the command.
"""

from __future__ import annotations


def kf_soak(*runs: dict) -> list[str]:
    """`vdc-lab soak --json`: per joint, k_f_hat / k_f over each run (lowest-highest, end)."""
    names = [f"seed {i} ({r['simulated_s'] / 60.0:.3g} min"
             f"{'' if r.get('complete', True) else ', stopped early'})" for i, r in enumerate(runs)]
    lines = ["| joint | true k_f / nominal | " + " | ".join(names) + " | bound touched |",
             "|---" * (len(runs) + 3) + "|"]
    for j, truth in enumerate(runs[0]["kf_true_over_nominal"]):
        cells = [f"{r['kf_hat_true_min'][j]:.3f}-{r['kf_hat_true_max'][j]:.3f} "
                 f"({r['kf_hat_true_end'][j]:.3f})" for r in runs]
        touched = any(r["kf_bound_touched"][j] for r in runs)
        lines.append(f"| {j + 1} | {truth:.3f} | " + " | ".join(cells)
                     + f" | {'**yes**' if touched else 'no'} |")
    lines.append("| worst \\|k_f_hat / k_f - 1\\| | | " + " | ".join(
        f"{100 * r['kf_hat_worst_error']:.1f} %" for r in runs) + " | |")
    return lines + ["", "k_f_hat / k_f over the simulated minutes of random use in each "
                    "column's head, checked every tick: lowest-highest "
                    "(at the end); k_f_hat starts at the nominal k_f, the bounds are ±50 % of it."]


def kf_drift(run: dict) -> list[str]:
    """`benchmarks.kf_drift`: per joint, the change of k_f_hat / k_f each term of s_kf asked
    for, and the steps it took toward and away from the true k_f."""
    terms = [("sum_velocity", "eq. 40's velocity term"),
             ("sum_deflection_stiffness", "deflection term: the stiffness error"),
             ("sum_deflection_sensors", "deflection term: the sensors' errors"),
             ("sum_toward_truth", "steps toward the truth"),
             ("sum_away_from_truth", "steps away from it")]
    if "sum_deflection_stiffness" not in run:  # behind a dead zone the split is not exact
        terms.insert(1, ("sum_deflection", "deflection term"))
    terms = [(k, label) for k, label in terms if k in run]
    lines = ["| joint | start | end | " + " | ".join(label for _, label in terms) + " |",
             "|---" * (len(terms) + 3) + "|"]
    away = "ticks_stepping_away" in run
    if away:
        lines[0] += " ticks stepping away |"
        lines[1] += "---|"
    for j, start in enumerate(run["kf_start_over_true"]):
        lines.append(f"| {j + 1} | {start:.3f} | {run['kf_end_over_true'][j]:.3f} | "
                     + " | ".join(f"{run[k][j]:+.4f}" for k, _ in terms) + " |"
                     + (f" {run['ticks_stepping_away'][j]} |" if away else ""))
    return lines + ["", f"k_f_hat / k_f, and the sum of what each term asked for (before the "
                    f"projection), over {run['minutes']:g} simulated minutes of the soak's random "
                    f"use, seed {run['seed']}, law `{run['kf_law']}`."]


def kf_laws(*runs: dict) -> list[str]:
    """`benchmarks.kf_drift`, one run per law: per joint, k_f_hat / k_f at the start and the
    end of each, and how many ticks stepped away from the true k_f."""
    laws = [f"`{r['kf_law']}`" for r in runs]
    lines = ["| joint | start | " + " | ".join(f"end, {law} | ticks stepping away, {law}"
                                            for law in laws) + " |",
             "|---" * (2 * len(runs) + 2) + "|"]
    for j, start in enumerate(runs[0]["kf_start_over_true"]):
        lines.append(f"| {j + 1} | {start:.3f} | " + " | ".join(
            f"{r['kf_end_over_true'][j]:.3f} | {r['ticks_stepping_away'][j]}" for r in runs) + " |")
    run = runs[0]
    return lines + ["", f"k_f_hat / k_f over {run['minutes']:g} simulated minute(s) of "
                    f"`--use {run.get('use', 'soak')}`, seed {run['seed']}."]


def static_friction(study: dict, which: str) -> list[str]:
    """`vdc-lab study sensing --only static_friction`: the friction mismatch split by held/sliding."""
    b = study["static_friction"][which]
    lines = ["| | " + " | ".join(b["axes"]) + " |", "|---" * (len(b["axes"]) + 1) + "|"]
    for key, label in (("observer_error_rms_pct", "observer error"),
                       ("friction_mismatch_rms_pct", "unmodelled friction alone"),
                       ("static_friction_rms_pct", "its part while a joint is held still"),
                       ("sliding_friction_rms_pct", "its part while the joints slide"),
                       ("without_static_rms_pct", "error without the held part"),
                       ("without_sliding_rms_pct", "error without the sliding part")):
        lines.append(f"| {label} | " + " | ".join(f"{v:.2f}" for v in b[key]) + " |")
    held = ", ".join(f"{100 * v:.0f}" for v in b["held_tick_fraction"])
    return lines + ["", f"RMS error in % of the peak. Share of ticks each joint (1-7) was held "
                    f"by its link friction: {held} %."]


_CLASSES = {"eq8": "eq. 8", "load": "load-dependent"}


def friction_models(study: dict) -> list[str]:
    """`vdc-lab study friction`: Table 2 and the six-axis RMS error per robot and friction class."""
    run = study["observer_models"]
    robots = run["robots"]
    first = next(iter(robots.values()))
    t2, six = list(first["eq8"]["table2"]), list(first["eq8"]["six_axis"])
    lines = ["| robot | observer friction | Table 2 " + " / ".join(t2) + " [%] | six-axis "
             + " / ".join(six) + " [%] |", "|---|---|---|---|"]

    def cells(values: dict, keys: list[str], limits) -> str:
        return " / ".join(f"**{values[k]:.2f}**" if values[k] > limits(k) else f"{values[k]:.2f}"
                          for k in keys)

    target = run["targets_pct"]
    t2_limit = lambda k: target["table2"]  # noqa: E731
    six_limit = lambda k: target["six_axis"]["moment" if k.startswith("n") else "force"]  # noqa: E731
    for name, r in list(robots.items()) + [("worst", run["worst"])]:
        for m, label in _CLASSES.items():
            lines.append(f"| {name} | {label} | {cells(r[m]['table2'], t2, t2_limit)} | "
                         f"{cells(r[m]['six_axis'], six, six_limit)} |")
    return lines + ["", f"RMS error as % of the peak, observer-fed ({run['recipe']} recipe), each "
                    f"robot (`model_error.seed`) identified on its own ({run['identify_s']:g} s "
                    "excitation); **bold**: above the target (Table 2: 3 %; six-axis: forces 3 %, "
                    "moments 5 %)."]


def friction_held_out(study: dict) -> list[str]:
    """`vdc-lab study friction`: each class's residual on an excitation no fit saw, per joint."""
    robots = study["observer_models"]["robots"]
    lines = ["| observer friction | " + " | ".join(f"joint {j}" for j in range(1, 8)) + " |",
             "|---" * 8 + "|"]
    for m, label in _CLASSES.items():
        per_joint = zip(*(r["held_out_residual_rms_Nm"][m] for r in robots.values()))
        lines.append(f"| {label} | " + " | ".join(
            f"{min(v):.3f}-{max(v):.3f}" for v in per_joint) + " |")
    mu = zip(*(r["identified_load"] for r in robots.values()))
    lines.append("| identified mu [-] | " + " | ".join(f"{min(v):.3f}-{max(v):.3f}" for v in mu)
                 + " |")
    return lines + ["", "Residual RMS [N m] of the identified model (the friction class plus the "
                    "nominal rigid-body model) on an excitation of another seed that no fit saw, "
                    f"min-max over robots {', '.join(robots)}; last row: the load coefficients "
                    "the load-dependent class identified."]


def table2_recipes(*summaries: dict) -> list[str]:
    """`vdc-lab experiment estimation --observer-recipe R --seed S`: Table 2's RMS error per
    axis [% of the peak] per recipe and seed, and each recipe's worst over the seeds."""
    axes = ("x", "y", "z", "rx")
    lines = ["| observer recipe | seed | " + " / ".join(axes) + " [%] | mean [%] |",
             "|---|---|---|---|"]
    by_recipe: dict[str, list[list[float]]] = {}
    for s in summaries:
        pct = [s["axes"][a]["vs_truth"]["rms_error_pct"] for a in axes]
        by_recipe.setdefault(s["observer"]["recipe"], []).append(pct)
        lines.append(f"| {s['observer']['recipe']} | {s['seed']} | "
                     + " / ".join(f"{v:.2f}" for v in pct) + f" | {sum(pct) / len(pct):.2f} |")
    for recipe, rows in by_recipe.items():
        worst = [max(col) for col in zip(*rows)]
        lines.append(f"| {recipe} | worst | " + " / ".join(f"{v:.2f}" for v in worst)
                     + f" | {max(sum(r) / len(r) for r in rows):.2f} |")
    return lines + ["", "RMS error against the ground truth as % of the peak (Table 2's "
                    "protocol, the plant of each seed), the observer with each recipe of the "
                    "shipped identification (`app.choices.OBSERVER_RECIPES`); the summaries "
                    "record the recipe."]


_BASELINES = {"shipped": "as shipped ({recipe}, {friction_model} class)",
              "identified_recipe": "the other recipe ({other}), same class",  # files before
              "other_recipe": "the other recipe ({other}), same class",
              "eq8_identified": "eq. 8 as identified ({recipe})",
              "eq8_before": "eq. 8 as identified ({before}): the model before",
              "eq8_nominal": "eq. 8, the description's friction, nominal URDF",
              "no_friction": "no friction, nominal URDF"}


def friction_baseline(study: dict, quick: bool = False) -> list[str]:
    """`vdc-lab study friction_baseline`: per robot, the held-out six-axis RMS error of the
    observer with each model, and the worst of the robots (``quick``: at the test's scale)."""
    runs = study["quick"] if quick else study
    robots = {k[len("robot_"):]: v for k, v in sorted(runs.items()) if k.startswith("robot_")}
    axes = list(study["peaks"])
    other = "identified" if study["recipe"] == "nominal_inertia" else "nominal_inertia"
    labels = {m: _BASELINES[m].format(recipe=study["recipe"], other=other,
                                      before=study.get("before_recipe", study["recipe"]),
                                      friction_model=study["friction_model"])
              for m in study["models"]}
    lines = ["| robot | mu kept on joints | observer model | " + " / ".join(axes)
             + " [%] | mean [%] |", "|---|---|---|---|---|"]
    for name, r in robots.items():
        kept = ", ".join(str(j) for j in r["load_joints"]) or "none"
        for m, label in labels.items():
            e = r["errors_pct"][m]
            lines.append(f"| {name} | {kept} | {label} | "
                         + " / ".join(f"{e[a]:.2f}" for a in axes) + f" | {e['mean']:.2f} |")
    for m, label in labels.items():
        worst = [max(r["errors_pct"][m][a] for r in robots.values()) for a in axes]
        lines.append(f"| worst | | {label} | " + " / ".join(f"{v:.2f}" for v in worst)
                     + f" | {max(r['errors_pct'][m]['mean'] for r in robots.values()):.2f} |")
    wins = {m: sum(r["errors_pct"]["shipped"]["mean"] < r["errors_pct"][m]["mean"]
                   for r in robots.values()) for m in labels if m != "shipped"}
    durations = sorted({r["duration_s"] for r in robots.values()})
    identify = sorted({r["identify_s"] for r in robots.values()})
    return lines + ["", "RMS error as % of the peak on the six-axis interaction no "
                    f"identification saw (multisine seed {study['seed']}, "
                    f"{'/'.join(f'{d:g}' for d in durations)} s), one closed loop fed by the "
                    "ground truth driving one observer per model, each robot "
                    f"(`model_error.seed`) identified on its own "
                    f"({'/'.join(f'{d:g}' for d in identify)} s excitation); mean: over the six "
                    "axes. "
                    "Robots on which the shipped model's mean is below each other model's: "
                    + "; ".join(f"{labels[m]}, {n} of {len(robots)}" for m, n in wins.items())
                    + "."]


def identified_prior(study: dict) -> list[str]:
    """`vdc-lab study identified_prior`: per arm and sigma_tau, the held-out residual, the
    joint-space inertia against the URDF and the saturation of a short six-axis run."""
    arms = [a for a in ("gen3", "fr3", "ur5") if a in study]
    lines = ["| arm | sigma_tau [N m] | held-out residual RMS [N m] | fit residual RMS [N m] | "
             "max \\|M_ii / M_nom,ii - 1\\|: home / held-out poses | ticks at a peak torque | "
             "largest observer error [N, N m] |", "|---|---|---|---|---|---|---|"]
    for arm in arms:
        r = study[arm]
        ref = r["nominal_inertia"]
        lines.append(f"| {arm} | nominal_inertia | {ref['held_out_rms_over_joints_Nm']:.4f} | "
                     f"{_joint_rms(ref['fit_residual_rms_Nm']):.4f} | 0 / 0 | - | - |")
        for sigma, row in r["sigmas"].items():
            mark = "**" if sigma == r["chosen"] else ""
            label = _PRIOR_ROW_LABELS.get(sigma, "{sigma}").format(
                sigma=sigma, value=row["torque_noise_std_Nm"], times=row.get("times_misfit"))
            lines.append(
                f"| {arm} | {mark}{label}{mark} | {row['held_out_rms_over_joints_Nm']:.4f} | "
                f"{_joint_rms(row['fit_residual_rms_Nm']):.4f} | "
                f"{row['diagonal_deviation_at_home']:.3f} / "
                f"{row['diagonal_deviation_held_out_poses']:.3f} | "
                f"{100 * row['saturated_tick_fraction']:.1f} % | "
                f"{row['max_force_error_N']:.1f}, {row['max_moment_error_Nm']:.2f} |")
    notes = "; ".join(
        f"{arm}: per joint RMS {_list(study[arm]['nominal_inertia']['fit_residual_rms_Nm'], 3)} "
        f"N m over {_list(study[arm]['nominal_inertia']['fit_residual_autocorrelation_samples'], 0)} "
        f"samples, so {_list(study[arm]['nominal_inertia']['effective_sigma_Nm'], 2)} N m "
        "per independent sample" for arm in arms)
    return lines + ["", f"Residual RMS over the joints; held-out: the excitation of seed "
                    f"{study['held_out_seed']} no fit saw. Saturation and observer error: the "
                    f"first {study['seconds']:g} s of the six-axis protocol with that model. "
                    "**Bold**: the grid's least held-out residual with no tick at a peak torque "
                    "(`studies.identified_prior.choose`). One-standard-error rule: the weight "
                    "`vdc-lab identify` picks and ships (`app.identification.prior_weight`; "
                    f"the shipped models' {_shipped(study, arms)} N m); misfit: the misfit per "
                    "independent sample that fit measures (`misfit_per_independent_sample`), "
                    "the rule before the cross-validation. What the nominal_inertia recipe leaves on the fitted excitation "
                    f"({1e3 * study[arms[0]]['nominal_inertia']['sample_period_s']:g} ms samples): "
                    f"{notes}; the torque sensors' noise after the processing: "
                    f"{study[arms[0]]['sensor_noise_processed_Nm']:.3f} N m."]


#: The identified_prior rows that are not a fixed sigma_tau (``studies.identified_prior``).
_PRIOR_ROW_LABELS = {"one_standard_error": "one-standard-error rule: {value:.3g} (x{times:g} misfit)",
                     "misfit": "misfit: {value:.3g}"}


def _shipped(study: dict, arms) -> str:
    return " / ".join(f"{study[a]['shipped_torque_noise_std_Nm']:.3g}" for a in arms
                      if "shipped_torque_noise_std_Nm" in study[a])


def _joint_rms(values) -> float:
    return float(sum(v * v for v in values) / len(values)) ** 0.5


def _list(values, digits: int) -> str:
    return ", ".join(f"{v:.{digits}f}" for v in values)


def identified_prior_weight(*docs: dict) -> list[str]:
    """The shipped identified models' prior weight (``vdc-lab identify``): per model the
    measured misfit, each candidate's validation residual on the excitation's last third,
    the least's standard error, the one-standard-error rule's choice, and what the fit then
    leaves on the held-out excitation."""
    lines = ["| model | misfit per independent sample [N m] | validation RMS per candidate "
             "sigma_tau [N m]: value (x misfit) | least + one standard error [N m] | chosen "
             "sigma_tau [N m] (x misfit) | held-out residual RMS, identified / "
             "nominal_inertia [N m] | gravity error RMS, worst joint: identified / nominal "
             "URDF [N m] |", "|---|---|---|---|---|---|---|"]
    for doc in docs:
        fit = doc["fit"]
        selection = fit["friction_structure_selection"]
        misfit = selection["misfit_per_independent_sample_Nm"]
        chosen = fit["torque_noise_std_Nm"]
        scores = selection["prior_weight_validation_rms_Nm"]
        least = min(scores, key=scores.get)
        se = selection["prior_weight_validation_standard_error_Nm"][least]
        cells = []
        for sigma, rms in scores.items():
            cell = (f"{float(sigma):.3g} (x{float(sigma) / misfit:.3g}): {rms:.4f}"
                    + (" (least)" if sigma == least else ""))
            cells.append(f"**{cell}**" if abs(float(sigma) - chosen) <= 1e-3 * chosen else cell)
        held = doc["held_out_validation"]["residual_rms_Nm"]["load"]
        val = doc["validation"]
        name = doc["robot"] + (" (ideal plant)" if doc["provenance"]["plant"]["simulation"]
                               .get("ideal_sensors") else "")
        lines.append(f"| {name} | {misfit:.3g} | {'; '.join(cells)} | {scores[least]:.4f} + "
                     f"{se:.4f} | {chosen:.3g} (x{chosen / misfit:.3g}) | "
                     f"{_joint_rms(held['identified']):.4f} / "
                     f"{_joint_rms(held['nominal_inertia']):.4f} | "
                     f"{max(val['gravity_error_rms_identified_Nm']):.3f} / "
                     f"{max(val['gravity_error_rms_nominal_Nm']):.3f} |")
    return lines + ["", "Validation: the candidates fitted on the first two thirds of the 60 s "
                    "excitation (seed 0), graded on the last third (RMS over the samples and "
                    "joints); its standard error counts the residual's correlation in time. "
                    "**Bold**: the one-standard-error rule's choice, the largest sigma_tau "
                    "within one standard error of the least, the weight the shipped fit uses "
                    "(`app.identification.prior_weight`). Held-out: the excitation of seed 1000 "
                    "no fit saw, RMS over the joints, the load-dependent class. Gravity: at 40 "
                    "random poses against the plant's (relative to home where the sensors were "
                    "zeroed)."]
