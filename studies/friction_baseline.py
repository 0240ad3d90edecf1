"""The identified observer model against the eq. 8 models it replaces, per robot.

``vdc-lab study friction_baseline`` (one study per Monte Carlo robot,
``robot_0`` .. ``robot_4``: ``estimation6.MODEL_ERROR_SEEDS``, each its own
inertia, k_f and friction): each robot is identified on its own
(``run_identification``, ``IDENTIFY_S``; the shipped
``assets/observer_model.json`` for the robot of ``assets/plant.json``), and on
the held-out six-axis interaction (``app.experiments.estimation6``: the
multisine wrench of seed ``seed`` on all axes while moving, which no
identification saw) one closed loop, fed by the ground truth so that every
observer sees the same motion, drives one momentum observer per model
(``MODELS``):

* ``shipped``: what the simulation loads by default from what
  ``vdc-lab identify`` writes (``DEFAULT_OBSERVER_RECIPE``,
  ``DEFAULT_FRICTION_MODEL``: the load class where the selection kept ``mu``,
  eq. 8 elsewhere);
* ``other_recipe``: the other recipe of ``OBSERVER_RECIPES``, the same
  friction class;
* ``eq8_identified``: the eq. 8 class of the same identification and recipe
  (the friction classes compared);
* ``eq8_before``: the eq. 8 class of the same identification in recipe
  ``BEFORE_RECIPE``: the observer's model before the load class and before
  the identified recipe became the default (the same eq. 8 fit), the model
  the shipped one replaces;
* ``eq8_nominal``: eq. 8 with the robot description's link friction
  (``link_viscous``, ``link_coulomb``) on the nominal URDF, no identification;
* ``no_friction``: the nominal URDF without friction (``JointFriction.zero``,
  the observer's default when given no friction).

Recorded per model: RMS error per axis as % of the peak, and their mean.
``quick`` runs every robot at the slow test's scale (a 12 s identification, a
6 s interaction).
"""

from __future__ import annotations

import json
import logging

import numpy as np

from app.choices import DEFAULT_OBSERVER_RECIPE, OBSERVER_RECIPES
from app.experiments import estimation6
from app.observer_model import (DEFAULT_FRICTION_MODEL, DEFAULT_MODEL_PATH,
                                observer_model_from_document)
from controller.errors import InvalidParameter

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

FILENAME = "friction_baseline.json"
#: Excitation of each robot's identification [s] (``vdc-lab identify``'s default).
IDENTIFY_S = 60.0
#: The held-out interaction [s] (``estimation6``'s protocol).
DURATION_S = estimation6.DURATION_S
#: The observer models compared (see the module docstring), in table order.
MODELS = ("shipped", "other_recipe", "eq8_identified", "eq8_before", "eq8_nominal",
          "no_friction")
#: The recipe of the observer's model before the load class (``eq8_before``): the default then.
BEFORE_RECIPE = "nominal_inertia"


def _document(params, shipped_seed: int, identify_s: float) -> dict:
    """The robot's observer-model document: the shipped one, or identified now."""
    if params.model_error.seed == shipped_seed and identify_s == IDENTIFY_S:
        return json.loads(DEFAULT_MODEL_PATH.read_text())
    from app.identification import run_identification

    return run_identification(identify_s, seed=0, plant_parameters=params).document


def observer_models(doc: dict) -> dict:
    """``MODELS`` by name: (ArmModel, JointFriction) each, from ``doc`` and the
    robot description only (nothing here reads the plant)."""
    from controller.model import nominal_arm_model
    from controller.observer import JointFriction
    from controller.robot import load_robot

    other = next(r for r in OBSERVER_RECIPES if r != DEFAULT_OBSERVER_RECIPE)
    robot = load_robot(doc.get("robot", "gen3"))
    nominal = nominal_arm_model(robot.name)
    return {
        "shipped": observer_model_from_document(doc, DEFAULT_OBSERVER_RECIPE,
                                                DEFAULT_FRICTION_MODEL),
        "other_recipe": observer_model_from_document(doc, other, DEFAULT_FRICTION_MODEL),
        "eq8_identified": observer_model_from_document(doc, DEFAULT_OBSERVER_RECIPE, "eq8"),
        "eq8_before": observer_model_from_document(doc, BEFORE_RECIPE, "eq8"),
        "eq8_nominal": (nominal, JointFriction(np.array(robot.link_viscous),
                                               np.array(robot.link_coulomb))),
        "no_friction": (nominal, JointFriction.zero(nominal.nv)),
    }


def held_out_errors(params, models: dict, seed: int = 0,
                    duration: float = DURATION_S) -> dict:
    """RMS error per axis [% of the peak] of one observer per ``models`` entry
    on the six-axis interaction, the loop closed on the ground truth."""
    from app.simulation import Simulation, SimulationConfig
    from controller.observer import MomentumObserver

    first = next(iter(models.values()))
    sim = Simulation(SimulationConfig(plant=params,
                                      admittance=estimation6.interaction_admittance(),
                                      force_source="truth", scenario="trajectory"),
                     observer_model=first)
    observers = {}
    for name, (arm, friction) in models.items():
        obs = MomentumObserver(arm, sim.observer.params, friction)
        obs.reset(sim.meas.q, sim.meas.dq)
        observers[name] = obs
    wrench = estimation6.Multisine.random(seed, duration)
    n = int(round(duration / sim.plant.dt))
    err = {name: np.zeros((n, 6)) for name in models}
    t0 = sim.meas.t
    for k in range(n):
        meas = sim.step(wrench.value(sim.meas.t - t0))
        tau = meas.tau_t - sim.torque_offset
        for name, obs in observers.items():
            obs.update(meas.q, meas.dq, tau)
            err[name][k] = obs.wrench(meas.q) - meas.f_ext_true
    peaks = np.array(estimation6.PEAKS)
    out = {}
    for name, e in err.items():
        pct = 100.0 * np.sqrt(np.mean(e ** 2, axis=0)) / peaks
        out[name] = {"mean": round(float(pct.mean()), 3),
                     **{a: round(float(v), 3) for a, v in zip(estimation6.AXES, pct)}}
    return out


def robot(model_error_seed: int, seed: int = 0, identify_s: float = IDENTIFY_S,
          duration: float = DURATION_S) -> dict:
    """One robot (see the module docstring)."""
    from app.experiments.common import plant_parameters

    base = plant_parameters(seed)
    params = plant_parameters(seed, model_error_seed)
    doc = _document(params, base.model_error.seed, identify_s)
    load = {r: doc[k]["load"] for r, k in (("nominal_inertia", "friction_nominal_inertia"),
                                           ("identified", "friction"))}
    out = {"identify_s": identify_s, "duration_s": duration,
           "load_joints": [j + 1 for j, mu in enumerate(load[DEFAULT_OBSERVER_RECIPE]) if mu > 0],
           "errors_pct": held_out_errors(params, observer_models(doc), seed, duration)}
    log.info("friction_baseline robot %d: %s", model_error_seed, out)
    return out


#: The test's scale (``tests/test_friction_model.py``): each robot's identification [s]
#: and the interaction [s].
QUICK_IDENTIFY_S = 12.0
QUICK_S = 6.0


def quick(seed: int = 0) -> dict:
    """Every robot at the test's scale (``QUICK_IDENTIFY_S``, ``QUICK_S``)."""
    return {f"robot_{r}": robot(r, seed, QUICK_IDENTIFY_S, QUICK_S)
            for r in estimation6.MODEL_ERROR_SEEDS}


#: The studies by name (``--only``): one per robot at ``vdc-lab identify``'s scale, in
#: the order they run, and ``quick``, every robot at the test's.
STUDIES = {**{f"robot_{r}": (lambda seed, r=r: robot(r, seed))
              for r in estimation6.MODEL_ERROR_SEEDS}, "quick": quick}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """Run ``studies`` on interaction seed ``seed`` (default 0); writes
    ``out/friction_baseline.json`` after each robot (keeping the robots already there)."""
    seed = 0 if seed is None else seed
    header = {"seed": seed, "recipe": DEFAULT_OBSERVER_RECIPE, "before_recipe": BEFORE_RECIPE,
              "friction_model": DEFAULT_FRICTION_MODEL, "models": list(MODELS),
              "peaks": dict(zip(estimation6.AXES, estimation6.PEAKS))}
    unknown = sorted(set(studies) - set(STUDIES))
    if unknown:
        raise InvalidParameter(f"unknown studies {unknown}; choose from {tuple(STUDIES)}")
    results = {}
    for name in studies:  # written after each robot (one takes tens of minutes)
        results = run_named_studies(out, (name,), tuple(STUDIES),
                                    lambda name: STUDIES[name](seed), FILENAME, header)
    return results
