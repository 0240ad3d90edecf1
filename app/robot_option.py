"""``--robot NAME`` on the ``vdc-lab`` commands: which arm a command runs on.

Every command that takes the option honours it or refuses a robot other
than the Gen3 with a message (``app.cli_options``' rule: no option given is
ignored). :data:`ROBOT_COMMANDS` says which commands run any arm, ``experiment``
runs any arm for every experiment (``app.experiments.arm``); the rest run the
Gen3 alone for the reason given in :data:`SINGLE_ARM_COMMANDS`.
"""

from __future__ import annotations

import argparse

from controller.errors import RefusedCommand
from controller.robot import DEFAULT_ROBOT, ROBOTS

from app.experiments.arm import check_experiment_robot

#: Commands that run any arm of ``controller.robot.ROBOTS``.
ROBOT_COMMANDS = ("serve", "soak", "info", "compare", "identify", "bench")
#: The ``vdc-lab sweep`` kinds that run any arm (the others map the Gen3's spread).
SWEEPS_ON_ANY_ARM = ("envelope",)
#: Commands that take ``--robot`` but run the Gen3 only, and why.
SINGLE_ARM_COMMANDS = {
    "sweep": "the Monte Carlo and throughput sweeps run the Gen3's experiments",
}


def add_robot_arg(p: argparse.ArgumentParser) -> None:
    """Add ``--robot NAME`` (choices ``ROBOTS``, default the Gen3) to ``p``."""
    p.add_argument("--robot", choices=ROBOTS, default=DEFAULT_ROBOT,
                   help=f"the arm (assets/robots/NAME.json; default {DEFAULT_ROBOT}; any arm on: "
                   f"{_ANY_ARM})")


_ANY_ARM = ", ".join(ROBOT_COMMANDS + ("experiment", f"sweep {'/'.join(SWEEPS_ON_ANY_ARM)}"))


def check_robot(command: str, robot: str, experiment: str | None = None,
                sweep: str | None = None) -> str:
    """``robot`` if ``command`` (for ``experiment``, that experiment; for
    ``sweep``, that kind of sweep) runs it; ``RefusedCommand`` naming why not otherwise."""
    if command == "experiment":
        return check_experiment_robot(experiment or "", robot)
    if robot == DEFAULT_ROBOT or command in ROBOT_COMMANDS or (
            command == "sweep" and sweep in SWEEPS_ON_ANY_ARM):
        return robot
    reason = SINGLE_ARM_COMMANDS.get(command, "it runs the Gen3 only")
    raise RefusedCommand(f"--robot {robot}: 'vdc-lab {command}' runs the {DEFAULT_ROBOT} only "
                         f"({reason}); the commands that run any arm are {_ANY_ARM}")


__all__ = ["SINGLE_ARM_COMMANDS", "ROBOT_COMMANDS", "SWEEPS_ON_ANY_ARM", "add_robot_arg",
           "check_robot"]
