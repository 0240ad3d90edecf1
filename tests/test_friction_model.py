"""The observer's load-dependent friction class: its fit, its use, and what it may not read."""

from __future__ import annotations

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


def test_identification_reports_its_residual_on_a_plant_outside_its_class(inside):
    from app.identification import run_identification
    from app.plant import load_default_plant_parameters

    outside = run_identification(duration_s=12.0, seed=4,
                                 plant_parameters=load_default_plant_parameters())
    held_in = inside[0].document["held_out_validation"]["residual_rms_Nm"]["load"]
    held_out = outside.document["held_out_validation"]["residual_rms_Nm"]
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


def _held_out_interaction_errors(model_error_seed: int, duration: float = 6.0) -> dict:
    """RMS error (% of the peak, mean over the six axes) of the observer with
    each friction class of one robot's own identification, on the same
    six-axis multisine interaction while moving (the loop closed on the truth,
    so both observers see the same motion)."""
    from app.experiments import estimation6
    from app.identification import run_identification
    from app.observer_model import observer_model_from_document
    from app.plant import load_default_plant_parameters
    from app.simulation import Simulation, SimulationConfig
    from controller.observer import MomentumObserver

    base = load_default_plant_parameters()
    params = base.replace(model_error=base.model_error.replace(seed=model_error_seed))
    doc = run_identification(12.0, seed=0, plant_parameters=params).document
    models = {m: observer_model_from_document(doc, friction_model=m) for m in ("load", "eq8")}
    sim = Simulation(SimulationConfig(plant=params, admittance=estimation6.interaction_admittance(),
                                      force_source="truth", scenario="trajectory"),
                     observer_model=models["load"])
    eq8 = MomentumObserver(models["eq8"][0], sim.observer.params, models["eq8"][1])
    eq8.reset(sim.meas.q, sim.meas.dq)
    wrench = estimation6.Multisine.random(0, duration)
    n = int(round(duration / sim.plant.dt))
    err = {"load": np.zeros((n, 6)), "eq8": np.zeros((n, 6))}
    t0 = sim.meas.t
    for k in range(n):
        meas = sim.step(wrench.value(meas_t := sim.meas.t - t0))
        eq8.update(meas.q, meas.dq, meas.tau_t - sim.torque_offset)
        err["load"][k] = sim.f_est - meas.f_ext_true
        err["eq8"][k] = eq8.wrench(meas.q) - meas.f_ext_true
    assert meas_t > 0.9 * duration
    peaks = np.array(estimation6.PEAKS)
    return {m: float(np.mean(100 * np.sqrt(np.mean(e ** 2, axis=0)) / peaks))
            for m, e in err.items()}


@pytest.mark.slow
@pytest.mark.xfail(reason="measured not to hold: on the default plant the selection keeps mu on "
                          "few or no joints, and where it keeps one the six-axis error moves "
                          "within 5 % of eq. 8's either way (vdc-lab study friction; docs: "
                          "estimation). Both classes here are the nominal_inertia recipe's "
                          "friction, which the identified recipe's prior weight (sigma_tau) "
                          "does not enter: re-identified with the measured sigma_tau, every "
                          "arm's shipped nominal_inertia friction is identical",
                   strict=False)
@pytest.mark.parametrize("model_error_seed", [0, 1, 2, 3, 4])
def test_the_identified_load_model_beats_eq8_on_a_held_out_interaction(model_error_seed):
    """Every robot, each identified on its own: the observer with the load class
    against eq. 8 on a six-axis interaction no identification saw."""
    errors = _held_out_interaction_errors(model_error_seed)
    print(f"robot {model_error_seed}: {errors}")
    assert errors["load"] < errors["eq8"]
