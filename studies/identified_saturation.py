"""Why the six-axis estimation saturates with the ``identified`` observer recipe:
``vdc-lab study identified_saturation``.

The six-axis protocol (``app.experiments.estimation6``: the section 5.3 sine,
the compliant admittance about all six axes, the multisine wrench, seed 0,
model-error seed 0 with the arm's shipped observer model) for its first
``SECONDS``, with one change at a time from the ``identified`` recipe: fed by
the ground truth instead of the observer (the observer runs, out of the loop),
no human wrench, the identified inertia with the friction fitted against the
nominal inertia and the other way round, the rotational virtual inertia
``M_rot`` and damping ``D_rot`` ten times (their ratio is bounded), the
orientation held, and the ``nominal_inertia`` recipe.
Recorded per case: the fraction of ticks with a motor at its peak torque after
the first ``START_S`` (the loop's start, counted apart: a start transient is
not the saturation asked about), when and where a motor first reaches it after
that, and the largest observer error ``|F_hat - F|`` over the run (forces [N],
moments [N m]).

Per arm, from the models alone: each identified body's smallest principal
moment of inertia about its centre of mass (negative: no rigid body has it),
the joint-space inertia's smallest eigenvalue at home, its diagonal against
the nominal URDF's, and the apparent inertia the difference adds at the tool,
``pinv(J^T) (M_id - M_nom) pinv(J)`` at home: the observer's estimate of a
tool acceleration ``a`` is off by that matrix times ``a`` (eq. 17 with
``r`` off by ``(M_id - M) ddq``), which the admittance reads as a force.
"""

from __future__ import annotations

import logging

import numpy as np

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

FILENAME = "identified_saturation.json"
ARMS = ("gen3", "fr3", "ur5")
#: Simulated length of each case [s].
SECONDS = 1.0
#: The loop's start left out of the saturation fraction [s].
START_S = 0.01


def _admittance(change: str | None):
    from app.experiments.estimation6 import interaction_admittance
    from controller.admittance import AdmittanceParameters

    adm = interaction_admittance()
    if change == "rot_x10":
        return adm.replace(M_rot=np.asarray(adm.M_rot) * 10.0, D_rot=np.asarray(adm.D_rot) * 10.0)
    if change == "orientation_held":
        return AdmittanceParameters(M_d=adm.M_d, D_d=adm.D_d, K_d=adm.K_d)
    return adm


#: study name -> (what it changes, force source, inertia recipe, friction recipe,
#: admittance change, human wrench on).
CASES = {
    "identified": ("the identified recipe", "observer", "identified", "identified", None, True),
    "truth_fed": ("fed by the ground truth", "truth", "identified", "identified", None, True),
    "no_wrench": ("no human wrench", "observer", "identified", "identified", None, False),
    "nominal_friction": ("identified inertia, the nominal_inertia recipe's friction", "observer",
                         "identified", "nominal_inertia", None, True),
    "nominal_inertia_identified_friction": ("nominal inertia, the identified recipe's friction",
                                            "observer", "nominal_inertia", "identified", None, True),
    "rot_x10": ("M_rot, D_rot x 10 (1.5 kg m^2, 15 N m s/rad)", "observer", "identified",
                "identified", "rot_x10", True),
    "orientation_held": ("orientation held (translation compliant only)", "observer", "identified",
                         "identified", "orientation_held", True),
    "nominal_inertia": ("the nominal_inertia recipe", "observer", "nominal_inertia",
                        "nominal_inertia", None, True),
}


def model_check(robot: str) -> dict:
    """The shipped identified model against the nominal URDF at home; see the module docstring."""
    from app.observer_model import load_observer_model

    return inertia_against_nominal(load_observer_model(recipe="identified", robot=robot)[0], robot)


def inertia_against_nominal(ident, robot: str) -> dict:
    """The identified model ``ident`` (an ``ArmModel``) against ``robot``'s nominal URDF at home."""
    import pinocchio as pin

    from controller.model import nominal_arm_model
    from controller.robot import load_robot

    nominal = nominal_arm_model(robot)
    q = np.asarray(load_robot(robot).home, dtype=float)
    smallest = [float(np.linalg.eigvalsh(ident.model.inertias[i].inertia)[0])
                for i in range(1, ident.model.njoints)]

    def mass_matrix(arm):
        m = pin.crba(arm.model, arm.model.createData(), q)
        return 0.5 * (m + m.T)

    m_id, m_nom = mass_matrix(ident), mass_matrix(nominal)
    data = nominal.model.createData()
    pin.computeJointJacobians(nominal.model, data, q)
    pin.updateFramePlacements(nominal.model, data)
    jac = pin.getFrameJacobian(nominal.model, data, nominal.tool_frame_id,
                               pin.LOCAL_WORLD_ALIGNED)
    extra = np.linalg.pinv(jac.T) @ (m_id - m_nom) @ np.linalg.pinv(jac)
    extra = 0.5 * (extra + extra.T)
    return {
        "smallest_principal_moment_per_body_kg_m2": np.round(smallest, 4).tolist(),
        "bodies_with_a_negative_principal_moment": int(sum(v < 0 for v in smallest)),
        "mass_matrix_smallest_eigenvalue_at_home": float(np.linalg.eigvalsh(m_id)[0]),
        "mass_matrix_diagonal_identified_over_nominal": np.round(np.diag(m_id) / np.diag(m_nom),
                                                                 3).tolist(),
        "tool_apparent_inertia_added_translation_eigenvalues_kg": np.round(
            np.linalg.eigvalsh(extra[:3, :3]), 3).tolist(),
        "tool_apparent_inertia_added_rotation_eigenvalues_kg_m2": np.round(
            np.linalg.eigvalsh(extra[3:, 3:]), 4).tolist(),
    }


def run_case(robot: str, source: str, inertia: str, friction: str, admittance: str | None,
             wrench_on: bool, seconds: float = SECONDS, model=None,
             model_error_seed: int | None = None) -> dict:
    """One case on ``robot``; see the module docstring. ``model``: the observer's
    ``(ArmModel, JointFriction)`` instead of the shipped recipes ``inertia``, ``friction``;
    ``model_error_seed``: another robot of the arm (the six-axis protocol's other
    model-error seeds; None: the default one)."""
    from app.experiments.common import plant_parameters, run_protocol
    from app.experiments.estimation6 import DURATION_S, Multisine
    from app.observer_model import load_observer_model
    from app.simulation import Simulation, SimulationConfig

    params = plant_parameters(0, model_error_seed, robot=robot)
    if model is None:
        model = (load_observer_model(recipe=inertia, robot=robot)[0],
                 load_observer_model(recipe=friction, robot=robot)[1])
    sim = Simulation(SimulationConfig(plant=params, admittance=_admittance(admittance),
                                      force_source=source, scenario="trajectory", robot=robot),
                     observer_model=model)
    wrench = Multisine.random(0, DURATION_S)
    logs = run_protocol(sim, seconds, wrench.value if wrench_on else (lambda t: np.zeros(6)),
                        f"identified_saturation/{robot}")
    peak = np.asarray(params.joints.torque_limit, dtype=float)
    late = logs["t"] >= START_S
    at_peak = np.abs(logs["tau_motor"][late]) >= 0.999 * peak
    ticks = at_peak.any(axis=1)
    first = None
    if ticks.any():
        k = int(np.argmax(ticks))
        first = {"t_s": round(float(logs["t"][late][k]), 3),
                 "joints": (np.flatnonzero(at_peak[k]) + 1).tolist()}
    error = np.abs(logs["f_est"] - logs["f_true"])
    start = np.abs(logs["tau_motor"][~late]) >= 0.999 * peak
    return {"saturated_tick_fraction": round(float(ticks.mean()), 4),
            "start_ticks_at_peak": int(start.any(axis=1).sum()),
            "saturated_tick_fraction_per_joint": np.round(at_peak.mean(axis=0), 3).tolist(),
            "first_at_peak_after_start": first,
            "max_force_error_N": round(float(error[:, :3].max()), 2),
            "max_moment_error_Nm": round(float(error[:, 3:].max()), 3)}


def _arm(robot: str) -> dict:
    out = {"model": model_check(robot)}
    for name, (what, *case) in CASES.items():
        log.info("identified_saturation: %s, %s", robot, what)
        out[name] = {"case": what, **run_case(robot, *case)}
    return out


STUDIES = {robot: (lambda robot=robot: _arm(robot)) for robot in ARMS}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """The arms ``studies`` into ``out/identified_saturation.json``."""
    from controller.errors import InvalidParameter

    if seed is not None:
        raise InvalidParameter("study identified_saturation runs seed 0 (the six-axis "
                               "protocol's): it takes no --seed")
    header = {"seconds": SECONDS, "start_left_out_s": START_S, "seed": 0,
              "model_error_seed": 0, "protocol": "estimation6"}
    return run_named_studies(out, studies, tuple(STUDIES), lambda n: STUDIES[n](), FILENAME, header)


__all__ = ["CASES", "STUDIES", "inertia_against_nominal", "model_check", "run_case", "run_study"]
