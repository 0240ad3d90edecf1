"""Report sections beyond the paper's: Table 3 over every window, the FRF, the long contact run.

Each function takes the experiments' summaries (``summary.json`` contents)
and returns Markdown lines; ``report.write_report`` strings them together.
"""

from __future__ import annotations

from app.choices import DEFAULT_RENDERING

#: The project's Table 3 targets over the whole spread [%].
TABLE3_TARGETS = {"sensor": {"M": 5.0, "D": 2.0, "K": 1.0},
                  "observer": {"M": 10.0, "D": 4.0, "K": 2.0}}
CHATTER_TARGET_N = 0.5
Y_ERROR_TARGET_MM = 1.0


def _f(x, digits=1) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def _met(value: float, target: float) -> str:
    return "met" if value <= target else "**missed**"


def table3_spread_lines(contact: dict, frf: dict | None, prefix: str = "") -> list[str]:
    """Table 3 as min-max (median) over every window, the single window, and the FRF fit."""
    any_run = next(iter(contact["runs"].values()))
    spread0 = any_run["table3_spread"]
    trims = ", ".join(f"{1000 * t:g}" for t in spread0["trims_s"])
    lines = ["", f"## Table 3 over every window ({spread0['intervals']} contacts, trims {trims} ms)", "",
             f"Least squares of eq. 18 in z over each contact and over all of them at once, at every "
             f"trim ({spread0['windows']} windows per force source): min-max (median) of the "
             "identified values, the largest error over the windows against the target; then "
             "the single window of the first version (last contact, 50 ms trim) and the fit of "
             "the in-contact FRF (`experiment frf`, section 5.3 set, 0.1-3 Hz), which depends on "
             "no window.", ""]
    return lines + table3_spread_table(contact, frf)


def table3_spread_table(contact: dict, frf: dict | None) -> list[str]:
    """The table of :func:`table3_spread_lines`: every window's spread, the single window, the FRF fit."""
    desired = contact["desired"]
    lines = ["| | M_d (N s²/m) | D_d (N s/m) | K_d (N/m) | worst error M / D / K (target) |",
             "|---|---|---|---|---|",
             f"| Desired | {_f(desired['M'])} | {_f(desired['D'])} | {_f(desired['K'])} | |"]
    for src in ("sensor", "observer"):
        run = contact["runs"].get(src)
        if not run or "table3_spread" not in run:
            continue
        sp = run["table3_spread"]["spread"]
        tgt = TABLE3_TARGETS[src]
        cells = [f"{_f(sp[p]['min'])}-{_f(sp[p]['max'])} ({_f(sp[p]['median'])})" for p in ("M", "D", "K")]
        worst = " / ".join(f"{_f(sp[p]['max_error_pct'])} % ({tgt[p]:g} %, {_met(sp[p]['max_error_pct'], tgt[p])})"
                           for p in ("M", "D", "K"))
        lines.append(f"| {src}, every window | " + " | ".join(cells) + f" | {worst} |")
        one = run["table3"]
        lines.append(f"| {src}, last contact, 50 ms | " + " | ".join(
            f"{_f(one['identified'][p])} ({_f(one['error_pct'][p])} %)" for p in ("M", "D", "K")) + " | |")
        fit = _frf_fit(frf, src)
        if fit:
            err = {p: 100 * abs(fit[p] - desired[p]) / desired[p] for p in ("M", "D", "K")}
            lines.append(f"| {src}, in-contact FRF fit | " + " | ".join(
                f"{_f(fit[p])} ({_f(err[p])} %)" for p in ("M", "D", "K")) + " | |")
    return lines


def _frf_fit(frf: dict | None, source: str) -> dict | None:
    try:
        return frf["runs"]["section53"]["contact"][source]["z"]["fit"]
    except (KeyError, TypeError):
        return None


def frf_lines(frf: dict, prefix: str = "frf/") -> list[str]:
    """Per set, condition and source: per axis, the band within 1 dB and 5 deg, and the worst line;
    then the fitted M, D, K, the held arm's limit and the lag of the force the admittance read."""
    lo, hi = frf["target_band_hz"]
    name = frf.get("rendering", DEFAULT_RENDERING)
    lines = ["", f"## Rendered admittance: frequency response, the {name} rendering "
             f"(`experiment frf --rendering {name}`)", "",
             f"Multisine human force, lines every {1 / frf['period_s']:g} Hz over 0.1-5 Hz (x, y, z on "
             f"interleaved lines), {frf['periods']} periods of {frf['period_s']:g} s, the first dropped; "
             "H1 estimate of X/F (true tool position over true external force). Per axis: the "
             "frequency up to which every line is within 1 dB and 5° of the desired "
             f"1/(K - M w² + j D w), then the worst magnitude and phase error over {lo:g}-{hi:g} Hz "
             "and the lowest coherence there. Target: within 1 dB and 5° up to 3 Hz, "
             "observer-fed.", ""] + frf_band_table(frf)
    lines += ["", "Fitted M, D, K (least squares on 1/H over "
              f"{frf['fit_band_hz'][0]:g}-{frf['fit_band_hz'][1]:g} Hz), observer-fed:", ""]
    lines += frf_fit_table(frf)
    lines += _held_lines(frf) + _force_read_lines(frf)
    lines.append("")
    for set_name, conditions in frf["runs"].items():
        for cond, _ in _measured(conditions):
            lines += [f"![frf {set_name} {cond}]({prefix}frf_{set_name}_{cond}.png)", ""]
    return lines


def frf_band_table(frf: dict) -> list[str]:
    """Per set, condition and source: the band within 1 dB and 5 deg, the worst line, the coherence."""
    lines = ["| set | condition | source | x | y | z |", "|---|---|---|---|---|---|"]
    for set_name, conditions in frf["runs"].items():
        for cond, sources in _measured(conditions):
            for src, run in sources.items():
                cells = []
                for ax in "xyz":
                    a = run[ax]
                    cells.append(f"{_f(a['valid_up_to_hz'])} Hz; {_f(a['max_abs_db_to_3hz'])} dB, "
                                 f"{_f(a['max_abs_deg_to_3hz'], 0)}°; γ² {_f(a['min_coherence_to_3hz'], 2)}")
                note = ""
                if cond == "contact" and run.get("contact_fraction", 1.0) < 0.999:
                    note = f" (in contact {100 * run['contact_fraction']:.0f} % of the time)"
                if run.get("saturated_tick_fraction", 0.0) >= 0.001:
                    note += f" (a motor at peak torque in {100 * run['saturated_tick_fraction']:.1f} % of ticks)"
                lines.append(f"| {set_name} | {cond}{note} | {src} | " + " | ".join(cells) + " |")
    for key, reason in frf.get("refused", {}).items():
        set_name, cond, src = key.split("/")
        lines.append(f"| {set_name} | {cond} | {src} | refused: {reason} | | |")
    return lines


def frf_fit_table(frf: dict) -> list[str]:
    """The fitted M, D, K per set and condition, observer-fed, beside the desired."""
    lines = ["| set | condition | x: M / D / K | y | z | desired x | y | z |",
             "|---|---|---|---|---|---|---|---|"]
    for set_name, conditions in frf["runs"].items():
        for cond, sources in _measured(conditions):
            run = sources.get("observer")
            if not run:
                continue
            fits = [f"{_f(run[a]['fit']['M'])} / {_f(run[a]['fit']['D'])} / {_f(run[a]['fit']['K'], 0)}" for a in "xyz"]
            want = [f"{run[a]['desired']['M']:g} / {run[a]['desired']['D']:g} / {run[a]['desired']['K']:g}" for a in "xyz"]
            lines.append(f"| {set_name} | {cond} | " + " | ".join(fits + want) + " |")
    return lines


def _measured(conditions: dict):
    return [(c, runs) for c, runs in conditions.items() if c != "held"]


def _held_rows(frf: dict) -> list:
    return [(s, src, run) for s, conds in frf["runs"].items()
            for src, run in conds.get("held", {}).items()]


def _held_lines(frf: dict) -> list[str]:
    """The inner loop's own compliance against each set's desired admittance."""
    if not _held_rows(frf):
        return []
    return ["", "The held arm (free space, M_d, D_d, K_d x 1000, so the admittance barely moves "
             "the target): |X/F| is what the arm yields around its target. Per axis, the "
             "frequency up to which it stays below tan 5° = 0.087 of the set's |H_d| (then "
             "no phase of the two can put the rendering 5° off), and the largest ratio over "
             f"{frf['target_band_hz'][0]:g}-{frf['target_band_hz'][1]:g} Hz:", ""] + held_table(frf)


def held_table(frf: dict) -> list[str]:
    """The held arm's yield against tan 5 deg of each set's |H_d|, per set, source and axis."""
    lines = ["| set | source | x | y | z |", "|---|---|---|---|---|"]
    lo, hi = frf["target_band_hz"]
    for s, src, run in _held_rows(frf):
        cells = []
        for ax in "xyz":
            a = run[ax]
            f = a["frequency_hz"]
            band = [r for fr, r in zip(f, a["limit_ratio"]) if lo <= fr <= hi + 1e-9]
            cells.append(f"{_f(a['limit_up_to_hz'])} Hz; max {_f(max(band), 2)}")
        lines.append(f"| {s} | {src} | " + " | ".join(cells) + " |")
    return lines


def _force_read_rows(frf: dict) -> list:
    rows = []
    for s, conds in frf["runs"].items():
        run = conds.get("free", {}).get("observer")
        if run and "force_read_deg" in run["x"]:
            rows.append((s, run))
    return rows


def _force_read_lines(frf: dict) -> list[str]:
    """Gain and lag of the force the admittance read, against the true force (free space)."""
    if not _force_read_rows(frf):
        return []
    return ["", "The force the admittance read against the true force, observer-fed, free "
            "space (its error at 1 Hz and 3 Hz, the line nearest each):", ""] + force_read_table(frf)


def force_read_table(frf: dict) -> list[str]:
    """The force the admittance read against the true one at 1 and 3 Hz, observer-fed, free space."""
    lines = ["| set | x at 1 / 3 Hz | y | z |", "|---|---|---|---|"]
    for s, run in _force_read_rows(frf):
        cells = []
        for ax in "xyz":
            a = run[ax]
            f = list(a["frequency_hz"])
            parts = []
            for want in (1.0, 3.0):
                i = min(range(len(f)), key=lambda j: abs(f[j] - want))
                parts.append(f"{_f(a['force_read_db'][i])} dB, {_f(a['force_read_deg'][i], 0)}°")
            cells.append(" / ".join(parts))
        lines.append(f"| {s} | " + " | ".join(cells) + " |")
    return lines


def long_contact_lines(long: dict, prefix: str = "contact_long/") -> list[str]:
    """Chatter per contact, y error, adapted parameters against their bounds."""
    lines = ["", f"## Long contact: section 5.3 for {long['duration_s']:g} s", "",
             "Chatter metric: RMS of the zero-phase 20-80 Hz band-pass of the true contact force "
             f"(z), contact by contact (target < {CHATTER_TARGET_N} N in every contact). Margins: "
             "the smallest distance of any adapted parameter of a family to its upper bound over "
             "the run, as a fraction of its bound box (0 = at the bound).", ""]
    lines += long_contact_table(long) + [""] + long_contact_notes(long)
    lines.append("")
    for src in long["runs"]:
        lines += [f"![long contact {src}]({prefix}{src}/contact_chatter_{src}.png)", ""]
    return lines


def long_contact_table(long: dict) -> list[str]:
    """Per force source: band RMS per contact, y error, each family's smallest upper margin."""
    lines = ["| source | band RMS per contact [N] | max y error [mm] | link friction | motor side | "
             "link/object inertia | joint stiffness | joint-2 f_cq at end / bound [N m] |",
             "|---|---|---|---|---|---|---|---|"]
    for src, run in long["runs"].items():
        rms = run["chatter_band_rms_per_contact"]
        fam = run["adaptation"]["families"]
        margins = [_f(fam[k]["min_upper_margin_over_run"], 3) for k in
                   ("link_friction", "motor_side", "link_object_inertia", "joint_stiffness")]
        y = 1000 * run["max_y_error_in_contact"]
        coulomb = run["adaptation"]["link_coulomb_at_end"][1]
        bound = run["adaptation"]["link_coulomb_upper"][1]
        lines.append(f"| {src} | {', '.join(_f(r, 2) for r in rms)} (max {_f(max(rms), 2)}, "
                     f"{_met(max(rms), CHATTER_TARGET_N)}) | {_f(y, 2)} ({_met(y, Y_ERROR_TARGET_MM)}) | "
                     + " | ".join(margins) + f" | {_f(coulomb, 2)} / {_f(bound, 1)} |")
    return lines


def long_contact_notes(long: dict) -> list[str]:
    """Per force source, in words: the estimates at a bound at the end, the tool's oscillation."""
    lines = []
    for src, run in long["runs"].items():
        at = run["adaptation"]["at_bound_at_end"]
        upper = [a for a in at if a["side"] == "upper"]
        lower = [a for a in at if a["side"] == "lower"]
        lines.append(f"- {src}: at the end {len(upper)} parameter(s) at an upper bound"
                     + (" (" + ", ".join(f"{a['family']}{a['index']} = {a['value']:.3g}" for a in upper) + ")"
                        if upper else "")
                     + f", {len(lower)} at a lower bound"
                     + (" (" + ", ".join(f"{a['family']}{a['index']} = {a['value']:.2g}, started at {a['start']:.2g}"
                                         for a in lower) + ")" if lower else "")
                     + "".join(_lower_margin_trend(k, run["adaptation"]["families"][k])
                               for k in dict.fromkeys(a["family"] for a in lower)) + "; "
                     + _last_at_bound(run["adaptation"]["families"]) + ".")
    lines.append("")
    for src, run in long["runs"].items():
        if "tool_oscillation" in run:
            lines.append(f"- {src}: " + tool_oscillation_words(run["tool_oscillation"]) + ".")
    return lines


def tool_oscillation_words(osc: dict) -> str:
    """The tool error's band-passed oscillation (``contact.analyse``) in words."""
    lo, hi = osc["band_hz"]
    return (f"tool error {lo:g}-{hi:g} Hz, RMS per second after {osc['after_s']:g} s, at most "
            f"{_f(1000 * osc['max_rms_after_start'], 3)} mm ({osc['worst_axis']}, largest line "
            f"{_f(osc['peak_hz'], 1)} Hz), in the last second "
            + " / ".join(_f(1000 * v, 3) for v in osc["last_s_rms"].values()) + " mm (x / y / z)")


def _lower_margin_trend(name: str, family: dict) -> str:
    """How ``name``'s smallest margin to a lower bound moved over the second half, in words."""
    half, end = family.get("lower_margin_at_half_run"), family["lower_margin_at_end"]
    if half is None:
        return ""
    verb = "rising" if end > half else "not rising"
    return (f"; {name}'s smallest margin to a lower bound {verb} from {half:.2g} of its box "
            f"at half the run to {end:.2g} at the end")


def _last_at_bound(families: dict) -> str:
    """The last sample each family had an entry at a bound, in words."""
    last = {k: v.get("last_at_bound_s") for k, v in families.items()}
    touched = {k: t for k, t in last.items() if t is not None}
    if not touched:
        return "no estimate touched a bound during the run"
    return "last sample at a bound: " + ", ".join(f"{k} {t:.2f} s" for k, t in touched.items())
