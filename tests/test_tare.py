"""Tare (app/tare.py): the F/T and torque sensors zeroed at rest; refused while the arm moves.

The known tool load is the default plant's: its seeded model error makes the
true gripper heavier or lighter than the nominal one the F/T sensor's static
compensation uses (``app.plant.sensor_models``), so at rest the reading is
the sensor's bias plus ``(m_true - m_nominal) g`` in the flange frame, both
computed here from the plant's own description, not from the tare.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.runtime import ControlLoop
from app.simulation import Simulation, SimulationConfig
from controller.errors import InvalidParameter, RefusedCommand
from controller.model import build_arm_model, nominal_arm_model
from controller.gen3 import rigid_gen3_urdf

GRAVITY = np.array([0.0, 0.0, -9.81])


def mean_force_at_rest(sim, seconds=0.5):
    """Mean and per-axis std of the raw F/T force, flange axes [N], over ``seconds`` at rest."""
    n = int(seconds * 1000)
    f = np.empty((n, 3))
    for k in range(n):
        f[k] = sim.step().ft_flange[:3]
    return f.mean(axis=0), f.std(axis=0)


def known_tool_load(sim) -> np.ndarray:
    """Bias + the gripper's uncompensated weight at the current pose, flange axes [N]."""
    true = build_arm_model(rigid_gen3_urdf(dict(sim.plant.perturbation), keep_geometry=False)).obj
    error = float(true.mass) - float(nominal_arm_model().obj.mass)
    return sim.plant.sensors.ft_bias[:3] + error * sim.meas.tool_rotation.T @ GRAVITY


@pytest.fixture(scope="module")
def sim():
    s = Simulation()
    s.run(0.5)
    return s


def test_after_zeroing_under_the_known_tool_load_the_ft_reading_at_rest_is_within_its_noise(sim):
    noise = sim.config.plant.ft_sensor.force_noise
    before, spread = mean_force_at_rest(sim)
    load = known_tool_load(sim)
    assert np.linalg.norm(load) > 2 * noise  # a load worth zeroing
    np.testing.assert_allclose(before, load, atol=0.03)  # the reading is that load
    message = sim.tare("ft", seconds=0.3)
    assert "F/T sensor zeroed" in message and sim.tared_at["ft"] == pytest.approx(sim.meas.t)
    after, spread_after = mean_force_at_rest(sim)
    assert np.all(np.abs(after) < 0.3 * noise), after  # zero, within the noise
    np.testing.assert_allclose(spread_after, spread, rtol=0.25)  # an offset: the noise stays
    np.testing.assert_allclose(sim.plant.sensors.ft_zero[:3], load, atol=0.03)


def test_zeroing_the_torque_sensors_takes_their_offset_against_the_models_gravity():
    # Truth-fed, so that wiping the offset (to have something to zero) leaves the
    # arm at rest: observer-fed, the wiped offset is a torque the observer reads
    # as a push, and the loop moves under it (the next test).
    sim = Simulation(SimulationConfig(force_source="truth"))
    sim.run(0.5)
    sim.torque_offset = np.zeros(7)
    sim.run(0.2)
    sim.tare("torque", seconds=0.2)
    tau = np.mean([sim.step().tau_t for _ in range(200)], axis=0)
    residual = tau - sim.torque_offset - sim.observer_gravity(sim.meas.q)
    noise = sim.config.plant.torque_sensors.noise
    assert np.abs(residual).max() < 3 * noise  # drift and the mean of the noise only
    assert np.abs(sim.torque_offset).max() > 2 * noise  # there was something to zero


def test_a_torque_zeroing_while_the_loop_still_settles_is_refused():
    # Observer-fed, the wiped offset (up to 0.32 N m) reads as a push: the loop
    # answers it, joint 1's torque climbs by 0.35 N m over the next 0.4 s while the
    # tool creeps at under 1 mm/s, and a tare taken in that climb kept 0.22 N m of it
    # (``python -m benchmarks.tare_settling``; docs/dashboard.md, "Tare").
    sim = Simulation()
    sim.run(0.5)
    sim.torque_offset = np.zeros(7)
    sim.run(0.2)
    with pytest.raises(RefusedCommand, match="still change"):
        sim.tare("torque", seconds=0.2)
    assert not sim.torque_offset.any()
    assert sim.tared_at["torque"] == pytest.approx(0.2)  # still the reset's


def test_tare_is_refused_while_the_arm_is_pushed_moves_or_follows_the_trajectory():
    sim = Simulation()
    sim.run(0.2)
    push = np.array([0.0, 0.0, -15.0, 0.0, 0.0, 0.0])
    sim.step(push)
    with pytest.raises(RefusedCommand, match="pushed"):
        sim.tare("ft")
    sim.run(0.3, push)
    sim.step()  # released, still moving
    with pytest.raises(RefusedCommand, match="moves"):
        sim.tare("torque")
    sim.run(3.0)
    sim.set_scenario("trajectory")
    with pytest.raises(RefusedCommand, match="trajectory"):
        sim.tare("ft")
    assert sim.tared_at["ft"] is None and not sim.plant.sensors.ft_zero.any()
    with pytest.raises(InvalidParameter, match="'ft', 'torque'"):
        sim.tare("gyro")


def test_the_loop_zeroes_between_ticks_shows_when_and_refuses_with_a_reason():
    from app.dashboard.status import status_markdown

    loop = ControlLoop()
    loop.run_ticks(300)
    assert "F/T sensor: not zeroed" in status_markdown(loop.snapshot(), paused=False)
    loop.tare("ft")
    assert loop.snapshot().taring == "ft"
    loop.run_ticks(150)
    snap = loop.snapshot()
    assert snap.taring is None and snap.tared_at[0] == pytest.approx(loop.sim.tared_at["ft"])
    assert f"F/T sensor zeroed at t = {snap.tared_at[0]:.2f} s" in status_markdown(snap, paused=False)
    loop.set_drag_target(snap.tool_position + np.array([0.05, 0.0, 0.0]))
    loop.run_ticks(50)
    with pytest.raises(RefusedCommand, match="pushed"):
        loop.tare("torque")
    loop.pause()
    with pytest.raises(RefusedCommand, match="paused"):
        loop.tare("ft")


def test_a_drag_that_starts_during_the_window_aborts_the_zeroing():
    loop = ControlLoop()
    loop.run_ticks(300)
    loop.tare("ft", seconds=0.2)
    loop.run_ticks(50)
    loop.set_drag_target(loop.snapshot().tool_position + np.array([0.0, 0.05, 0.0]))
    loop.run_ticks(100)
    snap = loop.snapshot()
    assert snap.taring is None and snap.tared_at[0] is None
    assert any("zeroing aborted" in w for w in snap.warnings)


def test_on_the_dashboards_default_loop_both_buttons_zero_at_rest():
    # The dashboard opens on the compensated rendering, observer-fed; without its
    # dead band the observer's error at rest moved the tool at 2.2 mm/s on average
    # (peaks of 15 mm/s) and nearly every zeroing was refused as moving
    # (``python -m benchmarks.rest_motion``; docs/dashboard.md, "Tare").
    from app.dashboard import Dashboard
    from app.dashboard.server import dashboard_loop_config

    loop = ControlLoop(dashboard_loop_config(realtime=False))
    assert loop.sim.rendering.name == "compensated" and loop.sim.force_source == "observer"
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    try:
        loop.run_ticks(1000)
        for index, kind in enumerate(("ft", "torque")):
            before = loop.snapshot().tared_at[index]
            assert dash.bench.tare(kind), dash.widgets.recent_error()  # the button's method
            loop.run_ticks(150)
            snap = loop.snapshot()
            assert snap.taring is None and snap.tared_at[index] is not None, snap.warnings
            assert snap.tared_at[index] != before, snap.warnings
            assert not any("aborted" in w for w in snap.warnings), snap.warnings
    finally:
        dash.stop()
