"""The scripted push's table (``vdc-lab push --json``), rendered from its JSON files."""

from __future__ import annotations


def push_step(*runs: dict) -> list[str]:
    """One row per ``vdc-lab push`` run: force source, rest before the push, the error."""
    lines = ["| push | fed by | at rest before [s] | M/D/K | RMS error / peak desired | RMS error |",
             "|---|---|---|---|---|---|"]
    for r in runs:
        m, d, k = r["mdk"]
        lines.append(f"| {r['push']} | {r['force_source']} | {r['settle_s']:g} | {m:g}/{d:g}/{k:g} | "
                     f"{r['error_percent']:.2f} % | {1e3 * r['rms_error']:.3f} mm |")
    return lines
