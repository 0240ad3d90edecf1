"""Tables of the soak's ringing corner (``studies/watch_corner.py``) and of the soak's soft stops."""

from __future__ import annotations

#: Each study of ``studies.watch_corner`` as the table names it.
_STUDY_NAMES = {
    "as_z": "x, y and z alike", "fine": "x, y and z alike (finer)",
    "wide": "x, y and z alike (D_d 50, 800)", "fine_wide": "x, y and z alike (D_d 600-1600)",
    "d50": "x, y and z alike (D_d 50)", "stiff": "x, y and z alike (K_d 1000)",
    "beyond": "x, y and z alike (0.3 s)", "z_low": "x and y at the node, z at 0.05 s",
    "xy_low": "z at the node, x and y at 0.05 s", "x_only": "x at the node, y and z at 0.05 s",
    "y_only": "y at the node, x and z at 0.05 s",
    "soak_xy": "z at the node, x/y as at the soak's firing (seed 0, 129.8 s)",
}


def _node(row: dict) -> tuple:
    d = row["z"][1]
    return (d, row["Lambda_b"], row["z"][2])


def corner(*studies: dict) -> list[str]:
    """Every run of ``studies`` (one per plant seed, same grid), one row per node and seed pair."""
    seeds = [s["seed"] for s in studies]
    head = " | ".join(f"seed {s}: max RMS [mm/s] / watch fired / peak [Hz]" for s in seeds)
    lines = [f"| runs | D_d [N s/m] | M_d/D_d [s] | K_d [N/m] | {head} |",
             "|---|---|---|---|" + "---|" * len(seeds)]
    for name, label in _STUDY_NAMES.items():
        runs = [s.get(name) for s in studies]
        if not all(runs):
            continue
        by_node = [{_node(r): r for r in rs} for rs in runs]
        for node in sorted(by_node[0]):
            cells = []
            for nodes in by_node:
                r = nodes.get(node)
                cells.append("-" if r is None else
                             f"{r['band_rms_max_mm_s']:g} / {r['firings']} / {r['peak_hz']:g}")
            d, lb, k = node
            lines.append(f"| {label} | {d:g} | {lb:g} | {k:g} | " + " | ".join(cells) + " |")
    s = studies[0]
    return lines + ["", f"Each run: {s['rest_s']:g} s at rest at home, then {s['path_s']:g} s of "
                    "the section 5.3 path; max RMS: the largest 1 s window of the tool velocity's "
                    f"20-80 Hz band RMS (zero-phase) after the path's first {s['settle_s']:g} s "
                    "(its start rings down in every run, 5-14 mm/s in its first second); watch "
                    "fired: how often the stability watch, observing only and re-armed, fired "
                    "over the path; peak: the band's strongest frequency after the first "
                    f"{s['settle_s']:g} s. The node is the (D_d, M_d/D_d, K_d) of the axes the "
                    "runs column names; the others keep that D_d and K_d."]


def soak_stops(seeds, *reports: dict) -> list[str]:
    """`vdc-lab soak` per seed: each limited joint's closest approach to its soft stop."""
    lines = ["| seed | simulated | joint | closest to its soft stop [rad] | at the stop [s] | "
             "of which dragged [s] |", "|---|---|---|---|---|---|"]
    for seed, r in zip(seeds, reports):
        closest = r.get("soft_stop_min_rad")
        if closest is None:
            continue
        stopped = "" if r.get("complete", True) else " (stopped early)"
        for j, d in enumerate(closest):
            if d == float("inf"):
                continue
            lines.append(f"| {seed} | {r['simulated_s']:.0f} s{stopped} | {j + 1} | {d:.3f} | "
                         f"{r['at_soft_stop_s'][j]:.1f} | {r['at_soft_stop_dragging_s'][j]:.1f} |")
    return lines + ["", "Sampled every 100 ms; at the stop: within 0.02 rad of it "
                    "(`app.soak.AT_STOP_RAD`); the stops lie 0.12 rad inside the joints' limits "
                    "(`controller.joint_limits`)."]


def _z_before(event: str) -> str:
    """The z M/D/K the watch moved from, as its event says ("z M/D/K a/b/c -> ...")."""
    import re

    m = re.search(r"z M/D/K ([0-9./]+) ->", event)
    return m.group(1) if m else "-"


def corner_soak(study: dict) -> list[str]:
    """`vdc-lab study watch_corner_soak`: each soak firing run again with z's or y's M_d/D_d capped."""
    lines = ["| firing [s] | scenario, source | x / y M/D/K | z M/D/K | run | 20-80 Hz RMS around "
             "the firing / last 1 s [mm/s] | watch fired [s] | in contact |",
             "|---|---|---|---|---|---|---|---|"]
    for f in study["soak"]["firings"]:
        head = (f"{f['t']:.1f} | {f['scenario']}, {f['force_source']} | "
                f"{'/'.join(f'{v:g}' for v in f['x'])}; {'/'.join(f'{v:g}' for v in f['y'])} | "
                f"{_z_before(f['event'])}")
        for r in f["runs"]:
            fired = ", ".join(f"{t:.2f}" for t in r["watch_fired_s"]) or "never"
            lines.append(f"| {head} | {r['variant'].replace('_', ' ')} | "
                         f"{r['band_rms_around_mm_s']} / {r['band_rms_last_s_mm_s']} | {fired} | "
                         f"{r['contact_share']:.0%} |")
            head = " | | |"
    return lines + ["", "Each run from the last quiet copy of the loop at least 1 s before the "
                    "firing to 2 s after it, the soak's own user, the watch observing only; a cap "
                    "lowers that axis's M_d to cap times D_d at the copy and at every later "
                    "admittance the user sets (D_d and K_d kept)."]


def joint6_rest(study: dict) -> list[str]:
    """`vdc-lab study watch_corner_soak --only joint6_rest`: released at joint 6's stop."""
    lines = ["| M_d/D_d on every axis [s] | 20-80 Hz RMS, 1st-4th s after the release [mm/s] | "
             "watch fired | joint 6 from its stop at the release / 4 s later [rad] | fault |",
             "|---|---|---|---|---|"]
    for r in study["joint6_rest"]:
        fired = ", ".join(f"{t:.2f}" for t in r["watch_fired_after_release_s"]) or "never"
        lines.append(f"| {r['lambda_b']:g} | {' / '.join(f'{v:g}' for v in r['band_rms_per_s_after_release_mm_s'])} | "
                     f"{fired} | {r['joint6_from_stop_at_release_rad']:.3f} / "
                     f"{r['joint6_from_stop_end_rad']:.3f} | {r['fault'] or 'none'} |")
    return lines + ["", "Table 1's D_d, K_d = 0, the orientation held; pulled 4 s by the full drag "
                    "force up and forward from home, then released and left 4 s in free drag."]


def stop_windup(study: dict) -> list[str]:
    """`vdc-lab study stop_windup`: the admittance at joint 6's stop, held or not (``studies.stop_windup``)."""
    lines = ["| rendering | hold | fault | 20-80 Hz RMS per s at rest [mm/s] | required speed into the "
             "stop per s [mm/s] | model's lead at the end of each s [mm] | moved away in "
             f"{study['away_window_s']:g} s [mm] |", "|---|---|---|---|---|---|---|"]
    holds = {"on": "on", "off": "off", "release": "on in the pull, off at rest"}
    for rendering in ("paper", "compensated"):
        for hold in ("on", "off", "release"):
            r = study.get(f"{rendering}_{hold}")
            if r is None:
                continue
            fault = r.get("pull_fault") or r.get("rest_fault") or r.get("away_fault")
            if r.get("pull_fault"):
                fault = f"in the pull: {fault} (model {r['lead_at_fault_mm']:g} mm ahead)"
            row = [rendering, holds[hold], fault or "none"]
            if "band_rms_per_s_mm_s" in r:
                lead = r["model_lead_end_per_s_mm"]
                row += [" / ".join(f"{v:g}" for v in r["band_rms_per_s_mm_s"]),
                        " / ".join(f"{v:g}" for v in r["required_speed_into_stop_per_s_mm_s"]),
                        " / ".join(f"{v:g}" for v in lead) if lead else "(no model)",
                        f"{r['away_mm_after_window']:g}"]
            else:
                row += ["-"] * 4
            lines.append("| " + " | ".join(row) + " |")
    return lines + ["", f"Table 1's D_d, K_d = 0, M_d/D_d {study['lambda_b_s']:g} s, the orientation "
                    f"held, the force from the plant's truth; pulled 4 s with at most "
                    f"{study['pull_force_n']:g} N up and forward from home into joint 6's stop, then "
                    f"no hand and a bias of {study['bias_n']:g} N along the pull added to the force "
                    f"the admittance reads for {study['rest_s']:g} s, then dragged 5 cm back."]


def stop_soak_window(name: str):
    """`vdc-lab study stop_windup --only NAME`: a soak window around a firing, per 0.5 s."""

    def table(study: dict) -> list[str]:
        run = study[name]
        steps = "other_dq_r_step_otherwise_mrad_s" in run["windows"][0]
        s_min = "s_min" in run["windows"][0]
        lines = ["| from [s] | joint 6 held [share] / switches per s | "
                 + ("other joints' dq_r step at a switch / otherwise [mrad/s] | " if steps else "")
                 + "joint 6 from its stop [mrad] | required velocity x/y/z [mm/s] | x_d - x [mm] | "
                 "force read [N] | 20-80 Hz RMS [mm/s] / peak [Hz] | in contact |"
                 + (" s_min of J [-] |" if s_min else ""),
                 "|---|---|" + ("---|" if steps else "") + "---|---|---|---|---|---|"
                 + ("---|" if s_min else "")]
        for w in run["windows"]:
            lo, hi = w["joint6_from_stop_mrad"]
            at_switch = w.get("other_dq_r_step_at_switch_mrad_s")
            step = (f"{'-' if at_switch is None else f'{at_switch:g}'} / "
                    f"{w['other_dq_r_step_otherwise_mrad_s']:g} | ") if steps else ""
            lines.append(
                f"| {w['t']:g} | {w['joint6_held_share']:g} / {w['joint6_switches_per_s']:g} | {step}"
                f"{lo:g}-{hi:g} | {' / '.join(f'{v:g}' for v in w['required_velocity_mm_s'])} | "
                f"{' / '.join(f'{v:g}' for v in w['x_d_minus_x_mm'])} | "
                f"{' / '.join(f'{v:g}' for v in w['force_n'])} | {w['band_rms_mm_s']:g} / "
                f"{w['peak_hz']:g} | {w['contact_share']:g} |"
                + (f" {w['s_min'][0]:g}-{w['s_min'][1]:g} |" if s_min else ""))
        fired = ", ".join(f"{t:g}" for t in run["watch_fired_s"]) or "never"
        variant = {"before": "; from then on the held joints' re-solution taken in full at any cut "
                              "(the kernel before the blend)",
                   "no_resolve": "; from then on `resolve_held` off"}.get(run.get("variant"), "")
        if run.get("variant", "").startswith("blend"):
            variant = f"; from then on `resolve_blend` {run['variant'][len('blend'):]} rad/s"
        if run.get("variant", "").startswith("before_rate"):
            variant = (f"; from then on as before the blend, with the damper's rate at "
                       f"{run['variant'][len('before_rate'):]} 1/s")
        return lines + ["", f"The soak of seed {run['seed']} as it runs, its watch observing only from "
                        f"{run['from_s']:g} s{variant} (fired at {fired} s); x_d - x at the end of "
                        "each 0.5 s" + ("; a step: the largest change of another joint's required "
                                        "velocity from one tick to the next, median" if steps else "")
                        + ("; s_min: the Jacobian's smallest singular value, the pseudo-inverse of "
                           "(35) damped below 0.05" if s_min else "") + "."]

    return table


def path_from_home(study: dict) -> list[str]:
    """`vdc-lab study soak_path_firings`: seed 1's firings' admittances on the path from home."""
    lines = ["| firing's admittance | x / y / z M/D/K | source | 20-80 Hz RMS per s [mm/s] | peak per s "
             "[Hz] | watch fired | fault |", "|---|---|---|---|---|---|---|"]
    for name, label in (("from_home_38s", "38.5 s (in contact)"), ("from_home_207s", "207.0 s (free)")):
        r = study.get(name)
        if r is None:
            continue
        mdk = " / ".join("/".join(f"{v:g}" for v in r[a]) for a in "xyz")
        fired = ", ".join(f"{t:g}" for t in r["watch_fired_s"]) or "never"
        rms = " / ".join(f"{w['band_rms_mm_s']:g}" for w in r["per_s"])
        peaks = " / ".join(f"{w['peak_hz']:g}" for w in r["per_s"])
        lines.append(f"| {label} | {mdk} | {r['source']} | {rms} | {peaks} | {fired} | "
                     f"{r['fault'] or 'none'} |")
    return lines + ["", "From home: 0.3 s at rest, then the path (section 5.3) with the firing's "
                    "admittance set at its start, 10 s, the watch observing only; the first with an "
                    "obstacle 3 cm below the tool."]
