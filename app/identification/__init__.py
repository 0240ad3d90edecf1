"""Identification of the observer's model on the plant (``vdc-lab identify``).

``excitation``: the section 5.1 / footnote 2 motion (a seeded sum of sines
tracked by a motor-side PD) and its recording; ``fit``: the offline
processing, the friction fits (eq. 8 and the load-dependent class) with the
inertial fit, and their held-out validation, on recorded arrays only;
``identify``: the experiment on the plant, written as the observer-model
file of ``app.observer_model``. The least squares themselves are
``controller.identification``.
"""

from .excitation import ExcitationTrajectory, JointTracker, record_excitation
from .fit import fit_friction_on_nominal, fit_observer_model, process
from .residual import held_out_residual
from .identify import IdentificationResult, main, run_identification

__all__ = [
    "ExcitationTrajectory", "IdentificationResult", "JointTracker", "fit_friction_on_nominal",
    "fit_observer_model", "held_out_residual", "main", "process", "record_excitation",
    "run_identification",
]
