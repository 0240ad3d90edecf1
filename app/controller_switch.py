"""Starting a control law from the state another one left, between two ticks.

A law switched in mid-run must not know it was not there from the start: its
integrators and estimates start at the measured state, as after a ``reset``
at that pose, and the targets the user set carry over. What carries over and
what starts fresh:

* the desired point x_d: the scenario's (the held point of free drag, or the
  trajectory's sample), so the arm does not run to a new target;
* the desired orientation R_d: the running law's, when both laws have one
  (a new law would otherwise take the tool's present orientation, and a
  rotation spring, K_rot > 0, would lose the deflection it holds);
* the admittance state: the virtual model starts at the tool's position and
  velocity (``AdmittanceVdcController.reset``);
* the null-space posture reference: the present configuration;
* the adaptive estimates (inertial parameters, k_f, friction): the new law's
  initial ones, as at every start; the old law's are fitted to its own loop.

The momentum observer is not the law's and keeps running, so the wrench the
new law reads is continuous across the switch.
"""

from __future__ import annotations

import numpy as np


def start_from_current_state(law, running, meas, x_d: np.ndarray) -> None:
    """Start ``law`` at measurement ``meas`` (q, dq, phi, dphi) with desired
    point ``x_d`` [m], taking over ``running``'s desired orientation (module
    docstring). ``law`` is not yet running; ``running`` is left as it is."""
    law.reset(meas.q, meas.dq, meas.phi, meas.dphi, x_d=np.asarray(x_d, dtype=float).copy())
    R_d = getattr(running, "R_d", None)
    if R_d is not None and hasattr(law, "R_d"):
        law.R_d = np.array(R_d, dtype=float)


__all__ = ["start_from_current_state"]
