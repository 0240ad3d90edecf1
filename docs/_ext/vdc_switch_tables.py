"""The real-browser switching test's drag, measured without a browser
(``benchmarks.switch_drag --json``), rendered for ``vdc_tables``."""

from __future__ import annotations


def switch_drag(result: dict) -> list[str]:
    """One row per law and mouse gap: the tool's speed as the test reads it at a
    switch tick, and the test's motion figure with no switch."""
    lines = ["| law | mouse looked at every [s] | speed: slowest / 5th percentile / median / fastest [mm/s] "
             "| motion without a switch: median / largest [mm] | fault |",
             "|---|---|---|---|---|"]
    for r in result["rows"]:
        s, m = r["speed_mm_s"], r["motion_without_switch_mm"]
        lines.append(f"| `{r['law']}` | {r['gap_s']:g} | {s['min']:.1f} / {s['p5']:.1f} / {s['median']:.1f} / "
                     f"{s['max']:.1f} | {m['median']:.2f} / {m['max']:.2f} | {r['fault'] or 'none'} |")
    return lines
