"""The null-space posture term (controller/posture.py): its gains, their blend, their refusals."""

from __future__ import annotations

import numpy as np
import pytest

from app.runtime import ControlLoop
from app.simulation import Simulation, ideal_config
from controller.errors import InvalidParameter
from controller.posture import PostureGains


def test_a_gain_change_is_blended_linearly_over_the_blend_time():
    gains = PostureGains(2.0, 0.0, blend_s=0.08, dt=1e-3)
    gains.set(6.0, 0.4)
    seen = []
    while gains.blending:
        gains.advance()
        seen.append((gains.stiffness, gains.damping))
    assert len(seen) == 80
    np.testing.assert_allclose(np.diff(np.array(seen), axis=0), [[0.05, 0.005]] * 79, rtol=1e-9)
    assert seen[-1] == (6.0, 0.4)


@pytest.mark.parametrize("kp, kv, what", [(-1.0, 0.0, "stiffness"), (11.0, 0.0, "stiffness"),
                                          (2.0, 1.5, "damping"), (float("nan"), 0.0, "stiffness")])
def test_out_of_range_gains_are_refused_naming_the_gain_and_nothing_changes(kp, kv, what):
    loop = ControlLoop()
    with pytest.raises(InvalidParameter, match=what):
        loop.set_posture_gains(kp, kv)
    assert loop.snapshot().posture == (2.0, 0.0)


def posture_pull(stiffness: float, damping: float = 0.0):
    """Reference posture 0.2 rad off on joint 3 (the elbow's self-motion); after 1 s,
    the remaining error on that joint [rad] and how far the tool moved [m]."""
    sim = Simulation(ideal_config())
    sim.controller.set_posture_gains(stiffness, damping)
    x0 = sim.meas.tool_position.copy()
    q_ref = sim.meas.q.copy()
    q_ref[2] += 0.2
    sim.controller.set_posture_reference(q_ref)
    moved = 0.0
    for _ in range(1000):
        meas = sim.step()
        moved = max(moved, float(np.linalg.norm(meas.tool_position - x0)))
    return abs(q_ref[2] - sim.meas.q[2]), moved


def test_a_stiffer_posture_pulls_the_elbow_faster_and_neither_moves_the_tool():
    soft, soft_moved = posture_pull(1.0)
    stiff, stiff_moved = posture_pull(6.0)
    assert stiff < 0.8 * soft  # only the null-space share of the offset is pulled back
    assert max(soft_moved, stiff_moved) < 0.005


def test_posture_damping_slows_the_pull():
    plain, _ = posture_pull(4.0, 0.0)
    damped, moved = posture_pull(4.0, 1.0)
    assert damped > 1.05 * plain and moved < 0.005
