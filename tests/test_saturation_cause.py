"""Why the FR3 saturated (``studies.saturation_cause``): the Gen3's 25 Hz tau_tid
differentiator sets joints 2, 4, 6 of the FR3 oscillating from the approach's start;
the FR3's described 75 Hz does not, and the Gen3 at its own stiffness does not either."""

from studies.saturation_cause import CASES, run_case


def _run(name):
    robot, changes, source = CASES[name]
    return run_case(robot, changes, source)


def test_the_fr3_with_the_gen3s_differentiator_saturates_an_oscillating_joint_during_the_approach():
    r = _run("fr3, 25 Hz (the Gen3's)")
    first = r["first_saturation"]
    assert first is not None and first["joint"] in (2, 4, 6)
    assert 0.2 < first["t_s"] < 0.4  # after the 0.2 s at home, within the approach
    assert r["max_joint_speed_after_approach_rad_s"] > 1.0  # the sweep's path asks < 0.4 rad/s
    # Gravity is not what saturates it: a fraction of the peak torque.
    assert abs(first["terms_Nm"]["gravity (plant)"]) < 0.3 * r["peak_torque_Nm"][first["joint"] - 1]


def test_the_fr3_as_described_follows_the_approach_without_oscillating():
    assert _run("fr3 as described")["max_joint_speed_after_approach_rad_s"] < 0.5
