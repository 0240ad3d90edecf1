"""The five control laws behind one interface, on the default (realistic) plant.

Each law holds the arm without force and settles a constant push at f / K_d
on an admittance set no other test uses (M_d 2 kg, D_d 100 N s/m, K_d 200
N/m on every axis), fed by the ground-truth force so that the law, not the
observer, is measured.  Two baselines miss the 2 % on this plant, and the
tests say so (``xfail``, strict) with the measurement that explains it:
docs/controllers.md, "What each law cannot render".  What does hold for
them is tested too: without static friction, on the nominal robot and
settled, both render f / K_d within 2 % (``studies.impedance_statics``).
"""

from __future__ import annotations

import functools
import logging

import numpy as np
import pytest

from app.choices import CONTROLLER_NAMES
from app.controllers import CONTROLLERS, build_controller, controller_for, controller_spec
from app.experiments.push import hold_then_push, rendered_error
from app.simulation import Simulation, SimulationConfig
from controller.admittance import AdmittanceParameters
from controller.control_law import ControlLaw, Limitation
from controller.errors import InvalidParameter
from studies.impedance_statics import LAWS, residual_cell

SET = AdmittanceParameters(M_d=[2.0] * 3, D_d=[100.0] * 3, K_d=[200.0] * 3)
PUSH = np.array([8.0, -8.0, 8.0, 0.0, 0.0, 0.0])  # N at {E}: 40 mm per axis at K_d
HOLD_S, SETTLE_S, MEAN_S = 5.0, 3.0, 2.0

#: Static friction leaves these impedance laws (no integral action, no force
#: feedback) short of f / K_d (`vdc-lab study controllers --only statics,residual`:
#: without it and settled they are within 2 %; docs/controllers.md).
FRICTION_BOUND = {
    "torque_feedback_impedance": "link friction and the motor friction left by the torque "
                                 "feedback hold the push 71-81 % short of f / K_d",
    "operational_space_impedance": "the motors' and links' static friction hold the push "
                                   "82-87 % short of f / K_d",
}


@pytest.fixture(scope="module", params=CONTROLLER_NAMES)
def run(request):
    """Hold, then push, with one law: the tool's path and what the law is."""
    name = request.param
    sim = Simulation(SimulationConfig(controller=name, admittance=SET, force_source="truth"))
    return {"name": name, "sim": sim, **hold_then_push(sim, PUSH, HOLD_S, SETTLE_S, MEAN_S)}


def test_every_law_holds_the_arm_still_without_force(run):
    drift = run["drift"]
    print(f"\n{run['name']}: largest drift over {HOLD_S:g} s {1e3 * drift:.3f} mm")
    assert drift < 1e-3


def test_every_law_settles_a_constant_push_at_f_over_k_d(run, request):
    name = run["name"]
    if name in FRICTION_BOUND:
        request.applymarker(pytest.mark.xfail(strict=True, reason=FRICTION_BOUND[name]))
    error = rendered_error(run["pushed"], run["rest"], SET.K_d, PUSH)
    print(f"\n{name}: K_d x displacement / f - 1 per axis {np.round(error, 4)}")
    assert np.all(np.abs(error) < 0.02), error


@functools.cache
def _settled(law: str) -> dict:
    """The push by ``law`` without static friction, nominal robot, ideal sensors, settled."""
    return residual_cell(law, "ideal_sensors")


@pytest.mark.parametrize("law", LAWS)
def test_the_impedance_laws_render_k_d_without_static_friction_on_the_nominal_robot(law):
    # Settled 10 s (their slow pole leaves the tests' 3 s window short) with
    # ideal sensors: the torque loop at B_th / B = 0.2 limit-cycles near 200 Hz
    # on realistic sensors once no static friction damps it (the study's runs).
    r = _settled(law)
    error = np.array(r["statics_error"])
    print(f"\n{law}: K_d x displacement / f - 1 per axis {np.round(error, 4)}")
    assert np.all(np.abs(error) < 0.02), error
    assert r["high_band_torque_rms_nm"] < 1.0


def test_the_torque_feedback_impedance_renders_k_d_on_q_bar_and_the_joint_springs_add_in_series():
    # Its own spring (at the static-equivalent q_bar) within 1 %; the rest of the
    # displacement is the joint springs' J k^-1 J^T f (pinocchio's J, the plant's k).
    r = _settled("torque_feedback_impedance")
    own, series = np.array(r["own_spring_error"]), np.array(r["series_springs"])
    model = np.array(r["series_springs_model"])
    print(f"\nown spring {np.round(own, 4)}, springs in series {np.round(series, 4)} "
          f"(J k^-1 J^T f: {np.round(model, 4)})")
    assert np.all(np.abs(own) < 0.01), own
    assert np.all(model > 0.003) and np.allclose(series, model, rtol=0.1), (series, model)


def test_every_law_is_a_control_law_that_says_what_it_cannot_render(run):
    law = run["sim"].controller
    assert isinstance(law, ControlLaw)
    spec = controller_spec(run["name"])
    assert all(isinstance(lim, Limitation) for lim in spec.limitations)
    # A law without force feedback says it does not read f_e and keeps the arm's inertia.
    if run["name"] in FRICTION_BOUND:
        assert {"M_d", "f_e"} <= {lim.term for lim in spec.limitations}
    assert np.all(np.abs(run["sim"].tau) <= run["sim"].gains.torque_limit)


def test_selecting_a_law_logs_what_it_cannot_render(caplog):
    sim = Simulation(SimulationConfig(admittance=SET))
    with caplog.at_level(logging.INFO, logger="app.controllers"):
        build_controller("operational_space_impedance", sim.arm, sim.gains, SET)
    text = caplog.text
    assert "operational_space_impedance does not render M_d" in text
    assert "does not render f_e" in text


def test_an_unknown_law_is_refused_with_the_valid_names():
    with pytest.raises(InvalidParameter, match="position_admittance"):
        controller_spec("pid")
    with pytest.raises(InvalidParameter, match="operational_space_impedance"):
        SimulationConfig(controller="impedance")
    assert set(CONTROLLERS) == set(CONTROLLER_NAMES)


def test_a_law_built_for_a_running_loop_starts_where_the_arm_is():
    sim = Simulation(SimulationConfig(admittance=SET))
    sim.run(0.5)
    for name in CONTROLLER_NAMES:
        before = sim.meas.tool_position.copy()
        sim.controller = controller_for(sim, name)
        sim.controller_name = name
        sim.run(0.5)
        moved = np.linalg.norm(sim.meas.tool_position - before)
        assert moved < 1e-3, (name, moved)
