"""Scripted pushes from the dashboard's "Scripted push" folder, against the real loop.

The push is started by ``PushPanel.start``, the method the "Start push"
button calls (it posts ``ControlLoop.start_push``); the loop is advanced with
``run_ticks`` (deterministic in simulated time).  The reference is the
analytic response of 1/(M s^2 + D s + K) computed by scipy's ``lsim``.

Tolerance of the 10 N z step on M/D/K = 20/300/1500, observer-fed: 6 % RMS
error over the peak desired response, between the right loop and the wrong
ones as measured on sensor-noise seeds 0-4 (``uv run python -m
benchmarks.push_tolerance``; seed 0 is this test's plant):

- the right loop: 4.44-4.89 % (4.89 on seed 0), most of it a steady offset
  (the tool settles 2.5-5.1 % beyond F/K, the observer overestimating the
  force at this pose; truth-fed the error is 2.9 %);
- a loop rendering M = 40 instead of 20: 7.41-9.50 % (7.41 on seed 0);
- the right loop's motion against K = 1200 or 1800: 13.4-13.9 % and 22.2-22.8 %.

6 % sits between the right loop's worst and the wrong mass's best: 1.1 points
above the one, 1.4 below the other. The mass shows in the first half second (there the right loop is
4.2-4.4 % off and the heavy one 9.6-10.0 %); the rest of the step is the
steady state F / K, which both reach, so a longer step separates them less
(a 4 s step: 4.5-4.9 % against 5.4-7.6 %).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from app.dashboard import Dashboard
from app.push import PushProfile, compare_push
from app.runtime.config import LoopConfig
from app.runtime.loop import ControlLoop
from app.simulation import SimulationConfig
from controller.admittance import AdmittanceParameters
from controller.errors import RefusedCommand
from tests.test_dashboard import enter

TOLERANCE_PERCENT = 6.0
STEP = dict(push_axis="fz", push_shape="step", push_amplitude=10.0, push_duration=2.0)


def admittance_z(m: float, d: float, k: float) -> AdmittanceParameters:
    """Table 1 in x and y, (m, d, k) in z."""
    return AdmittanceParameters(M_d=[25.0, 25.0, m], D_d=[250.0, 250.0, d], K_d=[0.0, 0.0, k])


def observer_loop(m=20.0, d=300.0, k=1500.0) -> ControlLoop:
    return ControlLoop(LoopConfig(simulation=SimulationConfig(admittance=admittance_z(m, d, k),
                                                              force_source="observer")))


def set_boxes(dash: Dashboard, values: dict) -> None:
    """Type into the folder's boxes, one after another (``tests.test_dashboard.enter``)."""
    for key, value in values.items():
        enter(dash, key, value)


@pytest.fixture(scope="module")
def stepped():
    loop = observer_loop()
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    loop.run_ticks(300)  # at rest after the torque zeroing
    set_boxes(dash, STEP)
    assert dash.push.start()
    loop.run_ticks(2000)
    dash.update_plots()
    yield dash, loop
    dash.stop()


def test_a_10_n_step_on_z_from_the_push_button_follows_the_analytic_response_within_6_percent(stepped):
    dash, loop = stepped
    c = dash.push.comparison
    assert c.trace.state == "done" and len(c.t) == 2000
    assert c.trace.mdk == (20.0, 300.0, 1500.0)
    np.testing.assert_array_equal(c.force, 10.0)  # the plant got the push, no drag
    # The reference: lsim of 1/(20 s^2 + 300 s + 1500), 10 N from rest, at the rows' times.
    from scipy import signal

    _, ref, _ = signal.lsim(signal.lti([1.0], [20.0, 300.0, 1500.0]), np.full(2001, 10.0),
                            np.arange(2001) * 1e-3)
    np.testing.assert_allclose(c.desired, ref[1:], rtol=1e-6, atol=1e-12)
    assert c.desired[-1] == pytest.approx(10.0 / 1500.0, rel=1e-3)  # settled at F / K
    assert c.error_percent < TOLERANCE_PERCENT, c.summary()
    assert f"{c.error_percent:.2f} %" in dash.push.result.content
    # The plot shows these curves.
    t, measured, desired = dash.push.motion_plot.data
    np.testing.assert_array_equal(t, c.t)
    np.testing.assert_array_equal(measured, c.measured)
    np.testing.assert_array_equal(desired, c.desired)


@pytest.mark.parametrize("k", [1200.0, 1800.0])
def test_the_same_measured_step_is_beyond_the_tolerance_of_a_wrong_stiffness(stepped, k):
    dash, _ = stepped
    wrong = dataclasses.replace(dash.push.comparison.trace, mdk=(20.0, 300.0, k))
    assert compare_push(wrong).error_percent > TOLERANCE_PERCENT


def test_a_loop_rendering_a_wrong_mass_fails_the_tolerance():
    loop = observer_loop(m=40.0)
    loop.run_ticks(300)
    loop.start_push(PushProfile("fz", "step", 10.0, 2.0))
    loop.run_ticks(2000)
    trace = loop.push_trace()
    assert trace.mdk == (40.0, 300.0, 1500.0)
    assert compare_push(dataclasses.replace(trace, mdk=(20.0, 300.0, 1500.0))).error_percent \
        > TOLERANCE_PERCENT


def test_a_second_push_is_refused_while_one_runs_and_the_mouse_drag_still_adds_its_force(stepped):
    dash, loop = stepped
    set_boxes(dash, {"push_duration": 0.5})
    assert dash.push.start()
    loop.run_ticks(10)
    assert loop.push_trace().state == "running"
    with pytest.raises(RefusedCommand, match="a push is already running"):
        loop.start_push(PushProfile("fx", "step", 1.0, 1.0))
    assert not dash.push.start()  # the button says why
    assert "a push is already running" in dash.widgets.recent_error()
    tool = loop.snapshot().tool_position
    loop.set_drag_target(tool + [0.0, 0.02, 0.0])
    loop.run_ticks(100)
    human = loop.snapshot().f_human
    # The push, plus the drag spring's small z part (the tool moved since the target was set) ...
    assert human[2] == pytest.approx(10.0, abs=0.5)
    assert human[1] > 2.0  # ... and its pull toward +y
    trace = loop.push_trace()
    assert trace.force[-1] == pytest.approx(loop.sim.human[2])  # the trace holds what the plant got
    loop.set_drag_target(None)
    loop.run_ticks(400)
    assert loop.push_trace().state == "done"
    loop.run_ticks(300)


def test_a_reset_aborts_the_push_and_says_so(stepped):
    dash, loop = stepped
    assert dash.push.start()
    loop.run_ticks(50)
    loop.reset()
    trace = loop.push_trace()
    assert trace.state == "aborted" and trace.reason == "the simulation was reset"
    loop.run_ticks(10)
    assert not loop.snapshot().f_human.any()
    loop.run_ticks(300)


def test_a_multisine_push_shows_the_measured_frequency_response_against_the_desired(stepped):
    dash, loop = stepped
    set_boxes(dash, dict(push_shape="multisine", push_amplitude=10.0, push_duration=3.0,
                         push_f_min=1.0, push_f_max=6.0, push_periods=3))
    assert dash.push.start()
    loop.run_ticks(3000)
    dash.update_plots()
    c = dash.push.comparison
    assert c.frf is not None and c.trace.state == "done"
    np.testing.assert_allclose(c.frf.frequency, [1, 2, 3, 4, 5, 6])
    f, measured_db, desired_db = dash.push.frf_plot.data
    np.testing.assert_array_equal(f, c.frf.frequency)
    w = 2 * np.pi * f
    np.testing.assert_allclose(desired_db, -20 * np.log10(np.abs(1500 - 20 * w**2 + 300j * w)))
    # The measured one, independently: FFT of the last two periods' average, X / F at the lines.
    n = 1000
    force = c.force[n:].reshape(2, n).mean(axis=0)
    motion = c.measured[n:].reshape(2, n).mean(axis=0)
    h = np.fft.rfft(motion)[1:7] / np.fft.rfft(force)[1:7]
    np.testing.assert_allclose(measured_db, 20 * np.log10(np.abs(h)), atol=1e-6)
    assert "frequency response" in dash.push.result.content


def test_an_admittance_switched_during_a_push_is_noted_and_the_desired_response_stays_the_start_one(stepped):
    dash, loop = stepped
    set_boxes(dash, {"push_shape": "step", "push_duration": 0.3})
    assert dash.push.start()
    loop.run_ticks(100)
    assert not loop.push_trace().admittance_changed
    loop.set_admittance(admittance_z(20.0, 400.0, 1500.0))
    loop.run_ticks(200)
    trace = loop.push_trace()
    assert trace.state == "done" and trace.admittance_changed and trace.mdk == (20.0, 300.0, 1500.0)
    assert "the admittance changed during the push" in compare_push(trace).summary()
    loop.set_admittance(admittance_z(20.0, 300.0, 1500.0))
    loop.run_ticks(300)
