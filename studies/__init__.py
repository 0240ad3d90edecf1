"""Lab studies: the measurements behind the docs' explanations (``vdc-lab study KIND``).

Not part of the wheel, which holds ``app/`` and ``controller/`` only: run
from a source checkout, ``uv run vdc-lab study KIND --out DIR``. ``KINDS``
registers each kind; each kind's module names its studies in a ``STUDIES``
dict (``--only`` picks among them; an unknown name is refused with the list).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from controller.errors import InvalidParameter


@dataclass(frozen=True)
class StudyKind:
    """One kind of ``vdc-lab study``.

    Attributes:
        summary: what it measures (the CLI's help).
        run: ``run(out, only, seed) -> dict``; ``only`` None runs all the
            kind's studies, ``seed`` None each study's default.
    """

    summary: str
    run: Callable[[str, "tuple[str, ...] | None", "int | None"], dict]


def _sensing(out, only, seed):
    from .sensing_study import STUDIES, run_study

    return run_study(out, tuple(STUDIES) if only is None else only, seed=seed)


def _robustness(out, only, seed):
    from .robustness_study import STUDIES, run_study

    return run_study(out, tuple(STUDIES) if only is None else only, seed=seed)


def _rendering(out, only, seed):
    from .rendering_study import STUDIES, run_study

    return run_study(out, tuple(STUDIES) if only is None else only, seed=seed)


def _statics(out, only, seed):
    from .statics_study import STUDIES, run_study

    return run_study(out, tuple(STUDIES) if only is None else only, seed=seed)


def _controllers(out, only, seed):
    from .controllers_study import STUDIES, run_study

    return run_study(out, tuple(STUDIES) if only is None else only, seed=seed)


def _watch(out, only, seed):
    from .watch_study import STUDIES, run_study

    return run_study(out, tuple(STUDIES) if only is None else only, seed=seed)


def _arms(out, only, seed):
    from .arms_study import STUDIES, run_study

    return run_study(out, tuple(STUDIES) if only is None else only, seed=seed)


def _saturation(out, only, seed):
    if only is not None or seed is not None:
        raise InvalidParameter("study saturation reads a report folder: it takes no --only "
                               "or --seed")
    from .saturation_report import run

    return run(out)


#: Every kind of study by name (``vdc-lab study NAME``).
KINDS = {
    "sensing": StudyKind("what realistic sensing does to the loop (--out: the folder for "
                         "sensing_study.json)", _sensing),
    "saturation": StudyKind("what the torque limits did to each run of an experiment report "
                            "(--out: the report folder to read)", _saturation),
    "robustness": StudyKind("less friction, stiffer joints, Monte Carlo robot 3, the "
                            "observer's friction (seed default: robot 3 for "
                            "robot_oscillation, else 0)", _robustness),
    "rendering": StudyKind("the compensated rendering's changes taken back one at a time",
                           _rendering),
    "statics": StudyKind("the constant push over robots and friction (seed default: robot 1 "
                         "for friction)", _statics),
    "controllers": StudyKind("the baselines' tuning grid and their statics with and without "
                             "static friction (docs/controllers.md)", _controllers),
    "arms": StudyKind("the constant push and the hold on every shipped arm (gen3, fr3, ur5; "
                      "docs/robots.md)", _arms),
    "watch": StudyKind("the stability watch on every node the envelope refuses and on the "
                       "presets (seed default: the sweep's seeds 0 and 1)", _watch),
}


def run_kind(kind: str, out: str, only=None, seed: int | None = None) -> dict:
    """Run the studies ``only`` (default all) of ``kind`` into ``out``."""
    if kind not in KINDS:
        raise InvalidParameter(f"unknown study kind {kind!r}; choose from {tuple(KINDS)}")
    return KINDS[kind].run(out, None if only is None else tuple(only), seed)


__all__ = ["KINDS", "StudyKind", "run_kind"]
