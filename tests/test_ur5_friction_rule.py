"""The UR5's friction rule (``adaptation.rho_b`` in ``assets/robots/ur5.json``): in a
short contact fed by the F/T sensor the motor-side estimates stay at their prior and
the link-side ones inside their bounds, where with the Gen3's rates the motor-side
Coulomb estimates climb from the first contact on (the 60 s check is
``vdc-lab study contact_growth``)."""

import numpy as np
import pytest

from app.experiments.common import plant_parameters, run_protocol
from app.experiments.contact import OBSTACLE_DEPTH, AdaptationRecorder, contact_admittance
from app.experiments.contact_analysis import band_rms, contact_intervals
from app.simulation import Simulation, SimulationConfig
from controller.gains import AdaptationRates, AdmittanceLimits, VdcGains

#: Simulated time [s]: the approach and the first contact of the 60 s run.
SECONDS = 6.0
CHATTER_LIMIT_N = 0.5  # 20-80 Hz band RMS of the true contact force, as the Gen3's contact test
MIN_UPPER_MARGIN = 0.1  # the adapted estimates stay 10 % of their box from an upper bound
#: With the Gen3's rates joint 2's or 3's motor Coulomb estimate climbs past this in
#: SECONDS [N m] (measured: 0.31 and 0.27 N m; in the 60 s run they reach their 5 N m
#: bound, ``vdc-lab study contact_growth``).
CLIMB_N_M = 0.1


def _contact(rho_b):
    adm, _ = contact_admittance("ur5")
    plant = plant_parameters(0, None, "ur5")
    gains = VdcGains.for_robot("ur5").replace(limits=AdmittanceLimits(envelope=None),
                                              torque_limit=np.array(plant.joints.torque_limit))
    if rho_b is not None:
        gains = gains.replace(adaptation=gains.adaptation.replace(rho_b=rho_b))
    sim = Simulation(SimulationConfig(plant=plant, admittance=adm, force_source="sensor",
                                      scenario="trajectory", gains=gains, robot="ur5"))
    sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
    recorder = AdaptationRecorder(sim.controller)
    theta_b0 = np.array(sim.controller.joints.theta_b_hat)
    logs = run_protocol(sim, SECONDS, lambda t: None, "ur5_friction_rule", recorder.on_tick)
    intervals = contact_intervals(logs["contact"].astype(bool))
    return {
        "chatter": band_rms(logs["f_true"][:, 2], intervals, sim.plant.dt) if intervals else [],
        "families": recorder.summary()["families"],
        "within_bounds": sim.controller.parameters_within_bounds(),
        "theta_b0": theta_b0, "theta_b": np.array(sim.controller.joints.theta_b_hat),
    }


@pytest.fixture(scope="module")
def described():
    return _contact(None)


@pytest.fixture(scope="module")
def gen3_rates():
    return _contact(AdaptationRates().rho_b)


def test_in_a_sensor_fed_contact_the_ur5s_friction_estimates_stay_inside_their_bounds(described):
    assert len(described["chatter"]) >= 1 and max(described["chatter"]) < CHATTER_LIMIT_N
    assert described["within_bounds"]
    np.testing.assert_array_equal(described["theta_b"], described["theta_b0"])
    link = described["families"]["link_friction"]
    assert link["min_upper_margin_over_run"] > MIN_UPPER_MARGIN


def test_with_the_gen3s_rates_the_ur5s_motor_coulomb_estimates_climb_in_the_same_contact(gen3_rates):
    climb = gen3_rates["theta_b"][:, 2] - gen3_rates["theta_b0"][:, 2]
    print(f"\nmotor Coulomb climb in {SECONDS:g} s [N m]: {np.round(climb, 3)}")
    assert climb[1:3].max() > CLIMB_N_M
