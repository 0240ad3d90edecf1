"""The robot room: the shipped descriptions load, and a bad one is refused with what is wrong."""

import copy
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from controller.errors import InvalidParameter
from controller.robot import JOINT_ENTRIES, ROBOTS, ROBOTS_DIR, load_robot, robot_from_dict


def _doc(name):
    return json.loads((ROBOTS_DIR / f"{name}.json").read_text())


@pytest.mark.parametrize("name", ROBOTS)
def test_every_shipped_robot_loads_with_a_source_or_assumption_for_every_number(name):
    robot = load_robot(name)
    assert robot.name == name
    assert set(JOINT_ENTRIES) <= set(robot.sources)
    assert all(robot.sources[k].strip() for k in robot.sources)
    assert robot.joint_names == tuple(f"joint_{i}" for i in range(1, robot.n_joints + 1))


def test_the_ur5_has_six_joints_and_no_joint_torque_sensors_and_says_what_the_simulation_assumes():
    ur5 = load_robot("ur5")
    assert ur5.n_joints == 6 and not ur5.joint_torque_sensors
    assert "assumes" in ur5.sensors["joint_torque"]
    assert load_robot("fr3").joint_torque_sensors and load_robot("fr3").n_joints == 7


@pytest.mark.parametrize("name", ROBOTS)
def test_joint_limits_and_effort_entries_agree_with_the_urdf(name):
    robot = load_robot(name)
    root = ET.fromstring(robot.urdf_text())
    joints = {j.get("name"): j for j in root.findall("joint")}
    for i, urdf_name in enumerate(robot.urdf_joints):
        joint = joints[urdf_name]
        limit = joint.find("limit")
        if joint.get("type") == "continuous":
            assert not np.isfinite(robot.joint_lower[i])
        else:
            assert robot.joint_lower[i] == pytest.approx(float(limit.get("lower")))
            assert robot.joint_upper[i] == pytest.approx(float(limit.get("upper")))
        effort = float(limit.get("effort"))
        urdf_torque = robot.continuous_torque[i] if name == "gen3" else robot.peak_torque[i]
        assert urdf_torque == pytest.approx(effort)


def test_an_unknown_robot_is_refused_with_the_valid_names():
    with pytest.raises(InvalidParameter, match="unknown robot 'kuka'.*gen3, fr3, ur5"):
        load_robot("kuka")


def test_a_description_with_missing_and_non_physical_values_lists_every_problem():
    doc = copy.deepcopy(_doc("fr3"))
    del doc["joint_stiffness"]
    doc["rotor_inertia"]["value"][2] = -0.1
    doc["peak_torque"]["value"] = [87.0] * 6
    del doc["motor_coulomb"]["assumption"]
    with pytest.raises(InvalidParameter) as info:
        robot_from_dict(doc)
    message = str(info.value)
    assert "joint_stiffness is missing" in message
    assert "motor_coulomb has no source or assumption" in message
    doc["joint_stiffness"] = _doc("fr3")["joint_stiffness"]
    doc["motor_coulomb"]["assumption"] = "x"
    with pytest.raises(InvalidParameter) as info:
        robot_from_dict(doc)
    message = str(info.value)
    assert "rotor_inertia must be > 0" in message
    assert "peak_torque must have 7 values" in message


def test_a_home_outside_the_joint_limits_is_refused():
    doc = _doc("fr3")
    doc["home"]["value"][3] = 10.0  # joint 4 of the FR3 stays below -0.15 rad
    with pytest.raises(InvalidParameter, match="home must lie within the joint limits"):
        robot_from_dict(doc)


def test_descriptions_are_read_only():
    robot = load_robot("gen3")
    with pytest.raises(ValueError):
        robot.joint_stiffness[0] = 1.0


def test_an_arms_filter_settings_reach_its_gains_and_the_gen3_keeps_the_defaults():
    from controller.gains import FilterSettings, VdcGains

    assert load_robot("gen3").filters == {}
    assert VdcGains.for_robot("gen3").filters.tau_derivative_cutoff_hz == FilterSettings().tau_derivative_cutoff_hz
    fr3 = load_robot("fr3")
    assert "tau_derivative_cutoff_hz" in fr3.sources
    assert VdcGains.for_robot("fr3").filters.tau_derivative_cutoff_hz == fr3.filters["tau_derivative_cutoff_hz"]
    assert fr3.filters["tau_derivative_cutoff_hz"] != FilterSettings().tau_derivative_cutoff_hz


def test_an_unknown_or_non_physical_filter_setting_is_refused_naming_it():
    doc = _doc("fr3")
    doc["filters"]["tau_derivative_cutoff_hz"]["value"] = 600.0
    doc["filters"]["wrench_hz"] = {"value": 5.0, "unit": "Hz", "assumption": "x"}
    del doc["filters"]["tau_derivative_cutoff_hz"]["assumption"]
    with pytest.raises(InvalidParameter) as info:
        robot_from_dict(doc)
    message = str(info.value)
    assert "tau_derivative_cutoff_hz has no source or assumption" in message
    doc["filters"]["tau_derivative_cutoff_hz"]["assumption"] = "x"
    with pytest.raises(InvalidParameter) as info:
        robot_from_dict(doc)
    message = str(info.value)
    assert "filters.tau_derivative_cutoff_hz must be a number in (0, 500) [Hz], got 600.0" in message
    assert "filters.wrench_hz is unknown; the filters are tau_derivative_cutoff_hz" in message


def test_a_filters_section_that_is_not_an_object_is_refused_listing_the_filters():
    doc = _doc("fr3")
    doc["filters"] = [75.0]
    with pytest.raises(InvalidParameter) as info:
        robot_from_dict(doc)
    assert "filters must be an object of entries (the filters are tau_derivative_cutoff_hz), got list" \
        in str(info.value)


def test_an_arms_adaptation_rates_reach_its_gains_and_the_gen3_and_fr3_keep_the_defaults():
    from controller.gains import AdaptationRates, VdcGains

    defaults = AdaptationRates()
    for name in ("gen3", "fr3"):
        assert load_robot(name).adaptation == {}
        rates = VdcGains.for_robot(name).adaptation
        for field in ("rho_a", "rho_b", "leakage_a", "leakage_b"):
            np.testing.assert_array_equal(getattr(rates, field), getattr(defaults, field))
    ur5 = load_robot("ur5")
    assert "rho_b" in ur5.sources and "joint torque" in ur5.sources["rho_b"]
    np.testing.assert_array_equal(VdcGains.for_robot("ur5").adaptation.rho_b, ur5.adaptation["rho_b"])
    np.testing.assert_array_equal(ur5.adaptation["rho_b"], np.zeros(3))


def test_an_unknown_or_negative_adaptation_rate_is_refused_naming_it():
    doc = _doc("ur5")
    doc["adaptation"]["rho_b"]["value"] = [0.2, -1.0, 0.0]
    doc["adaptation"]["rho_c"] = {"value": [1.0], "unit": "-", "assumption": "x"}
    with pytest.raises(InvalidParameter) as info:
        robot_from_dict(doc)
    message = str(info.value)
    assert ("adaptation.rho_b must be 3 numbers >= 0 (gains of theta_b = [I_m, f_vphi, f_cphi]), "
            "got [0.2, -1.0, 0.0]") in message
    assert "adaptation.rho_c is unknown; the adaptation entries are rho_a, rho_b" in message
    doc["adaptation"] = [0.0]
    with pytest.raises(InvalidParameter) as info:
        robot_from_dict(doc)
    assert "adaptation must be an object of entries (the adaptation entries are rho_a, rho_b), got list" \
        in str(info.value)
