"""Physical consistency of inertial parameters (the pseudo-inertia), its
log-Cholesky parameters, the fit over physical bodies only, and the identified
recipe's refusal of a model whose bodies are not physical."""

import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from controller.errors import InvalidParameter
from controller.identification import (
    DynamicsLeastSquares,
    check_physical,
    inertia_defects,
    log_cholesky,
    nominal_parameters,
    parameters_from_log_cholesky,
    physically_consistent,
)
from controller.model import InertialPerturbation, build_arm_model, nominal_arm_model

sys.path.insert(0, str(Path(__file__).parent))
from test_identification import COULOMB, VISCOUS, _joint_sines  # noqa: E402


def _non_physical(pi: np.ndarray) -> np.ndarray:
    """Body 3 flattened past the triangle inequality (its smallest principal moment
    about the centre of mass made negative, mass kept), body 5 of negative mass."""
    pi = pi.copy()
    inertia = pin.Inertia.FromDynamicParameters(pi[2])
    moments, axes = np.linalg.eigh(np.asarray(inertia.inertia))
    flat = axes @ np.diag([-0.5 * moments[0], moments[1], moments[2]]) @ axes.T
    m, c = inertia.mass, np.asarray(inertia.lever)
    origin = flat + m * (c @ c * np.eye(3) - np.outer(c, c))  # parallel axes
    pi[2, 4:] = origin[[0, 0, 1, 0, 1, 2], [0, 1, 1, 2, 2, 2]]
    pi[4, 0] = -pi[4, 0]
    return pi


def test_the_urdfs_bodies_are_physical_and_a_flattened_or_negative_mass_body_is_not():
    for robot in ("gen3", "fr3", "ur5"):
        assert physically_consistent(nominal_parameters(nominal_arm_model(robot))).all(), robot
    bad = _non_physical(nominal_parameters(nominal_arm_model()))
    np.testing.assert_array_equal(physically_consistent(bad),
                                  [True, True, False, True, False, True, True])
    assert "triangle inequality" in " ".join(inertia_defects(bad[2]))
    assert "not positive" in inertia_defects(bad[2])[0]
    assert inertia_defects(bad[4]) == [f"mass {bad[4, 0]:.4g} kg is not positive"]


def test_check_physical_names_each_failing_body_and_what_is_wrong():
    bad = _non_physical(nominal_parameters(nominal_arm_model()))
    with pytest.raises(InvalidParameter, match=r"2 of 7 bodies") as info:
        check_physical(bad, [f"link {i}" for i in range(1, 8)])
    message = str(info.value)
    assert "link 3: principal moment" in message and "link 5: mass" in message
    assert "link 1" not in message
    check_physical(nominal_parameters(nominal_arm_model()))


def test_log_cholesky_parameters_map_back_to_the_same_body_through_pinocchio():
    pi0 = nominal_parameters(nominal_arm_model("fr3"))
    theta = log_cholesky(pi0)
    back = np.array([pin.LogCholeskyParameters(t).toDynamicParameters() for t in theta])
    np.testing.assert_allclose(back, pi0, rtol=1e-9, atol=1e-12)
    pi, jac = parameters_from_log_cholesky(theta)
    np.testing.assert_allclose(pi, pi0, rtol=1e-9, atol=1e-12)
    step = 1e-6 * np.eye(10)[4]
    numeric = (parameters_from_log_cholesky(theta[:1] + step)[0][0]
               - parameters_from_log_cholesky(theta[:1] - step)[0][0]) / 2e-6
    np.testing.assert_allclose(jac[0][:, 4], numeric, rtol=1e-5, atol=1e-9)
    with pytest.raises(InvalidParameter, match="not physical"):
        log_cholesky(_non_physical(pi0))


def test_the_consistent_fit_keeps_every_body_physical_where_the_linear_fit_does_not():
    # A perturbed Gen3 (the plant's kind of model error) seen through pinocchio's
    # RNEA, noise 0.05 N m: the linear MAP fit leaves two bodies non-physical.
    from controller.gen3 import LINK_NAMES, rigid_gen3_urdf
    from controller.observer import JointFriction

    rng = np.random.default_rng(1)
    perturbations = {name: InertialPerturbation(1 + rng.uniform(-0.05, 0.05),
                                                tuple(rng.uniform(-3e-3, 3e-3, 3)))
                     for name in LINK_NAMES}
    truth = build_arm_model(rigid_gen3_urdf(perturbations, keep_geometry=False))
    arm = nominal_arm_model()
    q, dq, ddq = _joint_sines(3000, 0.01, rng, amplitude=0.6)
    data = truth.model.createData()
    tau = np.array([pin.rnea(truth.model, data, *s) for s in zip(q, dq, ddq)])
    tau += JointFriction(VISCOUS, COULOMB, 0.01).torque(dq) + 0.05 * rng.standard_normal(q.shape)
    problem = DynamicsLeastSquares(arm, q, dq, ddq, tau)
    linear, consistent = problem.fit(0.01), problem.fit(0.01, consistent=True)
    assert not physically_consistent(linear.inertial).all()
    assert physically_consistent(consistent.inertial).all()
    # The constraint costs the fit next to nothing, and the friction is still recovered.
    assert np.all(consistent.residual_rms < 1.01 * linear.residual_rms)
    np.testing.assert_allclose(consistent.friction.viscous, VISCOUS, rtol=0.03)
    np.testing.assert_allclose(consistent.friction.coulomb, COULOMB, rtol=0.05)
    # What the joint torques cannot see stays at the prior: joint 1's body is seen
    # only through its moment about the joint axis, never its mass or first moments
    # (kept to 1e-6 kg m: a ten-thousandth of the prior's spread, 7e-3 kg m).
    np.testing.assert_allclose(consistent.inertial[0, :4], problem.pi0[0, :4], rtol=1e-6,
                               atol=1e-6)


def test_the_identified_recipe_refuses_a_model_whose_bodies_are_not_physical():
    from app.observer_model import (DEFAULT_MODEL_PATH, load_observer_model,
                                    observer_model_from_document)

    doc = json.loads(DEFAULT_MODEL_PATH.read_text())
    bad = dict(doc, inertial_parameters=_non_physical(np.array(doc["inertial_parameters"])).tolist())
    with pytest.raises(InvalidParameter, match=r"not physical \(2 of 7 bodies\)") as info:
        observer_model_from_document(bad, recipe="identified", source="hand-made")
    assert "joint 3's body (joint_3)" in str(info.value)
    assert "joint 5's body (joint_5): mass" in str(info.value)
    assert "vdc-lab identify" in str(info.value)
    # A flattened body alone (positive masses, which the model's own check accepts).
    flat = np.array(doc["inertial_parameters"])
    flat[2] = _non_physical(flat)[2]
    with pytest.raises(InvalidParameter, match=r"\(1 of 7 bodies\): joint 3's body"):
        observer_model_from_document(dict(doc, inertial_parameters=flat.tolist()),
                                     recipe="identified")
    # The default recipe does not read the identified inertia.
    observer_model_from_document(bad, recipe="nominal_inertia")
    # The shipped models pass.
    for robot in ("gen3", "fr3", "ur5"):
        arm, _ = load_observer_model(recipe="identified", robot=robot)
        assert arm.nv == (6 if robot == "ur5" else 7)
