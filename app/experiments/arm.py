"""Which arm an experiment runs on, and what it runs there with.

The Gen3 runs with the observer model identified on it
(``assets/observer_model.json``, ``vdc-lab identify``). Another arm's observer
runs the nominal model of its description (``controller.nominal_observer_model``).
Each arm's loop refuses a set outside its own measured admittance envelope
(``assets/envelope[_NAME]*.json``, ``vdc-lab sweep envelope --robot NAME``);
an arm without one for the rendering has no envelope check, so a set outside
what it can render is not refused beforehand. Every summary records which
(:func:`arm_summary`).
"""

from __future__ import annotations

import logging

from controller.errors import RefusedCommand
from controller.robot import DEFAULT_ROBOT, ROBOTS, load_robot

log = logging.getLogger(__name__)

#: The experiments that run on any arm of ``ROBOTS``.
EXPERIMENTS_ON_ANY_ARM = ("drag", "contact", "frf")
_ESTIMATION = ("it grades the observer's identified friction and inertial model, identified on "
               f"the {DEFAULT_ROBOT} only ('vdc-lab identify')")
#: The experiments that run the Gen3 only, and why.
SINGLE_ARM_EXPERIMENTS = {
    "estimation": _ESTIMATION,
    "estimation6": _ESTIMATION,
    "all": "it runs estimation and estimation6, and report.md sets every result beside the "
           f"paper's {DEFAULT_ROBOT} tables",
    "report": f"report.md sets the summaries beside the paper's {DEFAULT_ROBOT} tables",
}


def check_experiment_robot(name: str, robot: str) -> str:
    """``robot`` if experiment ``name`` runs on it; ``RefusedCommand`` naming why not."""
    load_robot(robot)  # an unknown name: InvalidParameter listing the robots
    if robot == DEFAULT_ROBOT or name in EXPERIMENTS_ON_ANY_ARM:
        return robot
    reason = SINGLE_ARM_EXPERIMENTS.get(name, f"it runs the {DEFAULT_ROBOT} only")
    raise RefusedCommand(f"--robot {robot}: 'vdc-lab experiment {name}' runs the {DEFAULT_ROBOT} "
                         f"only ({reason}); the experiments that run any arm are "
                         f"{', '.join(EXPERIMENTS_ON_ANY_ARM)}")


def observer_model_for(robot: str):
    """The observer model an experiment on ``robot`` reads: the identified one
    on the Gen3, None (the description's nominal model, which ``Simulation``
    builds) on another arm."""
    if robot != DEFAULT_ROBOT:
        return None
    from app.observer_model import load_observer_model

    return load_observer_model()


def arm_summary(robot: str, experiment: str) -> dict:
    """The summary's record of the arm: its name, observer model and envelope check
    (of the paper's rendering fed by the observer, ``app.envelope_assets``).

    Also logs, for another arm than the Gen3, which of them it runs with.
    """
    from app.envelope_assets import envelope_asset_name, measured_envelope

    if robot not in ROBOTS:
        load_robot(robot)
    if measured_envelope(robot=robot) is not None:
        envelope = (f"measured (assets/{envelope_asset_name(robot=robot)}, vdc-lab sweep envelope"
                    f"{'' if robot == DEFAULT_ROBOT else ' --robot ' + robot}): sets outside it "
                    "are refused")
    else:
        envelope = (f"skipped: no measured envelope for the {robot} (vdc-lab sweep envelope "
                    f"--robot {robot}); no set is refused beforehand")
    if robot == DEFAULT_ROBOT:
        return {"robot": robot,
                "observer_model": "identified (assets/observer_model.json, vdc-lab identify)",
                "envelope": envelope}
    log.info("%s on the %s: nominal observer model; envelope %s", experiment, robot, envelope)
    return {"robot": robot,
            "observer_model": (f"nominal, from assets/robots/{robot}.json (no identified model "
                               f"for the {robot}: vdc-lab identify runs the {DEFAULT_ROBOT} only)"),
            "envelope": envelope}


__all__ = ["EXPERIMENTS_ON_ANY_ARM", "SINGLE_ARM_EXPERIMENTS", "arm_summary",
           "check_experiment_robot", "observer_model_for"]
