"""The stability watch in the closed loop: the envelope's unstable points, the presets, a drag.

The unstable points are nodes the committed envelope (``assets/envelope.json``)
refuses, run as the sweep runs them (its scripted approach, contact, push
and release, the rendering's limits off: ``app.sweep.watched_run``), one per
verdict and environment; the fault monitor rides along with the thresholds
the dashboard's loop uses. ``vdc-lab study watch`` runs every refused node
and seed (``docs/dashboard.md``, "Stability watch").
"""

from __future__ import annotations

import numpy as np
import pytest

from app.dashboard.presets import load_presets
from app.envelope_assets import measured_envelope
from app.runtime import ControlLoop, LoopConfig
from app.simulation import Simulation, SimulationConfig, section53_admittance
from app.sweep.scenario import SWEEP_GAINS_LIMITS, RunSpec
from app.sweep.watched_run import watched_run
from controller.envelope_retreat import nearest_admissible, retreat_description
from controller.gains import VdcGains
from controller.oscillation import LIMIT_CYCLE_VELOCITY, OscillationWatch, OscillationWatchParameters
from studies.watch_study import unstable_nodes

#: The stated bound for a run that saturates or diverges: the watch fires within
#: this long of the run's start [s] (the sweep's run is 3.1 s; contact begins
#: during the approach, 0.2-0.7 s).
FIRES_WITHIN_S = 3.0
#: The stated bound for an oscillation: the watch fires at most this long after
#: the oscillation that lasts began (``WatchedRun.cycle_from``: the tool's band RMS
#: over the watch's own window above the classifier's threshold for good) [s]: its
#: sustain plus three of its RMS average's time constants (95 % of a step).
_WATCH = OscillationWatchParameters()
LATENCY_S = _WATCH.sustain_s + 3.0 * _WATCH.window_s
#: How long each run goes on in free rest past the sweep's run [s]: a cycle
#: that starts late in the run (its last second) needs the watch's sustain to fill.
EXTRA_REST_S = 1.0


def one_node_per_verdict_and_environment():
    seen, picks = set(), []
    for D, lb, la, k, verdict in unstable_nodes():
        if (verdict, k) not in seen:
            seen.add((verdict, k))
            picks.append(pytest.param(D, lb, la, k, id=f"{verdict}-{k:g}N/m-D{D:g}-Lb{lb:g}-La{la:g}"))
    return picks


@pytest.mark.parametrize("D_d, Lambda_b, Lambda_a, stiffness", one_node_per_verdict_and_environment())
def test_the_watch_fires_on_an_unstable_envelope_point_in_time_and_before_any_fault(
        D_d, Lambda_b, Lambda_a, stiffness):
    # The envelope keeps the worst verdict over the sweep's seeds: take the seed whose
    # own run the sweep's classifier calls unstable.
    run = watched_run(RunSpec("z", D_d, Lambda_b, Lambda_a, stiffness, seed=0), extra_rest=EXTRA_REST_S)
    if run.verdict == "stable":
        run = watched_run(RunSpec("z", D_d, Lambda_b, Lambda_a, stiffness, seed=1),
                          extra_rest=EXTRA_REST_S)
    assert run.verdict != "stable", run
    assert run.fault_at is None or (run.fired_at is not None and run.fired_at < run.fault_at), run
    if run.verdict in ("saturated", "diverged"):
        assert run.fired_at is not None and run.fired_at <= FIRES_WITHIN_S, run
    if run.cycle_from is not None:  # an oscillation that lasts: caught soon after it starts
        assert run.fired_at is not None and run.fired_at <= run.cycle_from + LATENCY_S, run
    # Otherwise what the classifier saw in its window has ended within the extra rest
    # (measured on the surface node: the release's ring as contact breaks, below the
    # threshold from 0.2 s after the run for 3 s), and no fault came of it.


def test_the_sample_covers_every_kind_of_failure_the_envelope_records():
    kinds = {v for *_, v in unstable_nodes()}
    assert kinds == {"limit_cycle", "saturated", "diverged"}
    assert len(one_node_per_verdict_and_environment()) >= 5


@pytest.mark.parametrize("preset", load_presets(), ids=lambda p: p.name)
def test_the_watch_stays_silent_on_a_preset_pressed_into_the_design_surface(preset):
    envelope = measured_envelope()
    p = preset.params
    run = watched_run(RunSpec("z", float(p.D_d[2]), float(p.Lambda_b[2]), float(p.Lambda_a[2]),
                              envelope.design_stiffness, seed=0))
    assert run.verdict == "stable" and run.fired_at is None, run


def scripted_drag(loop, seconds=3.0, radius=0.08, hz=0.4):
    """A hand moving the gizmo around a circle at the tool, then letting go; ticks run headless."""
    home = loop.snapshot().tool_position.copy()
    for k in range(int(seconds * 100)):
        t = k * 0.01
        ramp = min(1.0, t / 0.5)
        offset = radius * ramp * np.array([np.cos(2 * np.pi * hz * t) - 1.0,
                                           np.sin(2 * np.pi * hz * t), 0.3 * np.sin(np.pi * hz * t)])
        loop.set_drag_target(home + offset)
        loop.run_ticks(10)
    loop.set_drag_target(None)
    loop.run_ticks(1000)


@pytest.mark.parametrize("preset", load_presets(), ids=lambda p: p.name)
def test_an_ordinary_drag_on_each_preset_never_fires_the_watch(preset):
    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(admittance=preset.params)))
    scripted_drag(loop)
    snap = loop.snapshot()
    assert snap.fault is None
    assert snap.stability.firings == 0, snap.stability.last
    assert np.isfinite(snap.stability.rms)


def unstable_config():
    """A simulation built as the sweep builds one (no envelope limits), z on a node the
    envelope calls diverged in free space: D_d 200 N s/m, M_d/D_d 0.4 s, K_d 0; and that
    admittance."""
    base = section53_admittance()
    M, D, K = (np.array(v, float) for v in (base.M_d, base.D_d, base.K_d))
    M[2], D[2], K[2] = 80.0, 200.0, 0.0
    unstable = base.replace(M_d=M, D_d=D, K_d=K)
    return SimulationConfig(admittance=unstable, gains=VdcGains(limits=SWEEP_GAINS_LIMITS),
                            rendering_limits=False), unstable


def unstable_loop():
    """The loop of ``unstable_config``, nudged."""
    config, unstable = unstable_config()
    loop = ControlLoop(LoopConfig(simulation=config))
    nudge(loop)
    return loop, unstable


def nudge(loop):
    """A short, gentle pull down on the tool (at rest nothing excites the loop)."""
    loop.set_drag_target(loop.snapshot().tool_position - np.array([0.0, 0.0, 0.02]))
    loop.run_ticks(100)
    loop.set_drag_target(None)


def test_on_a_sustained_oscillation_the_loop_moves_to_the_nearest_admissible_node_and_says_so():
    loop, unstable = unstable_loop()
    envelope = measured_envelope()
    assert not envelope.verdict(unstable).accepted
    loop.run_ticks(1500)
    snap = loop.snapshot()
    event = snap.stability.last
    assert event is not None and event.action == "moved", event
    assert "outside the measured envelope" in event.message and "z M/D/K 80/200/0 ->" in event.message
    assert envelope.verdict(snap.admittance).accepted  # now on an admissible node
    assert snap.fault is None and event.message in snap.warnings
    assert "z M/D/K 80/200/0 -> 20/200/0" in event.message  # one grid step inside
    rms = []
    for _ in range(30):  # the retreat holds: no second firing
        loop.run_ticks(100)
        rms.append(loop.snapshot().stability.rms)
    assert loop.snapshot().stability.firings == 1
    # It rang down: over the last 2 s, sampled every 0.1 s, the 50 ms band RMS never
    # comes back to the threshold and mostly stays below half of it (what is left
    # comes in bursts of a few mm/s: docs/dashboard.md, "Stability watch").
    late = np.array(rms[10:])
    assert late.max() < LIMIT_CYCLE_VELOCITY and np.median(late) < 0.5 * LIMIT_CYCLE_VELOCITY, late


def test_the_nearest_node_on_the_envelopes_border_keeps_an_oscillation_under_way():
    """Why the move goes one grid step inside: 40/200/0, the nearest node stable
    up to the design surface (its neighbour 80/200/0 is the unstable point), does
    not stop the oscillation the unstable point started."""
    envelope = measured_envelope()
    config, unstable = unstable_config()
    sim = Simulation(config)
    watch = OscillationWatch()  # rides along, never acts

    def run(ticks, pull=0.0):
        for _ in range(ticks):
            meas = sim.step(np.array([0.0, 0.0, -pull, 0.0, 0.0, 0.0]))
            watch.update(meas.tool_velocity[:3], meas.human_wrench[:3])

    run(100, pull=30.0)  # 0.1 s firmly down: after 10 N the band rings down instead
    run(900)
    assert watch.rms > 10 * LIMIT_CYCLE_VELOCITY  # under way
    border = nearest_admissible(envelope, unstable)
    assert retreat_description(unstable, border) == "z M/D/K 80/200/0 -> 40/200/0"
    sim.set_admittance(border)
    run(3000)
    assert watch.rms > 5 * LIMIT_CYCLE_VELOCITY


def test_if_the_oscillation_comes_back_right_after_a_move_the_loop_holds_and_says_why():
    loop, unstable = unstable_loop()
    while loop.snapshot().stability.last is None and loop.snapshot().t < 1.5:
        loop.run_ticks(10)
    assert loop.snapshot().stability.last.action == "moved"
    loop.set_admittance(unstable)  # the user puts the unstable value back at once
    nudge(loop)
    for _ in range(20):
        loop.run_ticks(100)
        if loop.snapshot().fault:
            break
    snap = loop.snapshot()
    assert snap.stability.last.action == "held"
    assert snap.fault is not None and "stability watch" in snap.fault
    assert "the retreat did not stop it" in snap.fault
