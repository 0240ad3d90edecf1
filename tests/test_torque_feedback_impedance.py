"""The torque-feedback impedance at its default ``B_th / B`` holds the admittance of
section 5.3, whose x, y damping (1000 N s/m) every comparison protocol but the FRF's
other sets runs: at 0.2 the torque feedback's gain ``B / B_th`` multiplied that damping
into a 200-250 Hz cycle at the motors' limits from the first 20 ms on
(`vdc-lab study torque_feedback_saturation`, docs/controllers.md)."""

from __future__ import annotations

import numpy as np

from app.simulation import Simulation, SimulationConfig, section53_admittance
from controller.torque_feedback import TorqueFeedbackSettings

HOLD_TICKS = 500


def test_the_default_torque_loop_holds_section_5_3_without_a_motor_at_its_limit():
    sim = Simulation(SimulationConfig(controller="torque_feedback_impedance",
                                      admittance=section53_admittance()))
    limit = np.asarray(sim.gains.torque_limit, dtype=float)
    ratio = np.zeros((HOLD_TICKS, len(limit)))
    for k in range(HOLD_TICKS):
        sim.step()
        ratio[k] = np.abs(sim.tau) / limit
    print(f"\nB_th / B {TorqueFeedbackSettings().inertia_ratio:g}: largest |tau| / limit per "
          f"joint {np.round(ratio.max(axis=0), 3)}")
    # Measured: 0.28 of the limit at most (joint 2) at 0.7; at 0.2, 96.6 % of the ticks at it.
    assert ratio.max() < 0.6
