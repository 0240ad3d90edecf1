"""``app.sweep.watched_run``'s extended run: the verdict is of the sweep's part only."""

import numpy as np
import pytest

from app.sweep.scenario import RunSignals, RunSpec, run_scenario
from app.sweep.watched_run import the_sweeps_part
from controller.errors import InvalidParameter

N, CUT = 4000, 3100


def _signals(**kw) -> RunSignals:
    return RunSignals(dt=1e-3, contact_force=np.arange(N, dtype=float),
                      tool_velocity=np.zeros((N, 3)), tau=np.zeros((N, 7)),
                      torque_limit=np.ones(7), windows={"free rest": (2700, 3100)},
                      has_surface=False, **kw)


def test_the_sweeps_part_is_cut_at_the_sweeps_duration():
    part = the_sweeps_part(_signals(), CUT * 1e-3)
    assert len(part.contact_force) == len(part.tool_velocity) == len(part.tau) == CUT
    assert part.contact_force[-1] == CUT - 1 and part.diverged is None


def test_a_divergence_in_the_extra_rest_did_not_happen_in_the_sweeps_run():
    late = the_sweeps_part(_signals(diverged="joint speed", diverged_at=3.5), CUT * 1e-3)
    assert late.diverged is None and late.diverged_at is None
    early = the_sweeps_part(_signals(diverged="joint speed", diverged_at=2.0), CUT * 1e-3)
    assert early.diverged == "joint speed" and early.diverged_at == 2.0


@pytest.mark.parametrize("extra", [-0.1, float("nan"), 1e3])
def test_an_extra_rest_out_of_range_is_refused_before_anything_runs(extra):
    with pytest.raises(InvalidParameter, match="extra_rest"):
        run_scenario(RunSpec("z", 100.0, 0.1, 6.0, 0.0, seed=0), extra_rest=extra)
