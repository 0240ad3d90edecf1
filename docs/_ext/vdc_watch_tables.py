"""Tables of what the stability watch fires on outside the envelope's runs (``studies/watch_causes.py``)."""

from __future__ import annotations


def _axes(v) -> str:
    return " / ".join(f"{x:g}" for x in v)


def soft_limit(study: dict) -> list[str]:
    """The drag into joint 4's soft limit, watch observing only, per variant."""
    lines = ["| variant | damper rate [1/s] | joint 4 from its limit [rad] | tool velocity std "
             "x / y / z [mm/s] | strongest [Hz] | 20-80 Hz RMS x / y / z [mm/s] | joint range, "
             "largest [mrad] | watch fired [s] | fault |", "|---|---|---|---|---|---|---|---|---|"]
    for r in study["runs"]:
        fired = ", ".join(f"{t:.2f}" for t in r["watch_fired_s"]) or "never"
        lines.append(f"| {r['variant']} | {r['damper_rate']:g} | {r['distance_to_limit_rad']:.3f} | "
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
