"""Which controller and rendering render what the sliders say: measured on the FRF summaries.

The dashboard's sliders promise an admittance, 1 / (M_d s² + D_d s + K_d)
per axis. ``vdc-lab experiment frf`` measures, per set, condition and force
source, how far the arm's response to force is from it at every line
(``magnitude_error_db``, ``phase_error_deg``). :func:`rendering_match` scores
one summary by the share of its lines over 0.1-3 Hz that are within 1 dB and
5 degrees (the project's target), fed by the observer (the dashboard's force
source at start), free space and contact, every set, every axis; a run the
law refuses (outside its envelope) counts all its lines as misses.
:func:`closest` is the best score (the smaller median error breaks a tie).
The dashboard opens on it (``app.choices.DASHBOARD_RENDERING``,
docs/dashboard.md, "Defaults").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The band over which the sliders are judged [Hz], and the tolerances [dB], [deg].
MATCH_BAND_HZ = (0.1, 3.0)
MATCH_DB = 1.0
MATCH_DEG = 5.0


@dataclass(frozen=True)
class RenderingMatch:
    """How closely one summary's runs render the desired admittance.

    Attributes:
        controller, rendering: what ran (the summary's ``controller``, default
            ``"vdc"``, and ``rendering``).
        lines: FRF lines judged (the refused runs' included).
        within: lines within ``MATCH_DB`` and ``MATCH_DEG``.
        median_db, median_deg: median absolute magnitude [dB] and phase [deg]
            error over the measured lines.
        refused: runs of this source the law refused.
    """

    controller: str
    rendering: str
    lines: int
    within: int
    median_db: float
    median_deg: float
    refused: int

    @property
    def fraction(self) -> float:
        return self.within / self.lines if self.lines else 0.0


def rendering_match(frf: dict, source: str = "observer") -> RenderingMatch:
    """Score one ``vdc-lab experiment frf`` summary fed by ``source`` (module docstring)."""
    lo, hi = MATCH_BAND_HZ
    lines = within = 0
    db, deg, per_run = [], [], []
    for conditions in frf["runs"].values():
        for condition, sources in conditions.items():
            run = sources.get(source) if condition != "held" else None
            if not run:
                continue
            for axis in "xyz":
                a = run[axis]
                f = np.asarray(a["frequency_hz"], dtype=float)
                band = (f >= lo - 1e-9) & (f <= hi + 1e-9)
                e_db = np.abs(np.asarray(a["magnitude_error_db"], dtype=float)[band])
                e_deg = np.abs(np.asarray(a["phase_error_deg"], dtype=float)[band])
                lines += int(band.sum())
                within += int(np.sum((e_db <= MATCH_DB) & (e_deg <= MATCH_DEG)))
                db.extend(e_db)
                deg.extend(e_deg)
                per_run.append(int(band.sum()))
    refused = [k for k in frf.get("refused", {}) if k.endswith(f"/{source}")]
    lines += len(refused) * 3 * (int(np.median(per_run)) if per_run else 0)
    return RenderingMatch(
        controller=str(frf.get("controller", "vdc")), rendering=str(frf["rendering"]),
        lines=lines, within=within,
        median_db=float(np.median(db)) if db else float("nan"),
        median_deg=float(np.median(deg)) if deg else float("nan"), refused=len(refused))


def closest(*summaries: dict, source: str = "observer") -> RenderingMatch:
    """The best of ``summaries`` by :func:`rendering_match` (ties: the smaller median error)."""
    scores = [rendering_match(s, source) for s in summaries]
    return max(scores, key=lambda m: (m.fraction, -m.median_db, -m.median_deg))


def match_table(*summaries: dict) -> list[str]:
    """Markdown lines: every summary's score, the closest marked."""
    best = closest(*summaries)
    lines = ["| controller | rendering | lines within 1 dB and 5° (0.1-3 Hz, observer-fed) "
             "| median error | refused runs |", "|---|---|---|---|---|"]
    for m in (rendering_match(s) for s in summaries):
        mark = " **(closest)**" if (m.controller, m.rendering) == (best.controller, best.rendering) else ""
        lines.append(f"| {m.controller} | {m.rendering}{mark} | {m.within} of {m.lines} "
                     f"({100 * m.fraction:.0f} %) | {m.median_db:.2f} dB, {m.median_deg:.1f}° "
                     f"| {m.refused} |")
    return lines


__all__ = ["MATCH_BAND_HZ", "MATCH_DB", "MATCH_DEG", "RenderingMatch", "closest", "match_table",
           "rendering_match"]
