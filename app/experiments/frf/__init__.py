"""``vdc-lab experiment frf``: the rendered admittance's frequency response, per axis.

Protocol (``/work/shared/notes/measuring-admittance.md``): the human applies
a periodic multisine force at {E}, on the lines 1 / T_p .. 5 Hz every 1 / T_p
(T_p = ``PERIOD`` = 10 s unless ``run`` is given another ``period``), each
axis on its own interleaved lines (k mod 3) with random phases, for several
periods; the first period (start-up, and in contact the preload ramp) is dropped.  The FRF is ``X / F`` per axis, X the true tool
position and F the true external force (human + contact), by the H1 estimate
of ``app.frf_analysis``, compared line by line with ``1 / (K_d - M_d w^2 + j D_d w)``.

Conditions: in free space, and in contact: the obstacle's surface just
under the tool, and a constant human push down (``CONTACT_PRELOAD`` times the
z multisine's RMS, ramped in during the first period) that keeps the tool
on it.  Every admittance set of ``ADMITTANCE_SETS`` runs with the admittance
fed by the observer, the F/T sensor and the ground truth.  The runs are
independent and go to Ray workers (one per core).
"""

from ._analysis import analyse, applied_force, used_force
from ._jobs import refused_jobs
from ._protocol import (AXES, CONDITIONS, CONTACT_PRELOAD, DEFAULT_PERIODS, FIT_BAND_HZ, HELD,
                        HELD_SCALE, HELD_SOURCES, LIMIT_RATIO, PERIOD, PERIOD_RANGE,
                        SURFACE_BELOW_TOOL, TARGET_BAND_HZ, TOP_LINE_HZ, axis_lines, check_period,
                        excitation, preload, run_condition)
from ._run import run
from ._sets import ADMITTANCE_SETS, KNOWN_SETS, MORE_SETS, AdmittanceSet
from ._summary import summarise, summarise_logs, virtual_lead

__all__ = ["ADMITTANCE_SETS", "AXES", "AdmittanceSet", "CONDITIONS", "CONTACT_PRELOAD",
           "DEFAULT_PERIODS", "FIT_BAND_HZ", "HELD", "HELD_SCALE", "HELD_SOURCES", "KNOWN_SETS",
           "LIMIT_RATIO", "MORE_SETS", "PERIOD", "PERIOD_RANGE", "SURFACE_BELOW_TOOL",
           "TARGET_BAND_HZ", "TOP_LINE_HZ", "analyse", "applied_force", "axis_lines",
           "check_period", "excitation", "preload", "refused_jobs", "run", "run_condition",
           "summarise", "summarise_logs", "used_force", "virtual_lead"]
