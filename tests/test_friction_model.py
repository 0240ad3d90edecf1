"""The observer's load-dependent friction class: its fit, its use, and what it may not read."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from controller.errors import VdcError
from controller.identification import identify_friction
from controller.observer import JointFriction


def test_the_load_dependent_friction_grows_with_the_transmitted_torque():
    fr = JointFriction(np.full(7, 2.0), np.full(7, 1.0), 0.01, load=np.full(7, 0.02))
    dq = np.full(7, 0.5)
    np.testing.assert_allclose(fr.torque(dq, np.zeros(7)), 2.0 * 0.5 + np.tanh(50.0))
    np.testing.assert_allclose(fr.torque(dq, np.full(7, -30.0)), 1.0 + 1.6 * np.tanh(50.0))
    assert fr.model == "load" and JointFriction(np.ones(7), np.ones(7)).model == "eq8"
    assert JointFriction.from_dict(fr.to_dict()).load.tolist() == fr.load.tolist()
    with pytest.raises(VdcError, match="tau_t"):
        fr.torque(dq)
    with pytest.raises(VdcError, match=">= 0"):
        JointFriction(np.ones(7), np.ones(7), load=-np.ones(7))


def test_the_friction_fit_recovers_a_load_dependent_law_from_its_samples():
    rng = np.random.default_rng(0)
    n = 4000
    dq = 0.5 * np.sin(np.linspace(0, 40, n))[:, None] * rng.uniform(0.5, 1.0, 7)
    # The measured torque tau_t carries the load; the rigid-body model explains
    # all of it but the friction (and the sensor noise).
    tau = 30.0 * np.cos(np.linspace(0, 23, n))[:, None] * rng.uniform(0.2, 1.0, 7)
    truth = JointFriction(rng.uniform(1, 3, 7), rng.uniform(0.5, 1.2, 7), 0.01,
                          load=rng.uniform(0.005, 0.03, 7))
    tau_model = tau - truth.torque(dq, tau) + 0.05 * rng.standard_normal((n, 7))
    fit = identify_friction(np.zeros((n, 7)), dq, tau, tau_model, smoothing_velocity=0.01,
                            load_dependent=True)
    np.testing.assert_allclose(fit.viscous, truth.viscous, rtol=0.02)
    np.testing.assert_allclose(fit.coulomb, truth.coulomb, rtol=0.05)
    np.testing.assert_allclose(fit.load, truth.load, rtol=0.1)


def _law_inside_the_class():
    """Ideal sensors, the nominal inertia, link friction ``f_v dq + (f_c + mu
    |tau_t|) sgn(dq)`` with nothing else: the class of ``JointFriction``."""
    from app.plant import LEGACY_PLANT, PlantParameters

    p = PlantParameters.from_dict(LEGACY_PLANT)
    return p.replace(friction=p.friction.replace(link_load_friction=0.02),
                     model_error=p.model_error.replace(enabled=False))


@pytest.fixture(scope="module")
def inside():
    from app.identification import run_identification
    from app.plant import Gen3Plant

    params = _law_inside_the_class()
    return run_identification(duration_s=14.0, seed=3, plant_parameters=params), Gen3Plant(
        params).true_friction  # read here only to grade the fit


#: Stated tolerances inside the class, per recipe: f_v, f_c, and mu on joints 2
#: and 4, whose torque swings enough (gravity 10-40 N m) to tell mu from f_c (on
#: the others |tau_t| stays within a few N m and mu |tau_t| below 0.1 N m, and
#: the selection keeps eq. 8 there). The friction-only fit on the nominal model
#: ("nominal_inertia") sees the inertial torques' errors and gets looser bounds.
INSIDE_TOLERANCE = {"friction": (0.1, 0.05, 0.3), "friction_nominal_inertia": (0.2, 0.1, 0.5)}


def test_identification_recovers_a_plant_friction_inside_its_class(inside):
    result, truth = inside
    doc = result.document
    assert doc["fit"]["load_joints"] == [2, 4]
    for key, (viscous, coulomb, load) in INSIDE_TOLERANCE.items():
        fr = JointFriction.from_dict(doc[key])
        np.testing.assert_allclose(fr.viscous, truth.viscous[0], rtol=viscous)
        np.testing.assert_allclose(fr.coulomb, truth.coulomb[0], rtol=coulomb)
        np.testing.assert_allclose(fr.load[[1, 3]], truth.load[0, [1, 3]], rtol=load)
    held = doc["held_out_validation"]["residual_rms_Nm"]
    # On the (5 s) excitation no fit saw, eq. 8 leaves the load term unexplained
    # on the nominal inertia (measured: 0.0247 against 0.0175 N m on joint 2).
    assert held["load"]["nominal_inertia"][1] < held["eq8"]["nominal_inertia"][1]
    # The identified recipe's joint fit is weighed against the nominal prior by the
    # sigma_tau the one-standard-error rule picks by cross-validation on the excitation
    # (app.identification.prior_weight), above the measured misfit (this plant has the
    # nominal inertia, so the prior is right). At the misfit itself the inertial parameters
    # took up part of the load term and eq. 8 came within a few per cent of the load class;
    # with the prior's weight the load class wins on data no fit saw.
    selection = doc["fit"]["friction_structure_selection"]
    assert doc["fit"]["torque_noise_std_Nm"] > selection["misfit_per_independent_sample_Nm"]
    assert held["load"]["identified"][1] < held["eq8"]["identified"][1]


@pytest.fixture(scope="module")
def outside():
    """The identification on the realistic default plant (seed 4, 12 s), run once for
    the two tests that read it, and that robot's friction (read only to grade)."""
    from app.identification import run_identification
    from app.plant import Gen3Plant, load_default_plant_parameters

    params = load_default_plant_parameters()
    return run_identification(duration_s=12.0, seed=4, plant_parameters=params), Gen3Plant(
        params).true_friction


def test_identification_on_the_realistic_plant_faces_friction_its_model_lacks(outside):
    result, truth = outside
    doc = result.document
    assert doc["provenance"]["plant"]["simulation"]["ideal_sensors"] is False
    # Every class and recipe: the load term (about 1 % of |tau_t|, link side)
    # and the ripple (about 20 % of f_c over a turn) show as a Coulomb level
    # near the robot's mean one, never below 0.8 of its f_c nor above f_c +
    # 2 % of a 40 N m load; the fit residual stays above the noise.
    for key in ("friction", "friction_nominal_inertia", "friction_eq8",
                "friction_nominal_inertia_eq8"):
        coulomb = np.array(doc[key]["coulomb"])
        assert np.all(coulomb > 0.8 * truth.coulomb[0]), key
        assert np.all(coulomb < truth.coulomb[0] + 0.8), key
    # Joints 2, 4 and 6 carry the load, so what the class lacks leaves a
    # residual several times the ideal plant's fit (its shipped model).
    from app.observer_model import IDEAL_MODEL_PATH

    ideal = json.loads(IDEAL_MODEL_PATH.read_text())["fit"]["residual_rms_identified"]
    assert max(doc["fit"]["residual_rms_identified"]) > 3.0 * max(ideal)


def test_identification_reports_its_residual_on_a_plant_outside_its_class(inside, outside):
    held_in = inside[0].document["held_out_validation"]["residual_rms_Nm"]["load"]
    held_out = outside[0].document["held_out_validation"]["residual_rms_Nm"]
    for recipe in ("nominal_inertia", "identified"):
        load, eq8 = np.array(held_out["load"][recipe]), np.array(held_out["eq8"][recipe])
        assert np.all(np.isfinite(load)) and load.shape == (7,)
        # The ripple, the Stribeck drive and the sensors the class lacks leave
        # a residual well above the one inside the class...
        assert load.max() > 2.0 * max(held_in[recipe])
        # ...and the load class, kept per joint only where it validates, is never
        # worse than eq. 8 on data no fit saw (on this robot it kept none).
        assert np.all(load <= 1.01 * eq8)


def test_nothing_in_the_observer_or_the_identification_imports_the_plant():
    code = (
        "import sys\n"
        "import controller.observer, controller.joint_friction, controller.identification\n"
        "import app.observer_model, app.identification, app.identification.fit\n"
        "bad = sorted(m for m in sys.modules if m == 'app.plant' or m.startswith('app.plant.'))\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.fixture(scope="module", params=[0, 1, 2, 3, 4])
def held_out(request):
    """One Monte Carlo robot (``model_error.seed``), identified on its own: the
    RMS error per axis of the observer with each model of
    ``studies.friction_baseline.MODELS`` on the same six-axis interaction no
    identification saw (one loop closed on the truth, so all see the same motion)."""
    from studies.friction_baseline import QUICK_IDENTIFY_S, QUICK_S, robot

    # The scale of the study's ``quick`` (``vdc-lab study friction_baseline --only quick``).
    out = robot(request.param, identify_s=QUICK_IDENTIFY_S, duration=QUICK_S)
    print(f"robot {request.param}: {out}")
    return out


#: How far below eq. 8 with the description's friction the identified model's mean error
#: must be (the measured ratios at this scale are on the estimation page).
BEATS_BY = 0.8


@pytest.mark.slow
def test_the_identified_model_beats_the_eq8_model_it_replaces_on_a_held_out_interaction(
        held_out):
    """Every robot: the observer with the model ``vdc-lab identify`` ships (the
    default recipe and friction class) against eq. 8 with the robot description's
    link friction on the nominal URDF, the observer's model without identification:
    the error's mean over the six axes (not each axis: at this scale one or two
    moment or force axes of some robots are not lower; docs: estimation, "The
    observer's friction class")."""
    errors = held_out["errors_pct"]
    assert errors["shipped"]["mean"] < BEATS_BY * errors["eq8_nominal"]["mean"]


@pytest.mark.slow
def test_the_shipped_model_beats_the_identified_eq8_model_the_observer_had_before(held_out):
    """Every robot: the model ``vdc-lab identify`` ships (the default recipe and friction
    class) against eq. 8 as the same identification fitted it for the observer before
    the load class (``studies.friction_baseline.BEFORE_RECIPE``): the mean error over the
    six axes on the same held-out interaction."""
    errors = held_out["errors_pct"]
    assert errors["shipped"]["mean"] < errors["eq8_before"]["mean"]


@pytest.mark.slow
@pytest.mark.xfail(reason="measured not to hold: on the identified recipe eq. 8 of the same "
                          "identification is lower on every robot at this scale, by 1.0-6.4 % of "
                          "itself (docs: estimation, \"The observer's friction class\")",
                   strict=False)
def test_the_identified_load_class_beats_the_identified_eq8_class_on_a_held_out_interaction(
        held_out):
    """Every robot: the default friction class against the eq. 8 class of the same
    identification and recipe, on the same interaction."""
    errors = held_out["errors_pct"]
    assert errors["shipped"]["mean"] < errors["eq8_identified"]["mean"]
