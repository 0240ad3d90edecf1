"""``studies.acceleration_cutoff``: the controllers built inside its context low-pass the
measured tool acceleration at the study's cut-off, and those built after it at the default."""

from __future__ import annotations

import numpy as np

from app.simulation import table1_admittance
from controller.filters import sos_step
from controller.hierarchical import AdmittanceVdcController, VdcGains
from controller.model import nominal_arm_model
from studies.acceleration_cutoff import acceleration_cutoff


def _cutoff(ctrl) -> float:
    return ctrl._acc_filter.params.cutoff_hz


def test_inside_the_context_every_controller_takes_the_cut_off_and_after_it_the_default():
    arm = nominal_arm_model()
    default = VdcGains().filters.task_acceleration_cutoff_hz
    with acceleration_cutoff(2.5):
        inside = AdmittanceVdcController(arm, VdcGains(), table1_admittance())
    after = AdmittanceVdcController(arm, VdcGains(), table1_admittance())
    assert _cutoff(inside) == 2.5 != default
    assert _cutoff(after) == default
    # The filters differ: a step of the twist's derivative passes the lower cut-off more slowly.
    out = []
    for ctrl in (inside, after):
        b, a, z = ctrl._acc_sos
        z[:] = 0.0
        y = np.zeros(6)
        for _ in range(50):
            sos_step(b, a, z, np.ones(6), y)
        out.append(y[0])
    assert out[0] < out[1]
