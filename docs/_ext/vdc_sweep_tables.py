"""Tables of the sweeps and benchmarks (saturation, Monte Carlo, envelope, throughput,
the browser bench), rendered from their JSON files for ``vdc_tables``."""

from __future__ import annotations


def _pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def saturation(sat: dict) -> list[str]:
    """`vdc-lab study saturation`: per run of the report, motor torque against its limits."""
    lines = ["| run | ticks at peak torque | ticks above continuous | largest \\|tau\\| / peak, joints 1-7 |",
             "|---|---|---|---|"]
    for run, r in sat.items():
        has_parts = any(other.startswith(run + "/") for other in sat)
        if run.startswith("montecarlo/") or "ticks" not in r or has_parts:
            continue
        ratios = " / ".join(f"{x:.2f}" for x in r["max_over_peak"])
        lines.append(f"| {run} | {_pct(r['at_peak_fraction'])} | "
                     f"{100 * r['above_continuous_fraction']:.1f} % | {ratios} |")
    return lines


def _spread_cell(spread: dict, key: str, scale: float = 1.0, digits: int = 2, unit: str = "") -> str:
    s = spread[key]
    return (f"{scale * s['mean']:.{digits}f}{unit} [{scale * s['p5']:.{digits}f}, "
            f"{scale * s['p95']:.{digits}f}]")


def montecarlo_contact(paper: dict, compensated: dict) -> list[str]:
    """`vdc-lab sweep montecarlo contact`: Table 3 and the y error, mean [5 %, 95 %] over robots."""
    lines = [f"| rendering, force | M_d error | D_d error | K_d error | max y error in contact | "
             "worst M / D / K error over the windows (mean) | tool error 10-40 Hz, largest 1 s after 2 s |",
             "|---|---|---|---|---|---|---|"]
    for name, mc in (("paper", paper), ("compensated", compensated)):
        sp = mc["spread"]
        for src in ("sensor", "observer"):
            run = f"runs.{src}."
            cells = [_spread_cell(sp, f"{run}table3.error_pct.{p}", unit=" %") for p in "MDK"]
            cells.append(_spread_cell(sp, f"{run}max_y_error_in_contact", 1000, unit=" mm"))
            cells.append(" / ".join(f"{sp[f'{run}table3_spread.spread.{p}.max_error_pct']['mean']:.1f}"
                                    for p in "MDK") + " %")
            cells.append(_spread_cell(sp, f"{run}tool_oscillation.max_rms_after_start", 1000, 3, " mm"))
            lines.append(f"| {name}, {src} | " + " | ".join(cells) + " |")
    n = paper["seeds"]
    lines += ["", f"Mean [5 %, 95 %] over {n} robots (seeds 0-{n - 1}: `model_error.seed` = seed)."]
    return lines


def montecarlo_estimation(mc: dict) -> list[str]:
    """`vdc-lab sweep montecarlo estimation`: Table 2's RMS error over robots."""
    sp = mc["spread"]
    axes = ("x", "y", "z", "rx")
    lines = ["| | x | y | z | x rot. |", "|---|---|---|---|---|",
             "| RMS % of peak | " + " | ".join(
                 _spread_cell(sp, f"axes.{a}.vs_truth.rms_error_pct", unit=" %") for a in axes) + " |",
             "| RMS error [N, N m] | " + " | ".join(
                 _spread_cell(sp, f"axes.{a}.vs_truth.rms_error", digits=3) for a in axes) + " |"]
    n = mc["seeds"]
    return lines + ["", f"Mean [5 %, 95 %] over {n} robots (seeds 0-{n - 1})."]


def envelope(summary: dict) -> list[str]:
    """`vdc-lab sweep envelope`: verdicts per environment and the admissible nodes."""
    lines = ["| environment | stable | limit cycle | saturated | diverged |", "|---|---|---|---|---|"]
    for k, c in summary["verdict_counts"].items():
        env = "free space" if float(k) == 0 else f"{float(k) / 1000:g} kN/m"
        lines.append(f"| {env} | {c['stable']} | {c['limit_cycle']} | {c['saturated']} | {c['diverged']} |")
    t = summary["throughput"]
    if "robot" in summary:
        g = summary["grid"]
        lines += ["", f"The {summary['robot']}: D_d {g['D_d']} N s/m x M_d/D_d {g['Lambda_b']} s x "
                  f"K_d/D_d {g['Lambda_a']} 1/s, seeds {g['seeds']}."]
    lines += ["", f"Admissible nodes (stable in free space and against every surface up to "
              f"{summary['design_stiffness'] / 1000:g} kN/m, every seed): **{summary['admissible_nodes']} "
              f"of {summary['points']}**. {summary['runs']} runs, {t['wall_s'] / 60:.1f} min wall on "
              f"{t['workers']} workers ({t['sim_per_wall']:.2f} simulated s per wall s, Ray overhead "
              f"{100 * t['overhead']:.1f} %)."]
    return lines


def throughput(tp: dict) -> list[str]:
    """`vdc-lab sweep throughput`: simulated seconds per wall second with 1 and 2 Ray workers."""
    lines = ["| Ray workers | runs | simulated [s] | wall [s] | simulated s per wall s | speed-up | "
             "Ray overhead (per task) |", "|---|---|---|---|---|---|---|"]
    for w in tp["workers"].values():
        lines.append(f"| {w['workers']} | {w['runs']} | {w['simulated_s']:.1f} | {w['wall_s']:.1f} | "
                     f"{w['sim_per_wall']:.2f} | {w['speedup']:.2f} | {100 * w['overhead']:.1f} % "
                     f"({w['overhead_per_task_ms']:.0f} ms) |")
    t = tp["targets"]
    return lines + ["", f"Targets: 2 workers at least {t['speedup_2']:g} x one; overhead at most "
                    f"{100 * t['overhead']:g} %."]


def browser_bench(*runs: dict) -> list[str]:
    """`vdc-lab bench --browser`: each run's window with a browser and without, as columns."""
    names = ["run 1", "run 2", "run 3", "`--no-realtime`"][:len(runs)]
    rows = [("control rate [Hz]", lambda w: f"{w['rate_hz']:.1f}"),
            ("tick compute p50 / p99 [µs]", lambda w: f"{w['tick_p50_us']:.0f} / {w['tick_p99_us']:.0f}"),
            ("missed deadlines", lambda w: f"{w['missed_deadlines']}"),
            ("longest burst of misses", lambda w: f"{w['longest_miss_burst']}"),
            ("dropped ticks (a stall over 20 ms)", lambda w: f"{w['dropped_ticks']}"),
            ("longest gap between ticks [ms]", lambda w: f"{w['interval_max_us'] / 1000:.1f}")]
    lines = [f"| dashboard + browser, {runs[0]['seconds']:g} s | " + " | ".join(names) + " |",
             "|---" * (len(runs) + 1) + "|"]
    lines += [f"| {label} | " + " | ".join(cell(r["browser"]) for r in runs) + " |" for label, cell in rows]
    lines += ["", f"| loop alone / dashboard without a browser, {runs[0]['seconds']:g} s | "
              + " | ".join(names) + " |", "|---" * (len(runs) + 1) + "|"]
    for label, cell in [("tick compute p50 [µs]", lambda w: f"{w['tick_p50_us']:.0f}")] + rows[2:5]:
        lines.append(f"| {label} | " + " | ".join(
            f"{cell(r['loop_only'])} / {cell(r['no_browser'])}" for r in runs) + " |")
    return lines


def foxglove_bench(*runs: dict) -> list[str]:
    """`vdc-lab bench --foxglove`: the three windows of each run, as columns per run."""
    windows = (("loop_only", "loop alone"), ("no_subscriber", "streaming, no subscriber"),
               ("subscriber", "streaming, a subscriber on every topic"))
    names = [f"run {i + 1}" for i in range(len(runs))]
    head = "|---" * (len(runs) + 1) + "|"
    lines = [f"| tick compute p50 / p99 [µs], {runs[0]['seconds']:g} s each | "
             + " | ".join(names) + " |", head]
    for key, title in windows:
        lines.append(f"| {title} | " + " | ".join(
            f"{r[key]['tick_p50_us']:.0f} / {r[key]['tick_p99_us']:.0f}" for r in runs) + " |")
    for label, field in (("missed deadlines", "missed_deadlines"),
                         ("longest burst of misses", "longest_miss_burst"),
                         ("dropped ticks", "dropped_ticks")):
        lines.append(f"| {label} (alone / no subscriber / subscriber) | " + " | ".join(
            " / ".join(str(r[key][field]) for key, _ in windows) for r in runs) + " |")
    lines.append("| control rate with the subscriber [Hz] | " + " | ".join(
        f"{r['subscriber']['rate_hz']:.1f}" for r in runs) + " |")

    def received(r, tf: bool) -> str:
        rates = [t["rate_hz_simulated"] for name, t in r["subscriber"]["client"]["topics"].items()
                 if (name == "/tf") == tf]
        low, high = f"{min(rates):.1f}", f"{max(rates):.1f}"
        return low if low == high else f"{low}-{high}"

    lines.append("| received `/tf` [Hz of simulated time] | " + " | ".join(
        received(r, True) for r in runs) + " |")
    lines.append("| received, each other topic [Hz of simulated time] | " + " | ".join(
        received(r, False) for r in runs) + " |")
    lines.append("| messages received [1/s] | " + " | ".join(
        f"{r['subscriber']['client']['messages'] / r['seconds']:.0f}" for r in runs) + " |")
    lines.append("| load average at start / end (1 min) | " + " | ".join(
        f"{r['load_average_1min_at_start']:.1f} / {r['load_average_1min_at_end']:.1f}"
        for r in runs) + " |")
    return lines


def tick_bench(*runs: dict) -> list[str]:
    """`vdc-lab bench`: each stage's median / p99 per run, the ratio, the scaling, against the targets."""
    labels = {"plant_step": "plant step (10 physics sub-steps, sensor models)", "observer": "observer",
              "vdc_admittance": "VDC + admittance (with the wrench low-pass)",
              "whole_tick": "whole tick"}
    names = [f"run {i + 1}" for i in range(len(runs))]
    lines = ["| median / p99 [µs] | " + " | ".join(names) + " |", "|---" * (len(runs) + 1) + "|"]
    for key, label in labels.items():
        lines.append(f"| {label} | " + " | ".join(
            f"{r['tick'][key]['median_us']:.1f} / {r['tick'][key]['p99_us']:.1f}" for r in runs) + " |")
    targets = runs[0]["targets"]
    lines.append(f"| controller / plant cost (target <= {targets['controller_to_plant_ratio']}) | "
                 + " | ".join(f"{r['tick']['controller_to_plant_ratio']:.2f}" for r in runs) + " |")
    lines.append(f"| whole tick median meets <= {targets['whole_tick_median_us']:.0f} µs | "
                 + " | ".join("yes" if r["meets_targets"]["whole_tick_median_us"] else "**no**"
                              for r in runs) + " |")
    lines.append(f"| VDC log-log slope over n links (target <= {targets['loglog_slope']}) | "
                 + " | ".join(f"{r['scaling']['loglog_slope']:.2f}" for r in runs) + " |")
    lines.append("| load average at the start (1 min) | " + " | ".join(
        f"{r['environment']['load_average'][0]:.2f}" if r["environment"].get("load_average") else "-"
        for r in runs) + " |")
    return lines
