"""Tables of ``vdc-lab compare``, rendered from its ``comparison.json`` for ``vdc_tables``.

The formatters are the command's own (``app.compare``), so the docs page and
the ``comparison.md`` the command writes show the same table.
"""

from __future__ import annotations

from app.compare import claim_lines, comparison_table, frf_table, laws_table


def comparison(doc: dict) -> list[str]:
    """Every protocol's figures per controller (push, tracking, contact, envelope, tick cost)."""
    return comparison_table(doc)


def comparison_frf(doc: dict) -> list[str]:
    """Per FRF set, condition and force source: each controller's band within 1 dB / 5 deg."""
    return frf_table(doc)


def comparison_claim(doc: dict) -> list[str]:
    """``vdc`` against ``vdc_rigid``: the verdict generated from the numbers."""
    return claim_lines(doc)


def comparison_laws(doc: dict) -> list[str]:
    """Each law compared, and the admittance terms it does not render (``app.controllers``)."""
    return laws_table(doc)
