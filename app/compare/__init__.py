"""``vdc-lab compare``: every protocol the project has, on every controller, in one report.

The protocols are the experiments' own (``app.experiments``: the constant
push, the frequency response, section 5.3 in contact, free-space tracking,
the tick's cost) and the envelope sweep's (``app.sweep``), each run with
``SimulationConfig(controller=NAME)``; the runs go to Ray like the sweeps'.
"""

from ._claim import claim_lines, decide
from ._grid import GRIDS, PROTOCOLS, CompareGrid, grid_named
from ._run import run_compare
from ._table import comparison_table, frf_table, laws_table

__all__ = ["GRIDS", "PROTOCOLS", "CompareGrid", "claim_lines", "comparison_table", "decide",
           "frf_table", "grid_named", "laws_table", "run_compare"]
