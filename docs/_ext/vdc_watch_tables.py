"""Tables of what the stability watch fires on outside the envelope's runs (``studies/watch_causes.py``)."""

from __future__ import annotations


def _axes(v) -> str:
    return " / ".join(f"{x:g}" for x in v)


def soft_limit(study: dict) -> list[str]:
    """The drag into joint 4's soft limit, watch observing only, per variant."""
    lines = ["| variant | held joint re-solved | damper rate [1/s] | joint 4 from its limit [rad] | "
             "tool velocity std x / y / z [mm/s] | strongest [Hz] | 20-80 Hz RMS x / y / z [mm/s] | "
             "joint range, largest [mrad] | watch fired [s] | fault |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in study["runs"]:
        fired = ", ".join(f"{t:.2f}" for t in r["watch_fired_s"]) or "never"
        held = "yes" if r.get("resolve_held", False) else "no"
        lines.append(f"| {r['variant']} | {held} | {r['damper_rate']:g} | "
                     f"{r['distance_to_limit_rad']:.3f} | "
                     f"{_axes(r['tool_velocity_std_mm_s'])} | {r['peak_hz']:.2f} | "
                     f"{_axes(r['watch_band_rms_mm_s'])} | {max(r['joint_range_mrad']):.1f} | "
                     f"{fired} | {r['fault'] or 'none'} |")
    return lines + ["", "Table 1's admittance, the tool pulled by the full 50 N drag force toward "
                    "(-0.35, 0, -0.15) m, 6 s; figures over the last 3 s; the soft limit stops "
                    "the joint 0.12 rad inside its limit; times from the start of the pull."]


def soak_firings(study: dict) -> list[str]:
    """The soak's firings with the watch observing only."""
    lines = ["| t [s] | scenario, source | contact | M_d x / y / z | D_d x / y / z | "
             "20-80 Hz RMS x / y / z [mm/s] | 8-30 Hz RMS x / y / z [mm/s] | strongest [Hz] | "
             "20-80 Hz RMS, 1st / 2nd / 3rd s after, largest axis [mm/s] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for f in study["firings"]:
        after = " / ".join(f"{max(s):.1f}" for s in f["band_rms_after_mm_s"])
        lines.append(f"| {f['t']:.1f} | {f['scenario']}, {f['force_source']} | "
                     f"{'yes' if f['contact'] else 'no'} | {_axes(f['M_d'])} | {_axes(f['D_d'])} | "
                     f"{_axes(f['band_rms_mm_s'])} | {_axes(f['low_rms_mm_s'])} | "
                     f"{f['peak_hz']:.1f} | {after} |")
    return lines + ["", "RMS over the 0.8 s around each firing (zero-phase filters); the loop "
                    "neither moved the admittance nor held, so what follows is the loop's own."]


def xy_envelope(summary: dict) -> list[str]:
    """`studies.xy_envelope`: the x/y verdicts per environment and the admissible nodes."""
    verdicts = ("stable", "limit_cycle", "saturated", "diverged")
    lines = ["| axis | environment | " + " | ".join(v.replace("_", " ") for v in verdicts)
             + " | admissible nodes |", "|---|---|" + "---|" * len(verdicts) + "---|"]
    for axis, envs in summary["verdict_counts"].items():
        for env, counts in envs.items():
            where = ("free space" if env == "free"
                     else f"pressed on the {summary['surface'] / 1e3:g} kN/m surface")
            admissible = (f"{summary['admissible_nodes'][axis]} of {summary['points']}"
                          if env == "free" else "")
            lines.append(f"| {axis} | {where} | " + " | ".join(str(counts[v]) for v in verdicts)
                         + f" | {admissible} |")
    g = summary["grid"]
    return lines + ["", f"Grid: D_d {g['D_d']} N s/m x M_d/D_d {g['Lambda_b']} s x K_d/D_d "
                    f"{g['Lambda_a']} 1/s, seed(s) {g['seeds']}; a node is admissible when "
                    "stable in both environments."]


def soak_seeds(seeds, *reports: dict) -> list[str]:
    """`vdc-lab soak` per seed (``reports`` in ``seeds`` order): the watch's firings and the faults."""
    lines = ["| seed | simulated | wall | watch fired | moved | held | fault-monitor faults | "
             "drags | admittances applied / refused by the z envelope | in contact |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for seed, r in zip(seeds, reports):
        stopped = "" if r.get("complete", True) else " (stopped early)"
        lines.append(f"| {seed} | {r['simulated_s'] / 60:.3g} min{stopped} | {r['wall_s'] / 60:.0f} min | "
                     f"{r['stability_firings']} | {r['stability_moves']} | "
                     f"{r['stability_holds']} | {len(r['faults']) - r['stability_holds']} | "
                     f"{r['drags']} | {r['accepted_inputs']} / {r['envelope_refusals']} | "
                     f"{r['contact_ticks'] / 1000:.0f} s |")
    events = [f"- seed {seed}: {e}" for seed, r in zip(seeds, reports)
              for e in r["stability_events"][:3]]
    faults = [f"- seed {seed}: {f}" for seed, r in zip(seeds, reports) for f in r["faults"][:3]]
    if events:
        lines += ["", "The firings (first three per seed), with what the loop was doing:", ""] + events
    if faults:
        lines += ["", "The faults (first three per seed):", ""] + faults
    return lines


def soft_limit_inertia(study: dict) -> list[str]:
    """The drag into joint 4's soft limit with Table 1's M_d scaled (the inertia shaping's share)."""
    lines = ["| M_d/D_d [s] | tool velocity std x / y / z [mm/s] | strongest [Hz] | "
             "20-80 Hz RMS x / y / z [mm/s] | joint 4 range [mrad] | watch fired [s] | fault |",
             "|---|---|---|---|---|---|---|"]
    for r in study["runs"]:
        fired = ", ".join(f"{t:.2f}" for t in r["watch_fired_s"][:3]) or "never"
        if "tool_velocity_std_mm_s" not in r:
            lines.append(f"| {0.1 * r['m_scale']:g} | - | - | - | - | {fired} | {r['fault']} |")
            continue
        lines.append(f"| {0.1 * r['m_scale']:g} | {_axes(r['tool_velocity_std_mm_s'])} | "
                     f"{r['peak_hz']:.2f} | {_axes(r['watch_band_rms_mm_s'])} | "
                     f"{r['joint_range_mrad'][3]:.1f} | {fired} | {r['fault'] or 'none'} |")
    return lines + ["", "Table 1's admittance (M_d/D_d 0.1 s on every axis) with M_d times 1, 0 "
                    "and 2, the default plant, the drag of the table above; figures over the "
                    "last 3 s of the 6 s pull (none where the monitor held the arm before)."]


def _figure(v) -> str:
    """A figure, or "-" for none (a run that ended before its window)."""
    return "-" if v is None or v != v else f"{v:g}"


def factors_soak(study: dict) -> list[str]:
    """`vdc-lab study watch_factors`: each soak firing run again, one factor removed at a time."""
    soak = study["soak"]
    lines = ["| firing [s] | variant | 20-80 Hz RMS around the firing [mm/s] | in its last second "
             "[mm/s] | watch fired [s] | in contact | fault | oscillates |",
             "|---|---|---|---|---|---|---|---|"]
    notes = []
    for f in soak["firings"]:
        for r in f["runs"]:
            around, last = (_figure(r[k]) for k in ("band_rms_around_mm_s", "band_rms_last_s_mm_s"))
            fired = ", ".join(f"{t:g}" for t in r["watch_fired_s"][:3]) or "never"
            lines.append(f"| {f['t']:.1f} | {r['variant']} | {around} | {last} | {fired} | "
                         f"{r['contact_share']:.0%} | {r['fault'] or 'none'} | "
                         f"{'**yes**' if r['oscillates'] else 'no'} |")
        notes.append(f"- {f['t']:.1f} s: {f['scenario']}, {f['force_source']}, "
                     f"{'dragging' if f['dragging'] else 'no drag'}, "
                     f"{'in contact' if f['in_contact'] else 'free'}; x M/D/K {_axes(f['x'])}, "
                     f"y {_axes(f['y'])}; the admittance set {f['since_admittance_s']:g} s and the "
                     f"scenario {f['since_scenario_s']:g} s before; run again from the copy at "
                     f"{f['from_s']:g} s.")
    return lines + ["", "Each firing's context:", "", *notes, "",
                    f"Seed {soak['seed']}, the soak scanned to {soak['scanned_s']:g} s; the watch "
                    "observing only in every run (counted, never moving or holding); '-': the "
                    "run ended in a fault before the window."]


def factors_xy(study: dict) -> list[str]:
    """`vdc-lab study watch_factors --only xy_in_sweep`: z nodes in the map's run, x/y varied."""
    lines = ["| z D_d / M_d/D_d / K_d/D_d | x and y | verdict | 20-80 Hz RMS, free rest "
             "[mm/s] | oscillation index |", "|---|---|---|---|---|"]
    for r in study["xy_in_sweep"]:
        lines.append(f"| {_axes(r['z'])} | {r['xy']} | {r['verdict']} | "
                     f"{1e3 * r['velocity_band_rms[free rest]']:.1f} | {r['oscillation_index']:.2f} |")
    return lines + ["", "The envelope sweep's z run in free space, seed 0, classified by its "
                    "classifier (oscillation index 1 = the limit-cycle threshold)."]


def factors_path(study: dict) -> list[str]:
    """`vdc-lab study watch_factors --only path`: admittances on the section 5.3 path from home."""
    lines = ["| admittance | variant | 20-80 Hz RMS per second [mm/s] | watch firings |",
             "|---|---|---|---|"]
    for r in study["path"]:
        lines.append(f"| {r['case']} | {r['variant']} | "
                     f"{' / '.join(f'{v:g}' for v in r['band_rms_per_s_mm_s'])} | {r['firings']} |")
    return lines + ["", "1 s at rest at home, then 8 s on the section 5.3 path (`at_rest`: no "
                    "path; `no_feedforward`: x_d moves, its velocity and acceleration zeroed); "
                    "default plant, observer-fed."]


def _windows(values) -> str:
    return " / ".join(_figure(v) for v in values)


def firing_modes(*studies: dict) -> list[str]:
    """`vdc-lab study watch_modes`: each soak firing's joints, mode, growth and run left alone."""
    lines = ["| seed | firing [s] | scenario, source, drag, contact | joint nearest its stop: "
             "distance [rad], damper holding (last s) | band energy by joint, largest | "
             "tool peak 15-100 Hz x / y / z [Hz] | 20-80 Hz RMS per 0.25 s, last 1 s before "
             "[mm/s] | left alone: per 0.5 s from 1 s before to 3 s after [mm/s] | sustains | "
             "soft limits off |", "|---|---|---|---|---|---|---|---|---|---|"]
    soaks = [s.get("soak", s) for s in studies]  # a study's summary or its partial file
    for soak in soaks:
        for f in soak["firings"]:
            dist = [(d, j) for j, d in enumerate(f["stop_distance_rad"], 1) if d is not None]
            d, j = min(dist)
            share = max(range(len(f["joint_band_share"])), key=lambda c: f["joint_band_share"][c])
            alone, off = f["runs"]
            off_text = (f"fault: {off['fault'].split(':')[0]}, {off['fault'].split(': ')[1].split(',')[0]}"
                        if off["fault"] else
                        ("fires" if off["watch_fired_s"] else "quiet") + f", last s {_figure(off['band_rms_last_s_mm_s'])} mm/s")
            lines.append(
                f"| {soak['seed']} | {f['t']:.1f} | {f['context'].split(', z M/D/K')[0]} | "
                f"joint {j}: {round(d, 3) + 0.0:.3f}, {f['damper_bound_share_1s'][j - 1]:.0%} | "
                f"joint {share + 1}: {f['joint_band_share'][share]:.0%} | "
                f"{_axes(f['tool_peak_hz_15_100_xyz'])} | {_windows(f['band_rms_before_mm_s'][-4:])} | "
                f"{_windows(alone['band_rms_0.5s_from_fired_minus_1s_mm_s'])} | "
                f"{'**yes**' if alone['sustains'] else 'no'} | {off_text} |")
    scanned = ", ".join(f"seed {s['seed']} to {s['scanned_s']:g} s"
                        + ("" if s.get("complete") else " (stopped early)") for s in soaks)
    return lines + ["", f"Scanned: {scanned}. The soak as recorded (the watch acting) up to each "
                    "firing; 'left alone' and 'soft limits off' run again from the last copy of the "
                    "loop taken while the band was quiet, at least 1 s before, with the watch "
                    "observing only; sustains: the last second above the classifier's 10 mm/s; "
                    "the joints' distances from their stop positions (0.12 rad inside the limits; "
                    "joints 1, 3, 5 and 7 are continuous)."]



def stop_blends(study: dict) -> list[str]:
    """`vdc-lab study stop_windup`: each soak window at joint 6's stop per ``resolve_blend``."""
    from studies.stop_windup import SOAK_BLEND, SOAK_BLENDS, WINDOWS

    def blend(run) -> float | None:  # 0: the re-solution in full at any cut (before the blend)
        variant = run.get("variant", "default")
        if variant == "default":
            return run.get("resolve_blend", SOAK_BLEND)
        if variant == "before":
            return 0.0
        return float(variant[len("blend"):]) if variant.startswith("blend") else None

    runs: dict[str, dict[float, dict]] = {}
    for name, run in study.items():
        window = next((w for w in WINDOWS if (name == w or name.startswith(w + "_"))
                       and w not in SOAK_BLENDS), None)
        b = blend(run) if window and isinstance(run, dict) else None
        if b is not None:
            runs.setdefault(window, {})[b] = run
    blends = sorted({b for r in runs.values() for b in r})
    lines = ["| window | first firing [s] | " + " | ".join(
        "in full at any cut" if b == 0.0 else f"resolve_blend {b:g} rad/s" for b in blends) + " |",
             "|---|---|" + "---|" * len(blends)]
    for window in WINDOWS:
        if window not in runs:
            continue
        seed, t_from, t_to = WINDOWS[window]
        first = min((t for r in runs[window].values() for t in r["watch_fired_s"]), default=t_to)
        cells = []
        for b in blends:
            r = runs[window].get(b)
            if r is None:
                cells.append("-")
                continue
            band = max(w["band_rms_mm_s"] for w in r["windows"] if t_from + 1.0 <= w["t"] <= first)
            fired = ", ".join(f"{t:g}" for t in r["watch_fired_s"])
            cells.append((f"**fires** {fired}" if fired else "quiet") + f"; {band:g}")
        lines.append(f"| seed {seed}, {t_from:g}-{t_to:g} s | {first:g} | " + " | ".join(cells) + " |")
    return lines + ["", f"The soak as recorded (`resolve_blend` {SOAK_BLEND:g} rad/s) up to each "
                    "window's start, then the column's re-solution, the watch observing only: its "
                    "firings [s] and the largest 20-80 Hz RMS [mm/s] of the 0.5 s spans from 1 s "
                    "after the window's start to the one holding the window's first firing (of any "
                    "column)."]
