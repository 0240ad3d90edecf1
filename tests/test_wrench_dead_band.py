"""The dead band on an estimated wrench (controller/wrench_dead_band.py)."""

from __future__ import annotations

import numpy as np
import pytest

from controller.errors import InvalidParameter
from controller.wrench_dead_band import WrenchDeadBand, WrenchDeadBandParameters

PARAMS = WrenchDeadBandParameters(force=1.5, moment=0.5, cutoff_hz=2.0)


def test_noise_within_the_band_reads_zero():
    band = WrenchDeadBand(PARAMS)
    rng = np.random.default_rng(0)
    noise = rng.normal(0.0, [0.6, 0.2, 0.4, 0.15, 0.1, 0.1], size=(5000, 6))
    out = np.array([band.apply(w) for w in noise])
    assert np.linalg.norm(noise[:, :3], axis=1).max() > PARAMS.force  # spikes above it, filtered below
    assert not out.any()


def test_a_push_above_twice_the_threshold_passes_whole_and_the_moment_is_gated_apart():
    band = WrenchDeadBand(PARAMS)
    push = np.array([0.0, 0.0, -10.0, 0.1, 0.0, 0.0])
    out = [band.apply(push) for _ in range(500)]
    np.testing.assert_allclose(out[-1][:3], push[:3])  # the static force unchanged
    assert not out[-1][3:].any()  # 0.1 N m stays within the moment's band
    assert abs(out[0][2]) < 1.0  # the gate opens over the level's rise, not at once
    steps = np.abs(np.diff([o[2] for o in out]))
    assert steps.max() < 1.0  # continuously: no step of the pushed force


def test_reset_closes_the_gate():
    band = WrenchDeadBand(PARAMS)
    for _ in range(500):
        band.apply(np.array([5.0, 0, 0, 0, 0, 0]))
    band.reset()
    assert not band.apply(np.array([0.5, 0, 0, 0, 0, 0])).any()


@pytest.mark.parametrize("field, value", [("force", 0.0), ("moment", -1.0), ("cutoff_hz", 500.0),
                                          ("force", float("nan")), ("moment", "1")])
def test_bad_thresholds_are_refused_naming_the_quantity(field, value):
    values = dict(force=1.5, moment=0.5, cutoff_hz=2.0) | {field: value}
    with pytest.raises(InvalidParameter, match="dead band"):
        WrenchDeadBandParameters(**values)
