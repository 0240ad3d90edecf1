"""Switching the control law mid-run (``Simulation.set_controller``,
``ControlLoop.set_controller``): the new law starts from the state the old one
left, and a name that is no law changes nothing.

"At the switch" is measured against a twin: the same simulation, run with
the same inputs, that keeps the old law. Both laws render the same
admittance, so what the twins differ by in the first 0.2 s is the switch.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.choices import CONTROLLER_NAMES, DASHBOARD_RENDERING
from app.runtime import ControlLoop, LoopConfig
from app.simulation import Simulation, SimulationConfig, section53_admittance
from controller.errors import InvalidParameter, VdcError

#: The issue's bound on the tool's motion at a switch [m].
SWITCH_MOTION = 5e-3
PAIRS = (("vdc", "vdc_rigid"), ("vdc_rigid", "vdc"))


def _twins(controller: str, **config) -> tuple[Simulation, Simulation]:
    cfg = SimulationConfig(controller=controller, **config)
    return Simulation(cfg), Simulation(cfg)


def _after_switch(kept: Simulation, switched: Simulation, to: str, wrench, seconds: float = 0.2):
    """Switch ``switched`` to ``to``, run both twins ``seconds`` with the held
    ``wrench``; the tool's largest distance between them [m], and ``switched``'s
    tool positions after the switch."""
    np.testing.assert_allclose(switched.meas.tool_position, kept.meas.tool_position, atol=1e-9)
    switched.set_controller(to)
    gap, path = 0.0, []
    for _ in range(int(round(seconds / 1e-3))):
        a, b = kept.step(wrench), switched.step(wrench)
        assert np.isfinite(b.q).all() and np.isfinite(switched.tau).all()
        gap = max(gap, float(np.linalg.norm(a.tool_position - b.tool_position)))
        path.append(b.tool_position.copy())
    return gap, np.array(path)


@pytest.mark.parametrize("old, new", PAIRS)
def test_a_law_switched_in_while_the_arm_is_held_against_the_spring_keeps_it_there(old, new):
    # Section 5.3's z spring (K_d = 1200 N/m) held 10 N away from x_d: a new
    # law that took the tool's position as its desired point would let the
    # arm go another f / K_d = 8 mm.
    kept, switched = _twins(old, admittance=section53_admittance())
    push = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    for sim in (kept, switched):
        sim.run(2.0, push)
    held = switched.meas.tool_position.copy()
    assert held[2] - switched.x_d[2] > 5e-3  # the spring is deflected
    gap, path = _after_switch(kept, switched, new, push)
    assert switched.controller_name == new and switched.controller.flexible == (new == "vdc")
    assert gap < SWITCH_MOTION
    assert np.linalg.norm(path - held, axis=1).max() < SWITCH_MOTION


@pytest.mark.parametrize("rendering", ["paper", "compensated"])
@pytest.mark.parametrize("old, new", PAIRS)
def test_a_law_switched_in_while_the_arm_is_dragged_carries_on_the_motion(old, new, rendering):
    # Table 1 (no spring): 16 N along y drags the tool at f / D_d = 6.4 cm/s.
    # The compensated rendering's virtual model must start moving with the
    # tool: started at rest, the twins parted by 5.2 mm (measured).
    kept, switched = _twins(old, rendering=rendering)
    push = np.array([0.0, 16.0, 0.0, 0.0, 0.0, 0.0])
    for sim in (kept, switched):
        sim.run(1.0, push)
    before = switched.meas.tool_position.copy()
    gap, path = _after_switch(kept, switched, new, push)
    assert path[-1][1] - before[1] > 0.005  # it was moving, and keeps moving
    assert gap < SWITCH_MOTION


@pytest.mark.parametrize("name", ["pid", "", "VDC", None, 3])
def test_a_name_that_is_no_law_is_refused_and_the_running_law_keeps_running(name):
    kept, sim = _twins("vdc")
    for s in (kept, sim):
        s.run(0.2)
    running = sim.controller
    with pytest.raises(InvalidParameter, match="vdc_rigid"):
        sim.set_controller(name)
    assert sim.controller is running and sim.controller_name == "vdc"
    for _ in range(50):
        a, b = kept.step(), sim.step()
    np.testing.assert_allclose(b.tool_position, a.tool_position, atol=1e-12)


def test_switching_to_the_running_law_changes_nothing():
    sim = Simulation()
    sim.run(0.1)
    running = sim.controller
    sim.set_controller("vdc")
    assert sim.controller is running


def test_the_loop_builds_the_law_in_the_callers_thread_and_names_it_in_the_snapshot():
    loop = ControlLoop(LoopConfig())
    try:
        loop.run_ticks(100)
        with pytest.raises(VdcError):
            loop.set_controller("pid")
        assert loop.snapshot().controller == "vdc" and loop.sim.controller_name == "vdc"
        loop.set_controller("vdc_rigid")  # a stopped loop applies it at once
        loop.run_ticks(100)
        snap = loop.snapshot()
        assert snap.controller == "vdc_rigid" and not loop.sim.controller.flexible
        assert snap.fault is None
    finally:
        loop.stop()


def _off_line(ts: np.ndarray, xs: np.ndarray, t0: float) -> float:
    """The tool's largest distance [m], over 0.1 s from ``t0``, from the
    straight line that fits its path over the 0.1 s before."""
    before, after = (ts >= t0 - 0.1) & (ts < t0), (ts >= t0) & (ts <= t0 + 0.1)
    fit = np.polynomial.polynomial.polyfit(ts[before] - t0, xs[before], 1)
    return float(np.linalg.norm(xs[after] - fit[0] - np.outer(ts[after] - t0, fit[1]), axis=1).max())


BASELINES = CONTROLLER_NAMES[2:]


@pytest.mark.parametrize("old, new", [("vdc", b) for b in BASELINES] + [(b, "vdc") for b in BASELINES])
@pytest.mark.parametrize("case", ["held", "dragged"])
def test_every_law_takes_over_from_vdc_and_back_with_the_tool_on_its_path(old, new, case):
    # The baselines render the admittance differently (app.controllers: some
    # not M_d, not f_e), so no twin is the reference here: the tool's own
    # path before the switch, continued as a straight line, is.
    if case == "held":
        sim = Simulation(SimulationConfig(controller=old, admittance=section53_admittance(),
                                          rendering=DASHBOARD_RENDERING))
        push, settle = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0]), 1.5
    else:
        sim = Simulation(SimulationConfig(controller=old, rendering=DASHBOARD_RENDERING))
        push, settle = np.array([0.0, 16.0, 0.0, 0.0, 0.0, 0.0]), 0.9
    sim.run(settle, push)
    path = []
    for _ in range(100):
        path.append((sim.step(push).t, sim.meas.tool_position.copy()))
    sim.set_controller(new)
    t0 = sim.controller_started_at
    for _ in range(110):
        meas = sim.step(push)
        assert np.isfinite(meas.q).all() and np.isfinite(sim.tau).all()
        path.append((meas.t, meas.tool_position.copy()))
    assert sim.controller_name == new
    ts = np.array([t for t, _ in path])
    xs = np.array([x for _, x in path])
    assert _off_line(ts, xs, t0) < SWITCH_MOTION
