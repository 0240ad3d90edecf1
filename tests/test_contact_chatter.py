"""Long contact against the obstacle (section 5.3, admittance fed by the observer).

Three contacts (15 s) of the section 5.3 run.  Before the robust friction
adaptation (sigma-modification of theta_a) the adapted
Coulomb friction of joint 2 climbed contact by contact and from the third
contact the contact force carried a 20-80 Hz limit cycle (band RMS 0.35,
0.36, 1.76 N; the friction reached 4.98 of its 5.0 N m bound).  These
tests were strict xfails until that fix landed.  On the default plant
(realistic sensing) now: 0.19-0.20 N, every family's margin to its upper
bound above 0.4, and each estimate off its bounds from t = 0.1 s on.
"""

import numpy as np
import pytest

from app.experiments.common import run_protocol
from app.experiments.contact import OBSTACLE_DEPTH, AdaptationRecorder, analyse
from app.plant import load_default_plant_parameters
from app.simulation import Simulation, SimulationConfig, section53_admittance

CHATTER_LIMIT_N = 0.5  # target: 20-80 Hz band RMS of the true contact force, every contact
MIN_UPPER_MARGIN = 0.1  # adapted parameters stay 10 % of their box away from an upper bound
#: The Coulomb estimates start at their lower bound 0; each leaves it within this [s]
#: (measured: 0.1 s) and no estimate comes back to a bound.
LEAVE_BOUNDS_S = 0.5
#: The tool error's 10-40 Hz RMS after the start transient stays below this [m]:
#: a tenth of the 1 mm y-error bound in contact (the first test), so no
#: oscillation shows in the tracking that section 5.3 reports.
TOOL_OSCILLATION_LIMIT_M = 0.1e-3


@pytest.fixture(scope="module")
def three_contacts():
    adm = section53_admittance()
    sim = Simulation(SimulationConfig(plant=load_default_plant_parameters(), admittance=adm,
                                      force_source="observer", scenario="trajectory"))
    sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
    recorder = AdaptationRecorder(sim.controller)
    logs = run_protocol(sim, 15.0, lambda t: None, "contact/observer", recorder.on_tick)
    result = analyse(logs, sim.plant.dt, adm)
    result["adaptation"] = recorder.summary()
    result["within_bounds"] = sim.controller.parameters_within_bounds()
    return result


def test_three_contacts_happen_and_the_y_error_stays_below_1_mm(three_contacts):
    assert len(three_contacts["contact_intervals_s"]) == 3
    assert max(three_contacts["max_y_error_per_contact"]) < 1e-3


def test_band_energy_of_the_contact_force_does_not_grow_from_contact_to_contact(three_contacts):
    rms = np.array(three_contacts["chatter_band_rms_per_contact"])
    print(f"\n20-80 Hz band RMS per contact: {np.round(rms, 3)} N")
    assert np.all(rms < CHATTER_LIMIT_N)
    assert rms[-1] < 1.5 * rms[0]


def test_adapted_parameters_stay_inside_and_away_from_their_upper_bounds(three_contacts):
    assert three_contacts["within_bounds"]
    families = three_contacts["adaptation"]["families"]
    margins = {k: v["min_upper_margin_over_run"] for k, v in families.items()}
    print(f"\nsmallest margins to an upper bound: {margins}")
    assert min(margins.values()) > MIN_UPPER_MARGIN


def test_every_estimate_leaves_its_bounds_at_once_and_none_comes_back(three_contacts):
    """The viscous estimates start at priors inside their boxes (link side
    40 %, motor side 2 % of a Gen3 joint's viscous friction), the Coulomb
    estimates at 0: all are off their bounds from 0.1 s on, to the end
    (before the motor-side prior, that of barely moving joint 5 stayed on
    its bound)."""
    adaptation = three_contacts["adaptation"]
    last = {k: v["last_at_bound_s"] for k, v in adaptation["families"].items()}
    print(f"\nlast sample at a bound [s]: {last}; at a bound at the end: "
          f"{adaptation['at_bound_at_end']}")
    assert all(t is None or t < LEAVE_BOUNDS_S for t in last.values()), last
    assert adaptation["at_bound_at_end"] == []


def test_the_recorder_reports_the_last_sample_an_estimate_sat_at_a_bound():
    from app.experiments.report_sections import _last_at_bound
    from controller.admittance import AdmittanceParameters
    from controller.hierarchical import AdmittanceVdcController, VdcGains
    from controller.model import nominal_arm_model
    from controller.gen3 import GEN3_HOME

    ctrl = AdmittanceVdcController(nominal_arm_model(), VdcGains(), AdmittanceParameters(
        M_d=[25.0] * 3, D_d=[250.0] * 3, K_d=[0.0] * 3))
    ctrl.reset(GEN3_HOME, np.zeros(7), GEN3_HOME, np.zeros(7))
    theta_a = ctrl.joints.theta_a_hat
    recorder = AdaptationRecorder(ctrl, every=1)
    theta_a[:, 1] = 1.0  # the Coulomb estimates (which start at 0) inside their box
    theta_a[2, 0] = 0.0  # joint 3's viscous estimate on its lower bound for t = 0.01 ... 0.05 s
    for k in range(1, 6):
        recorder.on_tick(k * 1e-2)
    theta_a[2, 0] = 1.0  # inside again
    for k in range(6, 11):
        recorder.on_tick(k * 1e-2)
    families = recorder.summary()["families"]
    assert families["link_friction"]["last_at_bound_s"] == pytest.approx(0.05)
    # Sample 5 of 10 (t = 0.06 s) is the half of the run: joint 3 inside again.
    assert families["link_friction"]["lower_margin_at_half_run"] > 0.0
    assert families["link_friction"]["lower_margin_at_end"] == pytest.approx(
        families["link_friction"]["lower_margin_at_half_run"])
    assert families["link_object_inertia"]["last_at_bound_s"] is None
    assert _last_at_bound(families).startswith("last sample at a bound: link_friction 0.05 s")
    assert _last_at_bound({"link_friction": {"last_at_bound_s": None}}) == \
        "no estimate touched a bound during the run"


def test_the_tool_error_carries_no_oscillation_after_the_start_transient(three_contacts):
    osc = three_contacts["tool_oscillation"]
    print(f"\n10-40 Hz tool error after 2 s, per second: {np.round(1e3 * np.array(osc['rms_per_s_max_axis']), 3)} mm")
    assert osc["max_rms_after_start"] < TOOL_OSCILLATION_LIMIT_M


def _robot_run(robot: int, rendering: str, duration: float = 5.0) -> dict:
    from app.experiments.common import plant_parameters

    adm = section53_admittance()
    sim = Simulation(SimulationConfig(plant=plant_parameters(robot, robot), admittance=adm,
                                      force_source="observer", scenario="trajectory",
                                      rendering=rendering))
    sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
    logs = run_protocol(sim, duration, lambda t: None, f"robot {robot}/{rendering}")
    return analyse(logs, sim.plant.dt, adm)["tool_oscillation"]


def _print_oscillation(rendering: str, osc: dict) -> None:
    print(f"\nrobot 3, {rendering}: 10-40 Hz tool error after 2 s {1e3 * osc['max_rms_after_start']:.3f} mm "
          f"at {osc['peak_hz']:.1f} Hz ({osc['worst_axis']})")


def test_monte_carlo_robot_3_in_contact_carries_no_tool_oscillation_with_the_compensated_rendering():
    osc = _robot_run(3, "compensated")
    _print_oscillation("compensated", osc)
    assert osc["max_rms_after_start"] < TOOL_OSCILLATION_LIMIT_M


@pytest.mark.xfail(strict=False, reason=(
    "known limitation of the paper rendering, measured: 2.66 mm RMS at 18.0 Hz in y on robot 3 "
    "(docs, robustness: eq. 19's measured-acceleration term closes an 18 Hz loop that robot 3's "
    "model error leaves undamped); a fix makes this pass"))
def test_monte_carlo_robot_3_in_contact_carries_no_tool_oscillation_with_eq_19():
    """The property every robot should have, held against the one that misses
    it: the same bound as the compensated rendering's."""
    osc = _robot_run(3, "paper")
    _print_oscillation("paper", osc)
    assert osc["max_rms_after_start"] < TOOL_OSCILLATION_LIMIT_M


def test_the_report_says_whether_an_estimate_near_its_lower_bound_is_leaving_it():
    from app.experiments.report_sections import _lower_margin_trend

    rising = _lower_margin_trend("motor_side", {"lower_margin_at_half_run": 0.00046,
                                                "lower_margin_at_end": 0.00082})
    assert "motor_side's smallest margin to a lower bound rising from 0.00046" in rising
    assert "to 0.00082 at the end" in rising
    held = _lower_margin_trend("motor_side", {"lower_margin_at_half_run": 0.0005,
                                              "lower_margin_at_end": 0.0005})
    assert "not rising" in held
    # summaries written before the field existed: nothing said
    assert _lower_margin_trend("motor_side", {"lower_margin_at_end": 0.0}) == ""
