"""``benchmarks.solver_options``: the candidates it compares and how it judges "the same readings"."""

import mujoco
import numpy as np
import pytest

from app.plant import Gen3Plant
from benchmarks.solver_options import CANDIDATES, FIELDS, deviation, format_report


def test_each_candidate_changes_the_option_it_names_and_shipped_changes_nothing():
    shipped = Gen3Plant().model.opt
    changed = {}
    for name, change in CANDIDATES.items():
        model = Gen3Plant().model
        change(model)
        o = model.opt
        changed[name] = (o.integrator, o.solver, o.jacobian, o.tolerance, o.ls_iterations,
                         o.disableflags) != (shipped.integrator, shipped.solver, shipped.jacobian,
                                             shipped.tolerance, shipped.ls_iterations,
                                             shipped.disableflags)
    assert changed.pop("shipped") is False and all(changed.values()), changed
    model = Gen3Plant().model
    CANDIDATES["no warm start"](model)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_WARMSTART


def test_readings_count_as_the_same_to_rounding_error_and_no_further():
    rng = np.random.default_rng(0)
    reference = {name: rng.normal(0.0, 10.0, (50, 6)) for name in FIELDS}
    same = deviation({k: v * (1 + 1e-14) for k, v in reference.items()}, reference)
    assert same["within_rounding"] and max(same["max_abs"].values()) < 1e-12
    moved = {k: v.copy() for k, v in reference.items()}
    moved["tau_t"][10, 2] += 1e-6  # a micro-newton-metre change of one reading
    other = deviation(moved, reference)
    assert not other["within_rounding"] and other["max_abs"]["tau_t"] == pytest.approx(1e-6, rel=1e-6)


def test_the_report_has_a_row_per_candidate():
    entry = {"whole_tick_us": 200.0, "plant_step_us": 130.0, "solver_iterations": 1.0,
             "within_rounding": True, "max_abs": dict.fromkeys(FIELDS, 0.0)}
    text = format_report({"ticks": 10, "rounds": 1, "load_average": [1.0, 1.0, 1.0],
                          "candidates": dict.fromkeys(CANDIDATES, entry)})
    assert all(name in text for name in CANDIDATES) and "load average 1.00" in text
