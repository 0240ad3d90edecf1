"""The observer's identified model on disk: ``assets/observer_model.json``.

``vdc-lab identify`` (``app.identification``) writes it with
``save_observer_model``; the simulation, the experiments and the dashboard
read it with ``load_observer_model``. The observer never sees the plant's
true parameters, only this file.

File format (``FORMAT``), all arrays per joint 1..n:

* ``robot``: the arm it was identified on (``controller.robot.ROBOTS``;
  absent: the Gen3). Each arm's file: ``observer_model_path``.

* ``friction``: ``viscous`` [N m s/rad], ``coulomb`` [N m],
  ``smoothing_velocity`` [rad/s], ``load`` [-] (``controller.observer.JointFriction``,
  the load-dependent Coulomb level ``coulomb + load |tau_t|``), fitted jointly
  with the inertial parameters (recipe ``"identified"``).
* ``friction_nominal_inertia``: the same, fitted on the torque left over by
  the nominal rigid-body model (recipe ``"nominal_inertia"``: section 5.1 of the paper
  takes the dynamics from the vendor and identifies the friction only).
* ``friction_eq8``, ``friction_nominal_inertia_eq8``, ``inertial_parameters_eq8``:
  the same fits with the eq. 8 class (``load`` zero), for comparison
  (``friction_model="eq8"``).
* ``held_out_validation``: residual RMS per joint [N m] of each class and
  recipe on an excitation no fit saw.
* ``inertial_parameters``: 7 rows of pinocchio's 10 dynamic parameters of
  each joint body, ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz,
  I_zz]`` in the joint frame, inertia about the joint origin
  [kg, kg m, kg m^2] (joint 7 carries the bracelet and the gripper).
* ``nominal_inertial_parameters``: the same for the nominal URDF.
* ``fit``: residual RMS per joint [N m] with the identified and with the
  nominal model (no friction), regressor rank, physical consistency per body
  (pseudo-inertia positive definite: the fit keeps every body physical by
  construction, and the ``"identified"`` recipe refuses a file whose bodies
  are not), and the friction structure selection.
* ``validation``: gravity torque error against the plant's truth at random
  poses [N m] (reporting only).
* ``provenance``: the command, seed, duration, plant settings and
  excitation that produced the file (no date, so reruns are byte-identical).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from app.choices import DEFAULT_OBSERVER_RECIPE, OBSERVER_RECIPES
from app.paths import asset_path
from controller.errors import InvalidParameter
from controller.identification import check_physical, model_with_parameters
from controller.model import ArmModel, nominal_arm_model
from controller.observer import FRICTION_MODELS, JointFriction
from controller.validation import choice

FORMAT = "vdc-lab observer model 1"
DEFAULT_MODEL_PATH = asset_path("observer_model.json")
#: The model identified on the ideal plant (``assets/plant_ideal.json``).
IDEAL_MODEL_PATH = asset_path("observer_model_ideal.json")
#: Folder of the observer models identified on the other arms.
OTHER_ARMS_DIR = "observer_models"


def observer_model_path(robot: str = "gen3") -> Path:
    """Where ``vdc-lab identify --robot NAME`` writes the arm's observer model:
    ``assets/observer_model.json`` for the Gen3, ``assets/observer_models/NAME.json``
    for another arm."""
    from controller.robot import DEFAULT_ROBOT, load_robot

    name = load_robot(robot).name
    return DEFAULT_MODEL_PATH if name == DEFAULT_ROBOT else asset_path(
        f"{OTHER_ARMS_DIR}/{name}.json")


#: Order of pinocchio's 10 dynamic parameters in ``inertial_parameters``.
PARAMETER_ORDER = ("m", "m*cx", "m*cy", "m*cz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def save_observer_model(result, path: str | Path | None = None) -> Path:
    """Write ``result.document`` (a JSON-ready dict, e.g. an ``IdentificationResult``'s)
    as JSON, one line per list of numbers (default ``assets/observer_model.json``)."""
    path = Path(path) if path is not None else DEFAULT_MODEL_PATH
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_dumps(_rounded(result.document)) + "\n")
    return path


def _dumps(obj: Any, indent: str = "") -> str:
    """JSON with one line per list of numbers (readable, diff-friendly)."""
    inner = indent + "  "
    if isinstance(obj, dict):
        items = [f"{inner}{json.dumps(k)}: {_dumps(v, inner)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(obj, list) and any(isinstance(v, (list, dict)) for v in obj):
        return "[\n" + ",\n".join(inner + _dumps(v, inner) for v in obj) + "\n" + indent + "]"
    return json.dumps(obj)


def _rounded(obj: Any) -> Any:
    # 12 significant digits: stable text across platforms, far below the
    # identification's own uncertainty.
    if isinstance(obj, float):
        return float(f"{obj:.12g}")
    if isinstance(obj, dict):
        return {k: _rounded(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_rounded(v) for v in obj]
    return obj


#: The friction model class the observer uses unless told otherwise.
DEFAULT_FRICTION_MODEL = "load"


def load_observer_model(path: str | Path | None = None,
                        recipe: str = DEFAULT_OBSERVER_RECIPE,
                        friction_model: str = DEFAULT_FRICTION_MODEL,
                        robot: str = "gen3",
                        ) -> tuple[ArmModel, JointFriction]:
    """The observer's model (ArmModel, JointFriction) for one recipe and friction class.

    Args:
        path: JSON written by ``vdc-lab identify``; ``observer_model_path(robot)``
            by default.
        recipe: ``"identified"``: identified inertia and friction;
            ``"nominal_inertia"``: the nominal URDF and the friction fitted against it
            (``app.choices.OBSERVER_RECIPES``).
        friction_model: ``"load"`` (the Coulomb level grows with ``|tau_t|``)
            or ``"eq8"`` (``controller.observer.FRICTION_MODELS``); a file
            written before the load class has only eq. 8 and gives it for both.

    Raises:
        InvalidParameter: an unknown recipe or friction model, the file is missing,
            malformed or of another format, or (recipe ``"identified"``) a body's
            identified inertial parameters are not physical (pseudo-inertia not
            positive definite: ``controller.identification.check_physical``).
    """
    choice(recipe, "observer recipe", OBSERVER_RECIPES)
    choice(friction_model, "friction model", FRICTION_MODELS)
    path = Path(path) if path is not None else observer_model_path(robot)
    how = "vdc-lab identify" + ("" if robot == "gen3" else f" --robot {robot}")
    try:
        doc = json.loads(path.read_text())
    except OSError as exc:
        raise InvalidParameter(
            f"cannot read the observer model {path}: {exc} (run `{how}`)"
        ) from exc
    except json.JSONDecodeError as exc:
        raise InvalidParameter(f"{path} is not valid JSON: {exc}") from exc
    return observer_model_from_document(doc, recipe, friction_model, source=str(path),
                                        robot=robot)


def observer_model_from_document(doc: dict, recipe: str = DEFAULT_OBSERVER_RECIPE,
                                 friction_model: str = DEFAULT_FRICTION_MODEL,
                                 source: str = "the document",
                                 robot: str | None = None) -> tuple[ArmModel, JointFriction]:
    """``load_observer_model`` for a document already read (``IdentificationResult.document``);
    ``robot`` None: the arm the document names."""
    choice(recipe, "observer recipe", OBSERVER_RECIPES)
    choice(friction_model, "friction model", FRICTION_MODELS)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InvalidParameter(f"{source} is not a '{FORMAT}' file")
    own = doc.get("robot", "gen3")
    if robot is not None and own != robot:
        raise InvalidParameter(f"{source} was identified on the {own}, not the {robot} "
                               f"(run `vdc-lab identify --robot {robot}`)")
    nominal = nominal_arm_model(own)
    suffix = "_eq8" if friction_model == "eq8" and "friction_eq8" in doc else ""
    try:
        if recipe == "nominal_inertia":
            return nominal, JointFriction.from_dict(
                doc["friction_nominal_inertia" + suffix])
        friction = JointFriction.from_dict(doc["friction" + suffix])
        pi = np.asarray(doc["inertial_parameters" + suffix], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise InvalidParameter(
            f"{source}: malformed observer model for recipe {recipe!r}: {exc} "
            "(re-run `vdc-lab identify`)") from exc
    if pi.shape == (nominal.nv, 10) and np.all(np.isfinite(pi)):
        # A non-physical body (pseudo-inertia not positive definite) can make M(q)
        # indefinite, and the observer then feeds back a self-excited loop.
        names = [f"joint {i}'s body ({nominal.model.names[i]})" for i in range(1, nominal.nv + 1)]
        try:
            check_physical(pi, names, what=f"{source}: the identified inertial parameters"
                           + (" (eq. 8 fit)" if suffix else ""))
        except InvalidParameter as exc:
            raise InvalidParameter(
                f"{exc}. Re-run `vdc-lab identify{'' if own == 'gen3' else ' --robot ' + own}` "
                "(its fit keeps every body physical) or use the nominal_inertia recipe") from exc
    return model_with_parameters(nominal, pi), friction


__all__ = ["DEFAULT_FRICTION_MODEL", "DEFAULT_MODEL_PATH", "IDEAL_MODEL_PATH",
           "FORMAT", "PARAMETER_ORDER", "load_observer_model",
           "observer_model_from_document", "observer_model_path", "save_observer_model"]
