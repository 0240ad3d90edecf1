"""The comparison as one Markdown page: the laws, the table, the FRF and the claim."""

from __future__ import annotations

from ._claim import claim_lines
from ._table import comparison_table, frf_table, laws_table


def comparison_markdown(doc: dict, figures: list[str]) -> str:
    lines = ["# Controllers side by side", "", f"Command: `{doc['command']}`", "",
             f"Arm: {doc.get('robot', 'gen3')}", ""]
    lines += laws_table(doc) + [""] + comparison_table(doc) + ["", "## Rendered admittance: frequency response", ""]
    lines += frf_table(doc) + ["", "## The paper's claim, measured", ""] + claim_lines(doc)
    lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    return "\n".join(lines) + "\n"
