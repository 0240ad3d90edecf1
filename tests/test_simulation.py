import numpy as np
import pytest

from app.plant import load_default_plant_parameters

from app.simulation import Simulation, SimulationConfig, section53_admittance, table1_admittance
from controller.errors import InvalidParameter, VdcError


@pytest.fixture(scope="module")
def sim():
    return Simulation()


def test_the_admittance_reads_the_chosen_force_source(sim):
    sim.reset()
    push = np.array([8.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for source, field in (("truth", "f_ext_true"), ("sensor", "ft_wrench")):
        sim.set_force_source(source)
        meas = sim.step(push)
        np.testing.assert_array_equal(sim.f_e, getattr(meas, field))
    sim.set_force_source("observer")
    sim.step(push)
    np.testing.assert_array_equal(sim.f_e, sim.f_est)


def test_the_torque_of_one_tick_is_applied_in_the_next(sim):
    sim.reset()
    sim.step()
    planned = sim.tau.copy()
    meas = sim.step()
    limit = sim.plant.params.joints.torque_limit
    np.testing.assert_allclose(meas.tau_motor, np.clip(planned, -limit, limit))


def test_the_trajectory_scenario_follows_the_section_5_3_path(sim):
    sim.reset()
    sim.set_admittance(section53_admittance())
    sim.set_scenario("trajectory")
    for _ in range(1250):
        sim.step()
    x_d, _, _ = sim.trajectory.sample(1.25)
    np.testing.assert_allclose(sim.x_d, x_d)
    assert np.linalg.norm(sim.meas.tool_position - sim.x_d) < 0.003
    sim.set_scenario("free_drag")
    sim.set_admittance(table1_admittance())


def test_table1_and_section_5_3_presets_give_the_papers_lambdas():
    np.testing.assert_allclose(table1_admittance().Lambda_b, 0.1)
    np.testing.assert_allclose(table1_admittance().Lambda_c, [0.004, 0.004, 0.008])
    p = section53_admittance()
    np.testing.assert_allclose(p.Lambda_a, [15, 15, 6])
    np.testing.assert_allclose(p.Lambda_b, 0.2)
    np.testing.assert_allclose(p.Lambda_c, [0.001, 0.001, 0.005])


@pytest.mark.parametrize("kwargs", [{"force_source": "psychic"}, {"scenario": "mars"},
                                    {"observer_gain": -1.0}, {"q0": (0.0,) * 6},
                                    {"observer_recipe": "vendor"}, {"torque_tare_s": -1.0},
                                    {"rendering_limits": "no"}])
def test_bad_simulation_settings_are_refused(kwargs):
    with pytest.raises(VdcError):
        SimulationConfig(**kwargs)


@pytest.mark.parametrize("recipe", ["nominal_inertia", "identified"])
def test_both_observer_recipes_run_and_estimate_a_push(recipe):
    from app.observer_model import load_observer_model
    from controller.identification import nominal_parameters
    from controller.model import nominal_arm_model

    sim = Simulation(SimulationConfig(observer_recipe=recipe))
    arm, friction = load_observer_model(recipe=recipe)
    assert sim.observer.friction.to_dict() == friction.to_dict()
    nominal = np.array_equal(nominal_parameters(sim.observer.arm),
                             nominal_parameters(nominal_arm_model()))
    assert nominal == (recipe == "nominal_inertia")
    push = np.array([0.0, 0.0, 8.0, 0.0, 0.0, 0.0])
    for _ in range(400):
        meas = sim.step(push)
    # Within 20 % of an 8 N step push after 0.4 s (observer bandwidth 100 1/s;
    # the friction model's mismatch with the plant's is the rest).
    assert abs(sim.f_est[2] - meas.f_ext_true[2]) < 1.6


def test_torque_zeroing_at_reset_takes_the_sensor_bias_out_of_the_estimate_at_rest():
    errors = {}
    for tare in (0.0, 0.2):
        sim = Simulation(SimulationConfig(plant=load_default_plant_parameters(), torque_tare_s=tare))
        assert sim.meas.t == pytest.approx(tare)
        for _ in range(300):
            sim.step()
        errors[tare] = np.abs(sim.f_est[:3]).max()
    # The realistic plant's torque sensors carry up to 0.2 N m of bias.
    assert errors[0.0] > 0.3
    assert errors[0.2] < 0.25 * errors[0.0]


def _saturated_fraction_of_the_six_axis_interaction(aligned: bool) -> float:
    """Fraction of ticks with a motor at its limit in 3 s of the six-axis
    interaction (compliant in all six axes, fed by the observer) on the
    default plant, with the observer told how the drive forms dq or not, and
    no low-pass on the wrench the admittance reads (``wrench_cutoff_hz=0``)."""
    from app.experiments import estimation6
    from app.experiments.common import run_protocol
    from app.plant import load_default_plant_parameters
    from app.simulation import measured_envelope, observer_parameters
    from controller.gains import AdmittanceLimits, FilterSettings, VdcGains
    from controller.observer import MomentumObserver, ObserverParameters

    plant = load_default_plant_parameters()
    gains = VdcGains(limits=AdmittanceLimits(envelope=measured_envelope()),
                     torque_limit=plant.joints.torque_limit, filters=FilterSettings(wrench_cutoff_hz=0.0))
    config = SimulationConfig(plant=plant, admittance=estimation6.interaction_admittance(),
                              scenario="trajectory", gains=gains)
    sim = Simulation(config)
    if not aligned:
        plain = ObserverParameters(gain=observer_parameters(config.plant).gain)
        sim.observer = MomentumObserver(sim.observer.arm, plain, sim.observer.friction)
        sim.reset()
    logs = run_protocol(sim, 3.0, estimation6.Multisine.random(0, 3.0).value, "six-axis")
    limit = config.plant.joints.torque_limit
    return float((np.abs(logs["tau_motor"]) >= 0.999 * limit).any(axis=1).mean())


def test_the_observer_fed_admittance_holds_on_drive_velocities_only_with_the_matched_balance():
    # dq from the drive is a one-tick difference low-passed at 200 Hz, ~1.3 ms
    # behind tau_t. Unmatched, the momentum balance shows M ddq times that lag
    # as a wrench; the admittance turns it into motion and the loop runs away
    # (measured over 8 s: motors at their limits in 99.9 % of the ticks). With
    # the known input put through the same filter (controller.observer,
    # "Velocity from a drive") 1 % of the ticks saturate, and the 10 Hz wrench
    # filter of the default gains takes the rest of the encoder noise out.
    assert _saturated_fraction_of_the_six_axis_interaction(aligned=True) < 0.05
    assert _saturated_fraction_of_the_six_axis_interaction(aligned=False) > 0.5


def test_switching_to_the_trajectory_starts_it_at_the_tool_without_a_step():
    sim = Simulation(SimulationConfig())
    for _ in range(1500):  # a 20 N push along x moves the tool several cm first
        sim.step(np.array([20.0, 0, 0, 0, 0, 0]))
    for _ in range(500):
        sim.step()
    tool = sim.meas.tool_position.copy()
    assert np.linalg.norm(tool - sim.x_home) > 0.03
    sim.set_scenario("trajectory")
    x_d, v_d, _ = sim.desired(sim.meas.t)
    np.testing.assert_allclose(x_d, tool, atol=1e-12)
    np.testing.assert_allclose(v_d, 0.0, atol=1e-12)
    worst = 0.0
    for _ in range(2000):
        meas = sim.step()
        worst = max(worst, float(np.abs(sim.tau).max() / np.max(sim.config.plant.joints.torque_limit)))
        assert np.linalg.norm(meas.tool_position - sim.x_d) < 0.02
    assert worst < 0.99


def test_run_advances_whole_ticks_as_step_does_with_a_held_or_a_timed_wrench():
    push = np.array([0.0, 6.0, 0.0, 0.0, 0.0, 0.0])
    stepped, held, timed = Simulation(), Simulation(), Simulation()
    for _ in range(300):
        stepped.step(push)
    meas = held.run(0.3, push)
    times = []
    timed.run(0.3, lambda t: times.append(t) or push)
    assert meas is held.meas and meas.t == pytest.approx(stepped.meas.t)
    # Same code on the same machine: equal to far below any physical effect.
    np.testing.assert_allclose(meas.q, stepped.meas.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(timed.meas.q, stepped.meas.q, rtol=0, atol=1e-12)
    # The function is asked once per tick, with the time since the run began.
    np.testing.assert_allclose(times, np.arange(300) * 1e-3, atol=1e-9)
    assert held.meas.tool_position[1] - held.x_home[1] > 1e-3  # the tool yields along +y


@pytest.mark.parametrize("seconds, wrench", [(-1.0, None), (float("nan"), None), ("1", None),
                                             (0.1, [1.0, 2.0]), (0.1, [np.inf] * 6),
                                             (0.1, lambda t: [1.0])])
def test_run_refuses_bad_durations_and_wrenches_before_advancing(sim, seconds, wrench):
    sim.reset()
    t = sim.meas.t
    with pytest.raises(VdcError):
        sim.run(seconds, wrench)
    assert sim.meas.t == t


def test_a_config_for_another_arm_takes_its_plant_and_home_and_refuses_another_arms_plant():
    from app.plant import load_default_plant_parameters
    from controller.robot import load_robot

    config = SimulationConfig(robot="ur5")
    assert config.plant.n_joints == 6
    np.testing.assert_allclose(config.q0, load_robot("ur5").home)
    with pytest.raises(InvalidParameter, match=r"for 7 joints on the 6-joint ur5.*for_robot\('ur5'\)"):
        SimulationConfig(robot="ur5", plant=load_default_plant_parameters())
    with pytest.raises(InvalidParameter, match="robot must be one of 'gen3', 'fr3', 'ur5'"):
        SimulationConfig(robot="kuka")
    from app.observer_model import DEFAULT_MODEL_PATH

    with pytest.raises(InvalidParameter, match="identified on the gen3, not the fr3"):
        Simulation(SimulationConfig(robot="fr3", observer_model_path=str(DEFAULT_MODEL_PATH)))
