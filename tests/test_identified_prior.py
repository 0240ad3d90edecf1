"""The identified recipe's prior weight (``studies.identified_prior``): the rule that
picks sigma_tau, the data's correlation it reads, and the shipped models it made."""

import numpy as np
import pytest

from app.identification.fit import autocorrelation_time, misfit_per_independent_sample
from studies.identified_prior import choose
from studies.identified_saturation import CASES, model_check, run_case


def test_the_autocorrelation_time_counts_the_samples_a_residual_stays_correlated_over():
    rng = np.random.default_rng(0)
    white = rng.standard_normal((20000, 1))
    phi = 0.9  # AR(1): 1 + 2 sum phi^k = (1 + phi) / (1 - phi) = 19 samples
    ar = np.zeros_like(white)
    for k in range(1, white.shape[0]):
        ar[k] = phi * ar[k - 1] + white[k]
    taus = autocorrelation_time(np.hstack([white, ar]))
    assert taus[0] == pytest.approx(1.0, abs=0.1)
    assert taus[1] == pytest.approx(19.0, rel=0.15)
    # The misfit per independent sample: white noise keeps its RMS, the correlated
    # residual gains the square root of its correlation time.
    assert misfit_per_independent_sample(white) == pytest.approx(1.0, rel=0.1)
    rms = np.sqrt(np.mean(ar ** 2))
    assert misfit_per_independent_sample(ar) == pytest.approx(rms * np.sqrt(19.0), rel=0.1)


def test_the_chosen_prior_weight_is_the_least_held_out_residual_among_those_that_do_not_saturate():
    rows = {"0.1": {"saturated_tick_fraction": 0.9, "held_out_rms_over_joints_Nm": 0.10},
            "1": {"saturated_tick_fraction": 0.0, "held_out_rms_over_joints_Nm": 0.13},
            "3": {"saturated_tick_fraction": 0.0, "held_out_rms_over_joints_Nm": 0.12}}
    assert choose(rows) == "3"
    rows["3"]["saturated_tick_fraction"] = 0.01
    assert choose(rows) == "1"
    rows["1"]["saturated_tick_fraction"] = 0.2
    assert choose(rows) is None


@pytest.mark.parametrize("robot", ["gen3", "fr3", "ur5"])
def test_each_shipped_identified_inertia_stays_near_the_urdf_on_the_joint_space_diagonal(robot):
    # At home. With a fixed sigma_tau of 0.1 N m the Gen3's joint 7 sat at 2.2 times the
    # URDF's, the FR3's joint 7 at 4.7 times, the UR5's joint 5 at 1.34 times; with the
    # measured sigma_tau the largest departures are 3 / 2 / 11 %.
    diagonal = np.array(model_check(robot)["mass_matrix_diagonal_identified_over_nominal"])
    assert np.all(np.abs(diagonal - 1.0) < 0.15), diagonal


@pytest.mark.parametrize("robot", ["gen3", "fr3", "ur5"])
def test_the_identified_recipe_does_not_sit_at_peak_torque_in_the_six_axis_protocol(robot):
    # With sigma_tau fixed at 0.1 N m a motor first reached its peak torque at 0.10 s (Gen3)
    # and 0.05 s (FR3); with the misfit per independent sample as sigma_tau the UR5's
    # joint 4 still reached it from 0.41 s (vdc-lab study identified_saturation).
    _, *case = CASES["identified"]
    run = run_case(robot, *case, seconds=0.5)
    assert run["saturated_tick_fraction"] == 0.0, run
    assert run["max_force_error_N"] < 10.0, run


@pytest.mark.parametrize("robot", ["gen3", "fr3", "ur5"])
def test_each_shipped_identified_model_is_fitted_with_the_weight_that_cross_validated_best(robot):
    import json

    from app.identification.prior_weight import FACTORS
    from app.observer_model import observer_model_path

    fit = json.loads(observer_model_path(robot).read_text())["fit"]
    selection = fit["friction_structure_selection"]
    scores = selection["prior_weight_validation_rms_Nm"]
    misfit = selection["misfit_per_independent_sample_Nm"]
    assert sorted(float(s) for s in scores) == pytest.approx([f * misfit for f in FACTORS],
                                                             rel=1e-3)
    best = min(scores, key=scores.get)
    assert fit["torque_noise_std_Nm"] == pytest.approx(float(best), rel=1e-3)
