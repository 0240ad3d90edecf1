"""Tables of `vdc-lab study stop_windup`'s soak windows with one cause removed at a time
(``studies.stop_window``: ``WINDOW_CHANGES`` and the damper's settings)."""

from __future__ import annotations

#: What each variant changes from the window's start, as the table says it.
LABELS = {"default": "nothing (the soak as recorded)",
          "joint6_stop_out": "joint 6's soft stops moved 0.06 rad outward",
          "joint6_free": "joint 6's soft limit taken away (fault monitor's hard limit left)",
          "obstacle_soft": "the obstacle at 1 kN/m instead of 5",
          "obstacle_off": "the obstacle gone",
          "truth_fed": "the admittance fed by the plant's true force",
          "no_inertia": "M_d = 0 on every axis (no inertia shaping)",
          "damped": "the pseudo-inverse damped from s_min < 0.1, up to 0.1",
          "no_resolve": "`resolve_held` off"}

#: The gain probes (``studies.stop_window.GAIN_PROBES``), as the table says them.
PROBES = {"kb_half": "K_B, K_O (link, object velocity feedback) halved",
          "kb_double": "K_B, K_O doubled", "kvphi_half": "k_vphi (motor velocity gain) halved",
          "kvphi_double": "k_vphi doubled"}


def _label(variant: str) -> str:
    if variant.startswith("sr"):
        threshold, damping = variant[2:].split("_")
        return f"the pseudo-inverse damped from s_min < {threshold}, up to {damping}"
    if variant.startswith("speed"):
        return f"`speed_limit` {variant[len('speed'):]} rad/s"
    if variant.startswith("acc_lp"):
        return f"x_ddot low-passed at {variant[len('acc_lp'):]} Hz instead of 5"
    if variant in PROBES:
        return PROBES[variant]
    if "_" in variant and variant.split("_")[0][:4] in ("band", "blen"):
        return " and ".join(_label(v) for v in variant.split("_"))
    if variant.startswith("rdamp"):
        return f"`resolve_damping` {variant[len('rdamp'):]}"
    if variant.startswith("margin"):
        return f"`resolve_margin` {variant[len('margin'):]} rad/s"
    if variant.startswith("band"):
        return f"`release_band` {variant[len('band'):]} rad/s"
    if variant.startswith("blend"):
        return f"`resolve_blend` {variant[len('blend'):]} rad/s"
    return LABELS.get(variant, variant)


def stop_causes(window: str, variants: tuple[str, ...], span: float):
    """`vdc-lab study stop_windup --only W,W_V...`: window ``window`` with each variant, one row
    each; the joint-6 columns from the 0.5 s starting at ``span`` [s]."""

    def table(study: dict) -> list[str]:
        lines = [f"| changed from the window's start | watch fired [s] | fault | largest 20-80 Hz "
                 f"RMS [mm/s] / peak [Hz] | at {span:g}-{span + 0.5:g} s: joint 6 held [share] / "
                 "switches per s | joint 6's dq_r before the damper, 5-95 % [mrad/s] | "
                 "s_min of J / without joint 6 | in contact |",
                 "|---|---|---|---|---|---|---|---|"]
        first = None
        for v in variants:
            run = study.get(window if v == "default" else f"{window}_{v}")
            if run is None:
                continue
            first = first or run
            late = [w for w in run["windows"] if w["t"] >= run["from_s"] + 1.0]
            top = max(late, key=lambda w: w["band_rms_mm_s"])
            w = next(w for w in run["windows"] if w["t"] == span)
            fired = ", ".join(f"{t:g}" for t in run["watch_fired_s"]) or "never"
            lo, hi = w.get("joint6_plain_mrad_s", ("-", "-"))
            s_lo, s_hi = w.get("s_min", ("-", "-"))
            lines.append(f"| {_label(run['variant'])} | {fired} | {run.get('fault') or 'none'} | "
                         f"{top['band_rms_mm_s']:g} / {top['peak_hz']:g} | "
                         f"{w['joint6_held_share']:g} / {w['joint6_switches_per_s']:g} | {lo} to {hi} | "
                         f"{s_lo}-{s_hi} / {w.get('s_min_without_joint6', '-')} | "
                         f"{w['contact_share']:g} |")
        if first is None:
            return lines
        return lines + ["", f"The soak of seed {first['seed']} up to {first['from_s']:g} s, then "
                        f"{first['to_s'] - first['from_s']:g} s with the row's change and the watch "
                        "observing only; the largest RMS of the 0.5 s spans from 1 s after the "
                        "window's start; joint 6's required velocity as the redundancy resolution "
                        "(35) first gives it (negative: into its lower stop); the Jacobian's "
                        "smallest singular value (the pseudo-inverse is damped below 0.05) and the "
                        "largest of the Jacobian without joint 6's column."]

    return table



#: The soak windows of every firing of the 10-minute soaks: (file, run name, label).
FIRING_WINDOWS = (("stop_windup", "seed2_392s", "seed 2, 390.5-393.5 s"),
                  ("soak_path_firings", "seed1_38s", "seed 1, 37-40 s"),
                  ("soak_path_firings", "seed1_207s", "seed 1, 205.5-208.5 s"))


def firing_candidates(variants: tuple[str, ...]):
    """`vdc-lab study stop_windup` and `soak_path_firings`, ``--only W,W_V...``: each firing's
    window with each variant ``V``, one row per variant: the watch's firings, the largest
    20-80 Hz RMS and its peak frequency, and how far joint 6 gets from the soak's stop."""

    def table(stop: dict, path: dict) -> list[str]:
        files = {"stop_windup": stop, "soak_path_firings": path}
        lines = ["| changed from the window's start | " + " | ".join(
            f"{label}: watch fired [s] / largest RMS [mm/s] at [Hz]" for _, _, label in FIRING_WINDOWS)
            + " | seed 2: joint 6 from its stop, largest [mrad] |",
            "|---|" + "---|" * (len(FIRING_WINDOWS) + 1)]
        for v in variants:
            cells, j6 = [], "-"
            for source, window, _ in FIRING_WINDOWS:
                run = files[source].get(window if v == "default" else f"{window}_{v}")
                if run is None:
                    cells.append("-")
                    continue
                late = [w for w in run["windows"] if w["t"] >= run["from_s"] + 1.0]
                top = max(late, key=lambda w: w["band_rms_mm_s"])
                fired = ", ".join(f"{t:g}" for t in run["watch_fired_s"]) or "never"
                cells.append(f"{fired} / {top['band_rms_mm_s']:g} at {top['peak_hz']:g}")
                if source == "stop_windup":
                    j6 = f"{max(w['joint6_from_stop_mrad'][1] for w in run['windows']):g}"
            lines.append(f"| {_label(v)} | " + " | ".join(cells) + f" | {j6} |")
        return lines + ["", "Each window: the soak (seed 2's on `resolve_blend` 0.2 rad/s, seed 1's "
                        "on 0.05, as recorded) up to its start, then 3 s with the row's change and "
                        "the watch observing only; the largest 20-80 Hz RMS of the tool velocity "
                        "over the 0.5 s spans from 1 s after the start (the watch's classifier "
                        "calls 10 mm/s ringing) and the peak frequency of that span (Welch, 2 Hz "
                        "resolution); joint 6's largest distance from the soak's stop over the "
                        "window (seed 2's window: joint 6 at its stop); -: not run."]

    return table


def acceleration_cutoff(*studies: dict) -> list[str]:
    """`vdc-lab study acceleration_cutoff` (one summary per seed): Table 2's, the drag's and the
    push step's errors per seed and cut-off of the measured tool acceleration's low-pass."""
    lines = ["| seed | x_ddot low-pass [Hz] | Table 2, RMS error [% of peak]: x / y / z / x-moment | "
             "drag, estimate minus fit, RMS: x / y / z [N] / x-moment [N m] | push panel's 10 N "
             "step on z, RMS error [% of the desired peak] |", "|---|---|---|---|---|"]
    for study in studies:
        runs = sorted((v for k, v in study.items() if k.startswith("cutoff")),
                      key=lambda r: -r["cutoff_hz"])
        for run in runs:
            t, d = run["table2_rms_pct"], run["drag_rms"]
            lines.append(f"| {run['seed']} | {run['cutoff_hz']:g}"
                         f"{' (default)' if run['cutoff_hz'] == 5.0 else ''} | "
                         + " / ".join(f"{t[a]:.2f}" for a in ("x", "y", "z", "rx")) + " | "
                         + " / ".join(f"{d[a]:.2f}" for a in ("x", "y", "z")) + f" / {d['rx']:.3f} | "
                         f"{run['push_step_error_pct']:.2f} |")
    return lines + ["", "Observer-fed, the default loop with every controller built with the row's "
                    "`task_acceleration_cutoff_hz` (`vdc-lab experiment estimation` and `drag`'s "
                    "protocols on the seed's plant; the push: z M/D/K 20/300/1500, observer-fed, "
                    "the default plant, `app.push.headless.run_push`, as the push panel's test)."]


def acceleration_cutoff_soaks(study: dict, *recorded: dict) -> list[str]:
    """`vdc-lab study acceleration_cutoff --only soak_seedS_cutoff4`: each 10-minute soak at
    the lower cut-off beside the recorded soak of the same seed (``recorded``, seeds 0, 1, 2)."""
    lines = ["| seed | watch firings at 5 Hz (the recorded soak) [s] | at 4 Hz: watch firings | ok | "
             "divergences / faults / joint-limit holds / saturation holds | worst k_f_hat error [%] "
             "| in contact [ticks] |", "|---|---|---|---|---|---|---|"]
    for seed, before in enumerate(recorded):
        run = study.get(f"soak_seed{seed}_cutoff4")
        if run is None:
            continue
        at = ", ".join(e.split("s ")[0][2:] for e in before["stability_events"]) or "none"
        lines.append(f"| {seed} | {before['stability_firings']} ({at}) | {run['stability_firings']} | "
                     f"{run['ok']} | {run['divergences']} / {len(run['faults'])} / "
                     f"{run['joint_limit_holds']} / {run['saturation_holds']} | "
                     f"{run['kf_hat_worst_error'] * 100:.2f} | {run['contact_ticks']} |")
    return lines + ["", "`vdc-lab soak --minutes 10 --seed S` on the default loop but for the "
                    "measured tool acceleration's low-pass at 4 Hz (every controller built with it); "
                    "the recorded soaks are `static/report/soak_kf/seedS_10min.json`."]


#: The stop windows on the default ``resolve_blend`` (0.2 rad/s): run name per window.
GEOMETRY_RUNS = ("seed0_120s_blend0.2", "seed2_280s_blend0.2", "seed2_394s_blend0.2",
                 "seed0_598s_blend0.2", "seed2_392s")


def stop_geometry(study: dict) -> list[str]:
    """`vdc-lab study stop_windup`: each window at joint 6's stop on 0.2 rad/s, the arm's
    distance from a singularity and what the first solution asks of joint 6."""
    lines = ["| window | watch fired [s] | s_min of J / largest without joint 6 | joint 6's dq_r before "
             "the damper, most into the stop [rad/s] | largest required speed [mm/s] | largest "
             "20-80 Hz RMS [mm/s] | in contact [share] |", "|---|---|---|---|---|---|---|"]
    for name in GEOMETRY_RUNS:
        run = study.get(name)
        if run is None or "s_min" not in run["windows"][0]:
            continue
        ws = run["windows"]
        fired = ", ".join(f"{t:g}" for t in run["watch_fired_s"]) or "never"
        speed = max(max(abs(v) for v in w["required_velocity_mm_s"]) for w in ws)
        contact = [w["contact_share"] for w in ws]
        lines.append(
            f"| seed {run['seed']}, {run['from_s']:g}-{run['to_s']:g} s | {fired} | "
            f"{min(w['s_min'][0] for w in ws):g}-{max(w['s_min'][1] for w in ws):g} / "
            f"{max(w['s_min_without_joint6'] for w in ws):g} | "
            f"{min(w['joint6_plain_mrad_s'][0] for w in ws) / 1e3:g} | {speed:g} | "
            f"{max(w['band_rms_mm_s'] for w in ws):g} | {min(contact):g}-{max(contact):g} |")
    return lines + ["", "Each window at `resolve_blend` 0.2 rad/s from its start (seed 2's 390.5 s "
                    "window on the soak at 0.2 rad/s throughout), the watch observing only; per "
                    "0.5 s span, the extremes over the window: the Jacobian's smallest singular "
                    "value (the pseudo-inverse of (35) is damped below 0.05) and that of the "
                    "Jacobian without joint 6's column, the 5th percentile of joint 6's required "
                    "velocity from the first solution of (35) (negative: into its lower stop), "
                    "the largest required tool speed on one axis (mean over a span), the band "
                    "RMS and the contact share."]


__all__ = ["FIRING_WINDOWS", "GEOMETRY_RUNS", "LABELS", "PROBES", "acceleration_cutoff",
           "acceleration_cutoff_soaks", "firing_candidates",
           "stop_causes", "stop_geometry"]
