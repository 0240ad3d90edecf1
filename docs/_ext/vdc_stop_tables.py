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


__all__ = ["LABELS", "stop_causes"]
