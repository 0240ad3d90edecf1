"""The viser dashboard: the arm live, wrench arrows, drag, admittance controls, plots."""

from .dashboard import *  # noqa: F401,F403  (re-exported until the split lands)
from .dashboard import __all__  # noqa: F401
