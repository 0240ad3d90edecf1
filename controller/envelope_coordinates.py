"""The coordinates an admittance envelope is measured in, per translational axis.

A node of a map, and a refusal beside it, is a point (D_d [N s/m],
M_d/D_d [s], K_d/D_d [1/s]) on one of ``AXES``: ``controller.envelope``
judges an admittance on that grid and ``controller.envelope_refusal`` refuses
boxes beside it; both name the coordinates the same way in their messages.
"""

from __future__ import annotations

#: The translational axes an envelope can judge.
AXES = ("x", "y", "z")
#: Grid coordinates: name in messages and unit.
COORDINATES = (("D_d", "N s/m"), ("M_d/D_d", "s"), ("K_d/D_d", "1/s"))

__all__ = ["AXES", "COORDINATES"]
