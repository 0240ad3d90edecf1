"""``studies.loop_checkpoint``: a copied loop runs on exactly as the original does."""

from __future__ import annotations

import numpy as np

from app.runtime import ControlLoop
from studies.loop_checkpoint import clone


def _drag_and_run(loop: ControlLoop) -> tuple[np.ndarray, ...]:
    loop.set_drag_target(loop.snapshot().tool_position + np.array([0.05, 0.0, 0.0]))
    loop.run_ticks(400)
    s = loop.snapshot()
    return s.q.copy(), np.asarray(s.kf_hat).copy(), s.tool_position.copy(), loop.sim.tau.copy()


def test_a_copied_loop_runs_on_like_the_original_and_apart_from_it():
    loop = ControlLoop()
    loop.run_ticks(100)
    copied = clone(loop)
    after_copy = _drag_and_run(copied)
    after_original = _drag_and_run(loop)
    # The same ticks from the same state give the same state (one process, one machine):
    # the views into MuJoCo's memory and into the kernels' blocks were made again.
    for a, b in zip(after_copy, after_original):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(after_original[2] - loop.sim.x_home) > 0.005  # the drag moved it
    # Apart: running the original on did not move the copy.
    np.testing.assert_allclose(copied.snapshot().q, after_copy[0])
    assert copied.sim.plant.data is not loop.sim.plant.data
