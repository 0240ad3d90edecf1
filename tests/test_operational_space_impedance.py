"""The rigid operational-space impedance renders K_d where its model holds:
joints 25 times stiffer than the Gen3's and no static friction (on the
Gen3's own joints the springs add in series, about 1.5 % at 250 N/m, and
static friction holds a push short: docs/controllers.md)."""

from __future__ import annotations

import numpy as np
import pytest

from app.plant import load_ideal_plant_parameters
from app.simulation import Simulation, ideal_config
from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter
from controller.gains import VdcGains
from controller.model import nominal_arm_model
from controller.operational_space_impedance import OperationalSpaceImpedance

STIFF = AdmittanceParameters(M_d=[1.0] * 3, D_d=[150.0] * 3, K_d=[1000.0, 800.0, 1200.0])
PUSH = np.array([-10.0, 8.0, 12.0, 0.0, 0.0, 0.0])  # 10 mm on every axis at K_d


def stiff_frictionless_plant():
    p = load_ideal_plant_parameters()
    z = np.zeros(7)
    return p.replace(
        joints=p.joints.replace(joint_stiffness=25.0 * np.asarray(p.joints.joint_stiffness)),
        # The plant refuses explicit springs this stiff at 10 sub-steps (omega h > 1).
        simulation=p.simulation.replace(physics_substeps=12),
        friction=p.friction.replace(link_coulomb=z, motor_coulomb=z, motor_stribeck=z,
                                    link_load_friction=0.0, motor_load_friction=0.0))


def test_with_very_stiff_joints_it_renders_k_d_within_1_percent():
    sim = Simulation(ideal_config(plant=stiff_frictionless_plant(), admittance=STIFF,
                                  controller="operational_space_impedance", force_source="truth"))
    sim.run(0.5)
    rest = sim.meas.tool_position.copy()
    sim.run(2.0, PUSH)
    pushed = np.mean([sim.step(PUSH).tool_position for _ in range(500)], axis=0)
    rendered = PUSH[:3] / (pushed - rest)
    print(f"\nrendered stiffness [N/m]: {np.round(rendered, 1)} (K_d {STIFF.K_d})")
    np.testing.assert_allclose(rendered, STIFF.K_d, rtol=0.01)


def test_an_unknown_damping_velocity_is_refused_with_the_options():
    with pytest.raises(InvalidParameter, match="motor"):
        OperationalSpaceImpedance(nominal_arm_model(), VdcGains(), STIFF, damping_velocity="tool")
