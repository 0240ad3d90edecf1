"""Why the six-axis estimation saturates with the identified recipe
(``studies.identified_saturation``): the identified inertia, fed back through the
observer, not the identified friction; the shipped identified models are physical
(the fit keeps them so) and the loop still saturates."""

import json

import numpy as np
import pytest

from app.observer_model import observer_model_path
from controller.identification import physically_consistent
from controller.model import nominal_arm_model
from studies.identified_saturation import CASES, model_check, run_case


@pytest.mark.parametrize("robot", ["gen3", "fr3", "ur5"])
def test_each_shipped_identified_model_is_physical_and_its_inertia_positive_definite_at_home(robot):
    # The fit keeps every body physical (log-Cholesky); the check is the pseudo-inertia's.
    doc = json.loads(observer_model_path(robot).read_text())
    assert physically_consistent(np.array(doc["inertial_parameters"])).all()
    assert physically_consistent(np.array(doc["inertial_parameters_eq8"])).all()
    check = model_check(robot)
    assert check["bodies_with_a_negative_principal_moment"] == 0
    assert check["mass_matrix_smallest_eigenvalue_at_home"] > 0
    urdf = nominal_arm_model(robot).model
    assert all(np.linalg.eigvalsh(urdf.inertias[i].inertia)[0] > 0 for i in range(1, urdf.njoints))


def test_the_ur5_saturates_with_the_identified_inertia_not_with_the_nominal_one_and_the_same_friction():
    def run(name):
        _, *case = CASES[name]
        return run_case("ur5", *case, seconds=0.4)

    identified = run("identified")
    assert identified["saturated_tick_fraction"] > 0.3
    assert identified["max_force_error_N"] > 20.0
    nominal = run("nominal_inertia_identified_friction")
    assert nominal["saturated_tick_fraction"] == 0.0
    assert nominal["max_force_error_N"] < 5.0
