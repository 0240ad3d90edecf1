"""The controller on the flexible-joint MuJoCo plant (the closed-loop claims).

Section 5.3 admittance: Lambda_a = diag(15, 15, 6), Lambda_b = 0.2,
Lambda_c = diag(1e-3, 1e-3, 5e-3), i.e. D_d = (1000, 1000, 200) N s/m,
K_d = (15000, 15000, 1200) N/m, M_d = (200, 200, 40) kg.  The plant has its
model error on (masses +-5 %, centres of mass moved by up to 3 mm, friction
and rotor inertia unknown to the controller, the true k_f off the nominal by
up to 10 %), realistic sensing (the default plant) and f_e is its ground
truth.  The push statics are also checked on the ideal plant, where eq. (18)
must hold to the controller's own accuracy.

Wall time: the 60 s flexible run and the 20 s rigid run are shared by the
tracking, comparison and adaptation tests (about 300-400 us per simulated
tick for plant + controller on this machine).
"""


import numpy as np
import pytest

from app.plant import (
    Gen3Plant,
    PlantParameters,
    load_default_plant_parameters,
    load_ideal_plant_parameters,
)
from studies.statics_study import PUSH_N, SECTION53, constant_push
from app.trajectory import SineTrajectory
from controller.hierarchical import AdmittanceVdcController, VdcGains
from controller.model import nominal_arm_model
from controller.gen3 import GEN3_HOME

KF_START = 0.8  # kf_hat starts 20 % below the nominal (= the plant's) stiffness

#: The README's figures ("Free-space tracking ..."), each with the limit it is
#: held to; the comment gives the spread over sensor-noise seeds 0-2 (f_e is the
#: ground truth here, so the seed moves them by under 1e-6 mm).  Update
#: the README and this table together.
README_RMS_FLEXIBLE_MM = 0.47   # realistic sensing (ideal plant: 0.41)
README_RMS_RIGID_MM = 3.6       # the same without the flexible-joint terms (ideal: 6.1)
LIMIT_RMS_FLEXIBLE_MM = 0.52    # seed 0: 0.472 mm (10-20 s)
MIN_RIGID_OVER_FLEXIBLE = 6.0   # README: 7.6x (ideal plant: 19x)
README_KF_RATIO = {1: 0.98, 3: 0.93}  # kf_hat / k_f after 60 s, joints 2 and 4
KF_RATIO_TOLERANCE = 0.05
#: Push statics off f / K_d, the mean over 10-30 s (docs: robots 0-4 within 0.9 %).
PUSH_REL_TOLERANCE = {"ideal": 0.02, "default": 0.02}


def _start(flexible, gains=None, which="default"):
    # The default plant (assets/plant.json), the one the README's figures use.
    params = load_default_plant_parameters() if which == "default" else load_ideal_plant_parameters()
    plant = Gen3Plant(PlantParameters.from_dict({"model_error": {"enabled": True},
                                                "obstacle": {"enabled": False}}, base=params),
                      GEN3_HOME)
    meas = plant.reset()
    ctrl = AdmittanceVdcController(nominal_arm_model(), gains or VdcGains(), SECTION53,
                                   flexible=flexible)
    ctrl.reset(meas.q, meas.dq, meas.phi, meas.dphi)
    return plant, ctrl, meas, plant.gravity_torque()


def _track_sine(flexible, seconds):
    gains = VdcGains()
    priors = gains.priors
    gains = gains.replace(priors=priors.replace(kf_initial=KF_START * priors.kf_nominal))
    plant, ctrl, meas, tau = _start(flexible, gains)
    path = SineTrajectory(x0=tuple(meas.tool_position))
    n = int(round(seconds * 1000))
    err = np.zeros((n, 3))
    in_bounds = True
    for k in range(n):
        meas = plant.step(tau, None)
        x_d, v_d, a_d = path.sample(meas.t)
        tau = ctrl.update(meas.q, meas.dq, meas.phi, meas.dphi, meas.f_ext_true, x_d, v_d, a_d,
                          tau_t=meas.tau_t)
        err[k] = meas.tool_position - x_d
        if k % 100 == 0:
            in_bounds &= ctrl.parameters_within_bounds()
    return {"err": err, "in_bounds": in_bounds and ctrl.parameters_within_bounds(),
            "kf_hat": np.array(ctrl.kf_hat), "kf_true": np.array(plant.joint_stiffness),
            "kf_start": np.array(gains.priors.kf_initial), "gravity": np.abs(plant.gravity_torque())}


def _rms(err, t0, t1):
    e = err[int(t0 * 1000):int(t1 * 1000)]
    return float(np.sqrt(np.mean(np.sum(e * e, axis=1))))


@pytest.fixture(scope="module")
def flexible_run():
    return _track_sine(True, 60.0)


@pytest.fixture(scope="module")
def rigid_run():
    return _track_sine(False, 20.0)


def test_free_space_tracking_of_the_section_5_3_sine_is_below_1_mm(flexible_run):
    rms = _rms(flexible_run["err"], 10.0, 20.0)
    late = _rms(flexible_run["err"], 50.0, 60.0)
    print(f"\nflexible-joint VDC: RMS tool error 10-20 s = {rms * 1e3:.3f} mm, 50-60 s = {late * 1e3:.3f} mm"
          f" (README {README_RMS_FLEXIBLE_MM} mm)")
    assert rms * 1e3 < LIMIT_RMS_FLEXIBLE_MM
    assert late * 1e3 < LIMIT_RMS_FLEXIBLE_MM  # and it stays there


def test_rigid_joint_vdc_tracks_measurably_worse(flexible_run, rigid_run):
    flexible = _rms(flexible_run["err"], 10.0, 20.0)
    rigid = _rms(rigid_run["err"], 10.0, 20.0)
    print(f"\nRMS tool error 10-20 s: flexible {flexible * 1e3:.3f} mm, rigid {rigid * 1e3:.3f} mm"
          f" (README {README_RMS_FLEXIBLE_MM} / {README_RMS_RIGID_MM} mm)")
    assert rigid > MIN_RIGID_OVER_FLEXIBLE * flexible


def test_adapted_parameters_stay_in_bounds_and_kf_hat_moves_toward_the_true_stiffness(flexible_run):
    run = flexible_run
    assert run["in_bounds"]
    start_error = np.abs(run["kf_start"] - run["kf_true"])
    end_error = np.abs(run["kf_hat"] - run["kf_true"])
    print(f"\nkf_hat / kf after 60 s: {np.round(run['kf_hat'] / run['kf_true'], 3)}")
    # The stiffness is observable only on joints that carry torque (here the
    # gravity-loaded shoulder and elbow); there the error must at least halve.
    loaded = run["gravity"] > 5.0
    assert set(np.flatnonzero(loaded)) >= set(README_KF_RATIO)
    assert np.all(end_error[loaded] < 0.5 * start_error[loaded])
    assert end_error.sum() < start_error.sum()
    ratio = run["kf_hat"] / run["kf_true"]
    for joint, readme in README_KF_RATIO.items():
        assert abs(ratio[joint] - readme) < KF_RATIO_TOLERANCE, (joint, ratio[joint], readme)


@pytest.mark.parametrize("which", ["ideal", "default"])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_constant_push_settles_at_f_over_k_d(axis, which):
    # A 10 N push from 2 s to 30 s; the static friction of the joints leaves
    # the arm hunting around f / K_d (stick-slip, 1 s means up to 12 % off on
    # x over robots 0-4), so the statics are the mean over 10-30 s, four or more periods
    # (README, "Free-space tracking"; robots 0-4: `vdc-lab study statics`).
    load = load_default_plant_parameters if which == "default" else load_ideal_plant_parameters
    params = load()
    result = constant_push(PlantParameters.from_dict({"model_error": {"enabled": True},
                                                     "obstacle": {"enabled": False}}, base=params),
                           axis)
    print(f"\n{which} plant, axis {axis}: {result}")
    assert abs(result["statics_error"]) < PUSH_REL_TOLERANCE[which], result
    # Off the pushed axis, the mean displacement times that axis's K_d is the
    # force the admittance renders there: under 2 % of the push (measured:
    # up to 0.09 N, robots 0-4).
    assert result["off_axis_n"] < 0.02 * PUSH_N, result
