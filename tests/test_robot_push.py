"""Every shipped arm settles a constant push at f / K_d and holds still without force.

The protocol of ``tests/test_controllers.py`` (the Gen3's, every law there),
here with the paper's VDC on the FR3 and the UR5: the realistic default plant
of each arm (``PlantParameters.for_robot``), the ground-truth force (the law,
not the observer, is measured), gains from each description
(``VdcGains.for_robot``: the Gen3's motor-loop bandwidth and damping ratio
joint for joint, ``assets/robots/*.json``, "gains").
"""

from __future__ import annotations

import numpy as np
import pytest

from app.experiments.push import hold_then_push, rendered_error
from app.simulation import Simulation, SimulationConfig
from controller.admittance import AdmittanceParameters

SET = AdmittanceParameters(M_d=[2.0] * 3, D_d=[100.0] * 3, K_d=[200.0] * 3)
PUSH = np.array([8.0, -8.0, 8.0, 0.0, 0.0, 0.0])  # N at {E}: 40 mm per axis at K_d
HOLD_S, SETTLE_S, MEAN_S = 5.0, 3.0, 2.0


@pytest.fixture(scope="module", params=["fr3", "ur5"])
def run(request):
    """Hold, then push, on one arm: the tool's path."""
    sim = Simulation(SimulationConfig(robot=request.param, admittance=SET, force_source="truth"))
    return {"robot": request.param, "sim": sim,
            **hold_then_push(sim, PUSH, HOLD_S, SETTLE_S, MEAN_S)}


def test_the_arm_runs_with_its_own_joint_count_and_home(run):
    sim = run["sim"]
    assert sim.arm.robot.name == run["robot"] == sim.plant.robot.name
    assert sim.meas.q.shape == (sim.arm.robot.n_joints,) == sim.controller.kf_hat.shape
    np.testing.assert_allclose(run["x0"], [0.45, 0.0, 0.25], atol=2e-3)


def test_the_arm_holds_still_without_force(run):
    drift = run["drift"]
    print(f"\n{run['robot']}: largest drift over {HOLD_S:g} s {1e3 * drift:.3f} mm")
    assert drift < 1e-3


def test_a_constant_push_settles_at_f_over_k_d(run):
    error = rendered_error(run["pushed"], run["rest"], SET.K_d, PUSH)
    print(f"\n{run['robot']}: K_d x displacement / f - 1 per axis {np.round(error, 4)}")
    assert np.all(np.abs(error) < 0.02), error
