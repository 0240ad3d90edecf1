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
from studies.identified_saturation import model_check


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
