"""The robustness study's plant variations (app/tools/robustness_study.py)."""

import numpy as np
import pytest

from app.plant import load_default_plant_parameters
from app.tools.robustness_study import _FRICTION_FIELDS, run_study, scaled_friction
from controller.errors import InvalidParameter


def test_scaling_the_friction_scales_every_joint_friction_term_and_nothing_else():
    plant = load_default_plant_parameters()
    half = scaled_friction(plant, 0.5)
    for name in _FRICTION_FIELDS:
        assert np.allclose(np.asarray(getattr(half, name)), 0.5 * np.asarray(getattr(plant, name)))
    assert np.allclose(half.joint_stiffness, plant.joint_stiffness)
    assert np.allclose(half.rotor_inertia, plant.rotor_inertia)
    none = scaled_friction(plant, 0.0)
    assert all(np.all(np.asarray(getattr(none, n)) == 0) for n in _FRICTION_FIELDS)


@pytest.mark.parametrize("factor", [-0.1, float("nan"), float("inf")])
def test_a_negative_or_non_finite_friction_factor_is_refused(factor):
    with pytest.raises(InvalidParameter, match="friction factor must be a finite number >= 0"):
        scaled_friction(load_default_plant_parameters(), factor)


def test_an_unknown_study_is_refused_with_the_valid_names_before_anything_runs(tmp_path):
    with pytest.raises(InvalidParameter, match="choose from .*friction_scale"):
        run_study(str(tmp_path / "out"), ("friction_scale", "weather"))
    assert not (tmp_path / "out").exists()
