"""Tables of the studies (``vdc-lab study ...``), rendered from their JSON files.

Each function takes the loaded files (seed 0 first where a table spans seeds) and
returns Markdown lines; ``vdc_tables.TABLES`` names the files and the command.
"""

from __future__ import annotations

import statistics


def _hz(values: list[float], digits: int = 1) -> str:
    lo, hi = (round(min(values), digits), round(max(values), digits))
    return f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"


def rendering_ablation(*seeds: dict) -> list[str]:
    """`vdc-lab study rendering`: per variant and set, band x / y / z over seeds, saturation, mean M."""
    first = seeds[0]["ablation"]
    sets = list(dict.fromkeys(c["set"] for c in first["cells"]))
    lines = ["| variant of the compensated rendering | " + " | ".join(sets) + " |",
             "|---" * (len(sets) + 1) + "|"]
    for variant in first["variants"]:
        cells = []
        for s in sets:
            runs = [c for seed in seeds for c in seed["ablation"]["cells"]
                    if c["set"] == s and c["variant"] == variant]
            band = " / ".join(_hz([r[a]["valid_up_to_hz"] for r in runs]) for a in "xyz")
            sat = max(r["saturated_tick_fraction"] for r in runs)
            mass = " / ".join(f"{statistics.mean(r[a]['fit']['M'] for r in runs):.0f}" for a in "xyz")
            cells.append(band + (f" (sat. {100 * sat:.0f} %)" if sat >= 0.005 else "") + f"; M {mass}")
        lines.append(f"| {variant} | " + " | ".join(cells) + " |")
    n = len(seeds)
    return lines + ["", f"Band where the target holds, x / y / z [Hz], min-max over seeds 0-{n - 1}; the "
                    "largest share of ticks with a motor at its peak torque when any; the fitted M per "
                    f"axis, mean over the seeds ({first['condition']}, {first['source']}-fed)."]


def _pct_range(values: list[float]) -> str:
    return f"{100 * min(values):+.1f} to {100 * max(values):+.1f} %"


def statics(study: dict) -> list[str]:
    """`vdc-lab study statics`: a constant push on five robots, averaged over the hunting."""
    robots = study["robots"]
    lines = ["| push along | mean over 10-30 s vs f/K_d | 1 s means, range | peak-to-peak | cycle | "
             "largest mean force off axis |", "|---|---|---|---|---|---|"]
    for a in "xyz":
        rs = [r[a] for r in robots.values()]
        lines.append(
            f"| {a} | {_pct_range([r['statics_error'] for r in rs])} | "
            f"{100 * min(r['one_second_range'][0] for r in rs):+.1f} to "
            f"{100 * max(r['one_second_range'][1] for r in rs):+.1f} % | "
            f"{min(r['hunting_p2p_n'] for r in rs):.2f}-{max(r['hunting_p2p_n'] for r in rs):.2f} N | "
            f"{_hz([r['hunting_hz'] for r in rs], 2)} Hz | {max(r['off_axis_n'] for r in rs):.2f} N |")
    return lines + ["", f"Robots {', '.join(robots)} (`model_error.seed`), truth-fed."]


def statics_friction(study: dict) -> list[str]:
    """`vdc-lab study statics`: robot 1's push with one plant change at a time."""
    f = study["friction"]
    lines = ["| plant (robot " + str(f["robot"]) + ") | axis | mean vs f/K_d | 1 s means, range | "
             "peak-to-peak |", "|---|---|---|---|---|"]
    for variant, axes in f.items():
        if variant == "robot":
            continue
        for a, r in axes.items():
            lo, hi = r["one_second_range"]
            lines.append(f"| {variant.replace('_', ' ')} | {a} | {100 * r['statics_error']:+.1f} % | "
                         f"{100 * lo:+.1f} to {100 * hi:+.1f} % | {r['hunting_p2p_n']:.2f} N |")
    return lines


def friction_scale(study: dict) -> list[str]:
    """`vdc-lab study robustness --only friction_scale`: saturation with the plant's friction scaled."""
    cells = study["friction_scale"]["cells"]
    factors = sorted({c["friction_factor"] for c in cells}, reverse=True)
    rows = list(dict.fromkeys((c["set"], c["rendering"]) for c in cells))
    lines = ["| set, rendering | " + " | ".join(f"friction x {f:g}" for f in factors) + " |",
             "|---" * (len(factors) + 1) + "|"]
    for s, r in rows:
        cell = {c["friction_factor"]: c for c in cells if c["set"] == s and c["rendering"] == r}
        out = []
        for f in factors:
            c = cell.get(f)
            if c is None:
                out.append("")
                continue
            sat = c["saturated_tick_fraction"]
            out.append(f"{100 * sat:.1f} %" + (f", {1000 * c['max_excursion_m']:.0f} mm" if sat > 0.01 else ""))
        lines.append(f"| {s}, {r} | " + " | ".join(out) + " |")
    return lines + ["", "Ticks with a motor at >= 99 % of its peak torque (and the tool's largest "
                    "excursion where that is over 1 %), the FRF's 30 s multisine, truth-fed."]


def joint_springs(*seeds: dict) -> list[str]:
    """`vdc-lab study robustness --only joint_springs`: the held arm's yield with stiffer joints."""
    factors = seeds[0]["joint_springs"]["stiffness_factors"]
    lines = ["| joint stiffness | " + " | ".join(f"seed {i}" for i in range(len(seeds))) + " |",
             "|---" * (len(seeds) + 1) + "|"]
    for f in factors:
        cells = []
        for seed in seeds:
            run = seed["joint_springs"]["runs"][f"{f:g}"]
            cells.append(" / ".join(f"{1e6 * run[a]['mean_yield_m_per_n']:.1f}" for a in "xyz"))
        label = "the Gen3's" if f == 1 else f"{f:g} times"
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines + ["", "Mean yield over each axis's lines at 2-3 Hz, x / y / z [µm per N] (held, "
                    "truth-fed, section 5.3 set)."]


def observer_friction(*seeds: dict) -> list[str]:
    """`vdc-lab study robustness --only observer_friction`: the band with the observer's friction replaced."""
    cells0 = seeds[0]["observer_friction"]["cells"]
    frictions = list(dict.fromkeys(c["friction"] for c in cells0))
    rows = list(dict.fromkeys((c["set"], c["condition"]) for c in cells0))
    lines = ["| set | condition | " + " | ".join(frictions) + " |", "|---" * (len(frictions) + 2) + "|"]
    for s, cond in rows:
        out = []
        for fr in frictions:
            per_seed = []
            for seed in seeds:
                c = next(c for c in seed["observer_friction"]["cells"]
                         if c["set"] == s and c["condition"] == cond and c["friction"] == fr)
                per_seed.append(" / ".join(f"{c[a]['valid_up_to_hz']:.1f}" for a in "xyz"))
            out.append(" ; ".join(per_seed))
        lines.append(f"| {s} | {cond} | " + " | ".join(out) + " |")
    return lines + ["", f"Band where the target holds, x / y / z [Hz], seeds 0 ; ... ; {len(seeds) - 1} "
                    f"({seeds[0]['observer_friction']['rendering']} rendering, "
                    f"{seeds[0]['observer_friction']['source']}-fed)."]


def robot_oscillation(study: dict) -> list[str]:
    """`vdc-lab study robustness --only robot_oscillation`: robot 3 under one change at a time."""
    ro = study["robot_oscillation"]
    lines = [f"| robot {ro['robot']}, {ro['duration_s']:g} s, one change at a time | tool error 10-40 Hz, "
             "RMS in the last second (y) | first second (y) |", "|---|---|---|"]
    for name, v in ro["variants"].items():
        peak = v.get("peak_hz_y_last_half")
        lines.append(f"| {name} | {1000 * v['last_s_rms_m']['y']:.3f} mm"
                     + (f", at {peak:.1f} Hz" if peak and v['last_s_rms_m']['y'] > 1e-4 else "")
                     + f" | {1000 * v['first_s_rms_m']['y']:.2f} mm |")
    return lines


def sensing_wrench_filter(study: dict) -> list[str]:
    """`vdc-lab study sensing`: the motor torque's tick-to-tick step per wrench low-pass."""
    lines = ["| wrench low-pass | observer-fed [N m] | F/T-fed [N m] | F/T-fed saturated ticks |",
             "|---|---|---|---|"]
    for cutoff, runs in study["wrench_filter"].items():
        steps = {src: " / ".join(f"{runs[src]['torque_step_p99_Nm'][j]:.2f}" for j in (1, 3, 5))
                 for src in ("observer", "sensor")}
        label = "none" if cutoff.startswith("0 ") else cutoff
        lines.append(f"| {label} | {steps['observer']} | {steps['sensor']} | "
                     f"{100 * runs['sensor']['saturated_tick_fraction']:.0f} % |")
    return lines + ["", "99th percentile of the tick-to-tick motor torque step on joints 2 / 4 / 6, "
                    "drag protocol."]


def sensing_friction_budget(study: dict, which: str) -> list[str]:
    """`vdc-lab study sensing`: the observer's error beside what the unmodelled friction alone makes."""
    b = study["friction_budget"][which]
    lines = ["| | " + " | ".join(b["axes"]) + " |", "|---" * (len(b["axes"]) + 1) + "|"]
    for key, label in (("observer_error_rms_pct", "observer error"),
                       ("friction_mismatch_rms_pct", "unmodelled friction alone"),
                       ("rest_rms_pct", "error without it")):
        lines.append(f"| {label} | " + " | ".join(f"{v:.2f}" for v in b[key]) + " |")
    return lines + ["", "RMS error in % of the peak."]


def given_force_read(frf: dict) -> list[str]:
    """`vdc-lab experiment frf --rendering compensated`: the band with the observer's force error taken out."""
    def band(run: dict | None, key: str | None = None) -> str:
        if not run:
            return "n/a"
        return " / ".join(f"{(run[a][key] if key else run[a])['valid_up_to_hz']:.1f}" for a in "xyz")
    lines = ["| set | as measured, free ; contact | error taken out, free ; contact | truth-fed, free |",
             "|---|---|---|---|"]
    for s, conds in frf["runs"].items():
        free, contact = conds.get("free", {}), conds.get("contact", {})
        fo, co = free.get("observer"), contact.get("observer")
        lines.append(f"| {s} | {band(fo)} ; {band(co)} Hz | {band(fo, 'given_force_read')} ; "
                     f"{band(co, 'given_force_read')} Hz | {band(free.get('truth'))} Hz |")
    return lines


def controllers_tuning(study: dict) -> list[str]:
    """`vdc-lab study controllers --only tuning`: each baseline's free setting on the tuning push."""
    t = study["tuning"]
    names = {"torque_feedback_impedance": "B_th / B", "operational_space_impedance": "damping on",
             "position_admittance": "k_i / k_p [1/s]"}
    lines = ["| law | setting | D_d [N s/m] | stable | motors at the limit | 20-80 Hz torque RMS "
             "[N m] | push vs f/K_d |", "|---|---|---|---|---|---|---|"]
    for r in t["runs"]:
        setting = f"{names[r['law']]} = {r['value']:g}" if not isinstance(r["value"], str) \
            else f"{names[r['law']]} {r['value']}"
        if r["diverged"]:
            lines.append(f"| {r['law']} | {setting} | {r['D_d']:g} | diverged | | | |")
            continue
        lines.append(f"| {r['law']} | {setting} | {r['D_d']:g} | {'yes' if r['stable'] else 'no'} | "
                     f"{100 * r['saturated_fraction']:.1f} % of ticks | {r['ringing_nm']:.3f} | "
                     f"{100 * r['statics_error']:+.1f} % |")
    s = t["set"]
    return lines + ["", f"Tuning push: 10 N on z for 2 s then released, M_d {s['M_d']:g} kg, "
                    f"K_d {s['K_d']:g} N/m, observer-fed, default plant, seed 0; stable = no motor "
                    f"at its limit and the 20-80 Hz RMS of every motor torque under "
                    f"{t['ringing_limit_nm']:g} N m."]


def controllers_statics(study: dict) -> list[str]:
    """`vdc-lab study controllers --only statics`: the tests' push with and without static friction."""
    st = study["statics"]
    lines = ["| law | default plant: x / y / z vs f/K_d | without static friction |", "|---|---|---|"]
    by_law: dict = {}
    for r in st["runs"]:
        by_law.setdefault(r["law"], {})[r["static_friction"]] = r["statics_error"]
    for law, runs in by_law.items():
        cells = [" / ".join(f"{100 * e:+.1f}" for e in runs[k]) + " %" for k in (True, False)]
        lines.append(f"| {law} | {cells[0]} | {cells[1]} |")
    push = ", ".join(f"{f:g}" for f in st["push_n"])
    return lines + ["", f"Push ({push}) N at K_d {st['K_d']:g} N/m on every axis, M_d 2 kg, "
                    "D_d 100 N s/m, truth-fed, mean over 3-5 s after its start "
                    "(`tests/test_controllers.py`'s protocol); without static friction: no "
                    "Coulomb, Stribeck or load-dependent friction on links and motors."]


#: The residual study's ladder steps, as the table names them.
_RESIDUAL_STEPS = {"default": "default",
                   "no_static_friction": "no static friction",
                   "settled": "no static friction, settled",
                   "nominal_robot": "no static friction, settled, nominal robot",
                   "ideal_sensors": "no static friction, settled, nominal robot, ideal sensors"}


def _pct(values: list[float]) -> str:
    return " / ".join(f"{100 * v:+.1f}" for v in values) + " %"


def controllers_residual(study: dict) -> list[str]:
    """`vdc-lab study controllers --only residual`: the impedance laws' push, one cause off at a time."""
    st = study["residual"]
    lines = ["| law | plant | rest at / push settled [s] | `B_th / B` | x / y / z vs f/K_d | "
             "tool drift in the mean window, "
             "largest [mm] | motor torque above "
             f"{st['high_band_hz']:g} Hz, RMS [N m] | ticks at a torque limit | own spring / "
             "joint springs in series (J k^-1 J^T f) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in st["runs"]:
        ratio = r["inertia_ratio"]
        ratio = ("-" if r["law"] != "torque_feedback_impedance"
                 else f"{st['default_inertia_ratio'] if ratio is None else ratio:g}")
        split = (f"{_pct(r['own_spring_error'])}; {_pct(r['series_springs'])} "
                 f"({_pct(r['series_springs_model'])})" if "own_spring_error" in r else "-")
        drift = max(abs(d) for d in r["window_drift_mm"])
        lines.append(f"| {r['law']} | {_RESIDUAL_STEPS[r['step']]} | "
                     f"{r['hold_s']:g} / {r['settle_s']:g} | {ratio} | "
                     f"{_pct(r['statics_error'])} | {drift:.2f} | "
                     f"{r['high_band_torque_rms_nm']:.1f} | {100 * r['saturated_fraction']:.1f} % | "
                     f"{split} |")
    push = ", ".join(f"{f:g}" for f in st["push_n"])
    return lines + ["", f"The push of `tests/test_controllers.py` ({push} N, K_d {st['K_d']:g} N/m, "
                    f"M_d 2 kg, D_d 100 N s/m, truth-fed), from the rest position at the time given "
                    f"(the push starts then), averaged over {st['mean_s']:g} s after the settle; "
                    "each plant takes one more cause away (settled: a longer rest and settle). "
                    "Own spring: "
                    "the displacement of x(q_bar), the point the torque-feedback law springs; "
                    "joint springs: x(q) - x(q_bar), against J k^-1 J^T f with the plant's k."]


def watch_unstable(study: dict) -> list[str]:
    """`vdc-lab study watch`: the watch on every node the envelope refuses, by verdict and surface."""
    runs = study["unstable"]["runs"]
    groups: dict = {}
    for r in runs:
        groups.setdefault((r["envelope_verdict"], r["stiffness"]), []).append(r)
    lines = ["| envelope verdict | surface | runs | watch fired | first | fault monitor faulted | "
             "fired before the fault | fired at [s], median / max |", "|---|---|---|---|---|---|---|---|"]
    for (verdict, k), rs in sorted(groups.items(), key=lambda g: (g[0][1], g[0][0])):
        fired = [r["fired_at"] for r in rs if r["fired_at"] is not None]
        faults = [r for r in rs if r["fault_at"] is not None]
        before = sum(1 for r in faults if r["fired_at"] is not None and r["fired_at"] < r["fault_at"])
        surface = "free space" if k == 0 else f"{k / 1e3:g} kN/m"
        times = f"{statistics.median(fired):.2f} / {max(fired):.2f}" if fired else "-"
        lines.append(f"| {verdict.replace('_', ' ')} | {surface} | {len(rs)} | {len(fired)} | "
                     f"{len(fired)}/{len(rs)} | {len(faults)} | {before}/{len(faults)} | {times} |")
    seeds = ", ".join(str(s) for s in study["unstable"]["seeds"])
    return lines + ["", f"Every refused node of z, in the softest environment where the sweep saw it "
                    f"fail, seeds {seeds}; a run lasts 3.1 s (the sweep's scenario)."]


def watch_presets(study: dict) -> list[str]:
    """`vdc-lab study watch`: the presets, free space and the design surface."""
    runs = study["presets"]["runs"]
    lines = ["| preset | runs | sweep verdict stable | watch fired | largest band RMS / threshold |",
             "|---|---|---|---|---|"]
    for name in dict.fromkeys(r["preset"] for r in runs):
        rs = [r for r in runs if r["preset"] == name]
        lines.append(f"| {name} | {len(rs)} | {sum(r['verdict'] == 'stable' for r in rs)} | "
                     f"{sum(r['fired_at'] is not None for r in rs)} | "
                     f"{max(r['peak_ratio'] for r in rs):.2f} |")
    return lines + ["", "Each preset's z values in the sweep's scenario, in free space and against the "
                    "5 kN/m design surface, seeds 0 and 1."]


def watch_soak(report: dict) -> list[str]:
    """`vdc-lab soak`: how often the watch fired, and what the loop did."""
    lines = ["| simulated | watch fired | moved the admittance | held | fault-monitor faults | "
             "drags | envelope refusals |", "|---|---|---|---|---|---|---|",
             f"| {report['simulated_s'] / 60:.0f} min | {report['stability_firings']} | "
             f"{report['stability_moves']} | {report['stability_holds']} | "
             f"{len(report['faults']) - report['stability_holds']} | {report['drags']} | "
             f"{report['envelope_refusals']} |"]
    events = report["stability_events"]
    if events:
        lines += ["", "The first firings, with what the loop was doing:", ""]
        lines += [f"- {e}" for e in events[:5]]
    return lines


#: The watch's stated bound in the tests: it fires within this long of a run's start [s].
WATCH_FIRES_WITHIN_S = 3.0


def watch_settings(study: dict) -> list[str]:
    """`vdc-lab study watch`: the final setting and the alternatives on the same runs."""
    unstable = [r for r in study["unstable"]["runs"] if r["verdict"] != "stable"]
    presets = study["presets"]["runs"]

    def when(run, name):
        return run["fired_at"] if name is None else run["alternatives"][name]

    def caught(run, name):
        t = when(run, name)
        return (t is not None and t <= WATCH_FIRES_WITHIN_S
                and (run["fault_at"] is None or t < run["fault_at"]))

    lines = [f"| setting | unstable runs caught (within {WATCH_FIRES_WITHIN_S:g} s, before any "
             f"fault), of {len(unstable)} | caught later | never | preset runs it fired on, "
             f"of {len(presets)} |", "|---|---|---|---|---|"]
    for name in (None, *study["alternatives"]):
        ok = sum(caught(r, name) for r in unstable)
        never = sum(when(r, name) is None for r in unstable)
        lines.append(f"| {'final' if name is None else name} | {ok} | {len(unstable) - ok - never}"
                     f" | {never} | {sum(when(r, name) is not None for r in presets)} |")
    missed = [r for r in unstable if not caught(r, None)]
    lines += ["", "Unstable runs: the runs of every refused z node, seeds 0 and 1, that the "
              "sweep's classifier calls unstable. Missed by the final setting:", ""]
    lines += [f"- D_d/Lambda_b/Lambda_a {r['D_d']:g}/{r['Lambda_b']:g}/{r['Lambda_a']:g}, "
              f"{r['stiffness'] / 1e3:g} kN/m, seed {r['seed']} ({r['verdict']}): "
              f"{'never fired' if r['fired_at'] is None else 'fired at ' + format(r['fired_at'], '.3f') + ' s'}, "
              f"fault {'none' if r['fault_at'] is None else format(r['fault_at'], '.3f') + ' s'},"
              f" largest band RMS {r['peak_ratio']:.1f}x the threshold" for r in missed]
    return lines
