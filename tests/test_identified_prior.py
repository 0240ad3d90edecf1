"""The identified recipe's prior weight (``studies.identified_prior``): the rule that
picks sigma_tau, the data's correlation it reads, and the shipped models it made."""

import numpy as np
import pytest

from app.identification.fit import autocorrelation_time, misfit_per_independent_sample
from controller.errors import InvalidParameter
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
    # At home. A prior weight too small lets the distal inertia leave the URDF's by
    # several times (the estimation page's identified_prior table); 15 % is far beyond
    # what the shipped weight leaves and far below what a too small one does.
    diagonal = np.array(model_check(robot)["mass_matrix_diagonal_identified_over_nominal"])
    assert np.all(np.abs(diagonal - 1.0) < 0.15), diagonal


@pytest.mark.parametrize("robot", ["gen3", "fr3", "ur5"])
def test_the_identified_recipe_does_not_sit_at_peak_torque_in_the_six_axis_protocol(robot):
    # Too small a prior weight saturated a motor within the first half second on every arm
    # (vdc-lab study identified_saturation; its figures on the FR3's docs page).
    _, *case = CASES["identified"]
    run = run_case(robot, *case, seconds=0.5)
    assert run["saturated_tick_fraction"] == 0.0, run
    assert run["max_force_error_N"] < 10.0, run


def test_the_one_standard_error_rule_takes_the_most_prior_candidate_on_a_flat_curve():
    from app.identification.prior_weight import one_standard_error_choice

    sigmas = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0]
    # Flat within 0.5 %, the least at the smallest sigma_tau (the argmin's edge), a
    # standard error of 2 %: no candidate is resolved better than another.
    flat = dict(zip(sigmas, [0.1295, 0.1296, 0.1297, 0.1298, 0.1299, 0.1301]))
    assert one_standard_error_choice(flat, {s: 0.0026 for s in sigmas}) == 8.0
    # The same curve with a standard error far below its spread: the threshold
    # (least + SE) admits only the least and its neighbour.
    assert one_standard_error_choice(flat, {s: 0.00012 for s in sigmas}) == 0.5


def test_the_one_standard_error_rule_keeps_a_minimum_well_beyond_its_standard_error():
    from app.identification.prior_weight import one_standard_error_choice

    sigmas = ["0.25", "0.5", "1", "2", "4", "8"]
    curve = dict(zip(sigmas, [0.20, 0.16, 0.12, 0.15, 0.19, 0.24]))
    assert one_standard_error_choice(curve, {s: 0.01 for s in sigmas}) == "1"
    with pytest.raises(InvalidParameter, match="same non-empty candidates"):
        one_standard_error_choice(curve, {"1": 0.01})


def test_the_validation_standard_error_counts_the_residuals_correlation_in_time():
    from app.identification.prior_weight import rms_standard_error

    from scipy.signal import lfilter

    # Replicates of a correlated residual (AR(1), phi 0.9, 3 joints): the standard error
    # each one estimates from itself matches the spread of the RMS over the replicates;
    # counting the samples as independent would make it 3 times too small (the squared
    # residual stays correlated over (1 + phi^2) / (1 - phi^2) = 9.5 samples).
    rng = np.random.default_rng(1)
    phi, n, reps = 0.9, 4000, 150
    rms, errors, naive = [], [], []
    for _ in range(reps):
        ar = lfilter([1.0], [1.0, -phi], rng.standard_normal((n, 3)), axis=0)
        value, error = rms_standard_error(ar)
        rms.append(value)
        errors.append(error)
        e = np.mean(ar ** 2, axis=1)
        naive.append(np.std(e, ddof=1) / np.sqrt(n) / (2.0 * value))
    spread = np.std(rms, ddof=1)
    assert np.median(errors) == pytest.approx(spread, rel=0.3)
    assert np.median(naive) < 0.5 * spread
    with pytest.raises(InvalidParameter, match="shape"):
        rms_standard_error(np.zeros(10))


@pytest.mark.parametrize("robot", ["gen3", "fr3", "ur5", "ideal"])
def test_each_shipped_identified_model_is_fitted_with_the_weight_of_the_one_standard_error_rule(
        robot):
    import json

    from app.identification.prior_weight import FACTORS, one_standard_error_choice
    from app.observer_model import IDEAL_MODEL_PATH, observer_model_path

    path = IDEAL_MODEL_PATH if robot == "ideal" else observer_model_path(robot)
    fit = json.loads(path.read_text())["fit"]
    selection = fit["friction_structure_selection"]
    scores = selection["prior_weight_validation_rms_Nm"]
    errors = selection["prior_weight_validation_standard_error_Nm"]
    misfit = selection["misfit_per_independent_sample_Nm"]
    assert sorted(float(s) for s in scores) == pytest.approx([f * misfit for f in FACTORS],
                                                             rel=1e-3)
    assert all(0.0 < errors[s] < scores[s] for s in scores)
    chosen = one_standard_error_choice(scores, errors)
    assert fit["torque_noise_std_Nm"] == pytest.approx(float(chosen), rel=1e-3)


def test_the_sweep_refuses_the_misfit_row_without_the_rule_that_measures_the_misfit_before_it():
    from studies.identified_prior import MISFIT, RULE, sweep_arm

    with pytest.raises(InvalidParameter, match="before it"):
        sweep_arm("gen3", sigmas=(MISFIT, 0.1))
    with pytest.raises(InvalidParameter, match="before it"):
        sweep_arm("gen3", sigmas=(MISFIT, RULE))
