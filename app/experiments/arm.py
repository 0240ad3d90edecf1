"""Which arm an experiment runs on, and what it runs there with.

Every arm runs with the observer model identified on it
(``app.observer_model.observer_model_path``: ``assets/observer_model.json``
for the Gen3, ``assets/observer_models/NAME.json`` for another arm, each
written by ``vdc-lab identify --robot NAME``). Each arm's loop refuses a set
outside its own measured admittance envelope (``assets/envelope[_NAME]*.json``,
``vdc-lab sweep envelope --robot NAME``); an arm without one for the rendering
has no envelope check, so a set outside what it can render is not refused
beforehand. Every summary records which
(:func:`arm_summary`).
"""

from __future__ import annotations

import logging

from app.choices import DEFAULT_OBSERVER_RECIPE
from controller.robot import DEFAULT_ROBOT, load_robot

log = logging.getLogger(__name__)

#: The experiments that run on any arm of ``ROBOTS`` (all of them).
EXPERIMENTS_ON_ANY_ARM = ("estimation", "drag", "contact", "frf", "estimation6", "all", "report")


def check_experiment_robot(name: str, robot: str) -> str:
    """``robot`` if experiment ``name`` runs on it (an unknown robot:
    ``InvalidParameter`` listing the robots)."""
    load_robot(robot)
    return robot


def observer_model_for(robot: str, recipe: str = DEFAULT_OBSERVER_RECIPE):
    """The observer model an experiment on ``robot`` reads: the one identified
    on that arm (``vdc-lab identify --robot NAME``), in ``recipe``
    (``app.choices.OBSERVER_RECIPES``; an unknown one: ``InvalidParameter``)."""
    from app.observer_model import load_observer_model

    return load_observer_model(recipe=recipe, robot=load_robot(robot).name)


def arm_summary(robot: str, experiment: str,
                recipe: str | None = DEFAULT_OBSERVER_RECIPE) -> dict:
    """The summary's record of the arm: its name, observer model and its recipe
    (``observer_recipe``; ``recipe`` None for an experiment that runs every
    recipe, which it records itself), and envelope check (of the paper's
    rendering fed by the observer, ``app.envelope_assets``).

    Also logs, for another arm than the Gen3, which of them it runs with.
    """
    from app.envelope_assets import envelope_asset_name, measured_envelope
    from app.observer_model import observer_model_path
    from app.paths import ASSETS_DIR

    name = load_robot(robot).name
    path = observer_model_path(name).relative_to(ASSETS_DIR).as_posix()
    command = "vdc-lab identify" + ("" if name == DEFAULT_ROBOT else f" --robot {name}")
    model = f"identified (assets/{path}, {command})"
    if measured_envelope(robot=name) is not None:
        envelope = (f"measured (assets/{envelope_asset_name(robot=name)}, vdc-lab sweep envelope"
                    f"{'' if name == DEFAULT_ROBOT else ' --robot ' + name}): sets outside it "
                    "are refused")
    else:
        envelope = (f"skipped: no measured envelope for the {name} (vdc-lab sweep envelope "
                    f"--robot {name}); no set is refused beforehand")
        log.info("%s on the %s: envelope check skipped (none measured)", experiment, name)
    recorded = {} if recipe is None else {"observer_model": f"{model}, recipe {recipe}",
                                          "observer_recipe": recipe}
    return {"robot": name, "observer_model": model, **recorded, "envelope": envelope}


__all__ = ["EXPERIMENTS_ON_ANY_ARM", "arm_summary",
           "check_experiment_robot", "observer_model_for"]
