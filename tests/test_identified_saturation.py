"""Why the six-axis estimation saturates with the identified recipe
(``studies.identified_saturation``): the identified inertia, fed back through the
observer, not the identified friction; the shipped identified models are not physical."""

import numpy as np
import pytest

from controller.model import nominal_arm_model
from studies.identified_saturation import CASES, model_check, run_case


@pytest.mark.parametrize("robot", ["gen3", "fr3", "ur5"])
def test_each_shipped_identified_model_has_a_body_no_rigid_body_has_and_the_urdf_has_none(robot):
    assert model_check(robot)["bodies_with_a_negative_principal_moment"] >= 1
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
