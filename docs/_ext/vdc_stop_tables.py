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


def _label(variant: str) -> str:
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


__all__ = ["GEOMETRY_RUNS", "LABELS", "stop_causes", "stop_geometry"]
