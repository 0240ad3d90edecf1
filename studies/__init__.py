"""Lab studies: the measurements behind the docs' explanations (``vdc-lab study KIND``).

Not part of the wheel, which holds ``app/`` and ``controller/`` only: run
from a source checkout, ``uv run vdc-lab study KIND --out DIR``. ``KINDS``
registers each kind; each kind's module names its studies in a ``STUDIES``
dict (``--only`` picks among them; an unknown name is refused with the list).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from controller.errors import InvalidParameter


@dataclass(frozen=True)
class StudyKind:
    """One kind of ``vdc-lab study``.

    Attributes:
        summary: what it measures (the CLI's help).
        module: the module of this package that runs it. A study module holds
            ``STUDIES`` (its studies by name) and ``run_study(out, only, seed=)``;
            a report reader (``reads_report``) holds ``run(out)``.
        reads_report: the kind reads an existing report folder and takes no
            ``--only`` or ``--seed``.
    """

    summary: str
    module: str
    reads_report: bool = False

    def run(self, out: str, only: "tuple[str, ...] | None", seed: "int | None") -> dict:
        """Run the kind's studies ``only`` (None: all) into ``out``; ``seed`` None
        gives each study its default."""
        module = importlib.import_module(f"{__name__}.{self.module}")
        if self.reads_report:
            if only is not None or seed is not None:
                raise InvalidParameter("this study reads a report folder: it takes no --only "
                                       "or --seed")
            return module.run(out)
        return module.run_study(out, tuple(module.STUDIES) if only is None else only, seed=seed)


#: Every kind of study by name (``vdc-lab study NAME``).
KINDS = {
    "sensing": StudyKind("what realistic sensing does to the loop (--out: the folder for "
                         "sensing_study.json)", "sensing_study"),
    "saturation": StudyKind("what the torque limits did to each run of an experiment report "
                            "(--out: the report folder to read)", "saturation_report",
                            reads_report=True),
    "robustness": StudyKind("less friction, stiffer joints, Monte Carlo robot 3, the "
                            "observer's friction (seed default: robot 3 for "
                            "robot_oscillation, else 0)", "robustness_study"),
    "rendering": StudyKind("the compensated rendering's changes taken back one at a time",
                           "rendering_study"),
    "statics": StudyKind("the constant push over robots and friction (seed default: robot 1 "
                         "for friction)", "statics_study"),
    "controllers": StudyKind("the baselines' tuning grid, their statics with and without "
                             "static friction, and what is left without it "
                             "(docs/controllers.md)", "controllers_study"),
    "arms": StudyKind("the constant push and the hold on every shipped arm (gen3, fr3, ur5; "
                      "docs/robots.md)", "arms_study"),
    "saturation_cause": StudyKind("why a motor saturates at the envelope sweep's section 5.3 z "
                                  "point: the FR3 and the Gen3, one change at a time "
                                  "(docs/robots/fr3.md)", "saturation_cause"),
    "torque_feedback_saturation": StudyKind("why the torque-feedback impedance saturates on "
                                            "every envelope node: one change at a time "
                                            "(docs/controllers.md)", "torque_feedback_saturation"),
    "contact_growth": StudyKind("why the UR5's sensor-fed 60 s contact chatter grows: one change "
                                "at a time (docs/robots/ur5.md)", "contact_growth"),
    "identified_saturation": StudyKind("why the six-axis estimation saturates with the identified "
                                       "observer recipe: the Gen3, the FR3 and the UR5, one change "
                                       "at a time (docs/robots/fr3.md)", "identified_saturation"),
    "identified_prior": StudyKind("the identified recipe's prior weight sigma_tau swept on the "
                                  "Gen3, the FR3 and the UR5: held-out residual, inertia against "
                                  "the URDF, saturation (docs/experiments/estimation.md)",
                                  "identified_prior"),
    "friction": StudyKind("the observer's friction class, eq. 8 against the load-dependent one, "
                          "on Table 2 and the six-axis interaction over five robots, each "
                          "identified on its own", "friction_study"),
    "friction_baseline": StudyKind("the observer with the identified model against eq. 8 with "
                                   "the description's friction, eq. 8 as identified and no "
                                   "friction, on the held-out six-axis interaction over five "
                                   "robots, each identified on its own (one study per robot)",
                                   "friction_baseline"),
    "watch": StudyKind("the stability watch on every node the envelope refuses and on the "
                       "presets (seed default: the sweep's seeds 0 and 1)", "watch_study"),
    "watch_factors": StudyKind("the soak's stability-watch firings run again from a copy of the "
                               "loop, one factor of its use removed at a time (seed default 0)",
                               "watch_factors"),
    "watch_modes": StudyKind("what oscillates at each of the soak's stability-watch firings: the "
                             "joints against their soft limits, the mode, its growth, and the "
                             "run left alone with and without the soft limits (seed default 0)",
                             "watch_modes"),
    "watch_corner": StudyKind("z admittances near the z map's nodes at M_d/D_d 0.125-0.2 s, K_d 0 "
                              "and 200 N/m, on the section 5.3 path with the soak's soft x/y "
                              "(seed default 0)", "watch_corner"),
    "watch_corner_soak": StudyKind("the soak's first watch firings run again from a copy of the "
                                   "loop with z's or y's M_d/D_d capped (seed default 0)",
                                   "watch_corner_soak"),
    "stop_windup": StudyKind("the admittance at joint 6's soft stop with a biased force at rest, "
                             "and a push away, with and without its hold "
                             "(controller.limit_anti_windup)", "stop_windup"),
    "soak_path_firings": StudyKind("seed 1's soak firings on the path: the soak around the first, "
                                   "and each firing's admittance on the path from home",
                                   "soak_path_firings"),
    "acceleration_cutoff": StudyKind("Table 2 and the drag with the measured tool acceleration's "
                                     "low-pass (eq. 19's inertia shaping) at lower cut-offs "
                                     "(seed default 0)", "acceleration_cutoff"),
}


def run_kind(kind: str, out: str, only=None, seed: int | None = None) -> dict:
    """Run the studies ``only`` (default all) of ``kind`` into ``out``."""
    if kind not in KINDS:
        raise InvalidParameter(f"unknown study kind {kind!r}; choose from {tuple(KINDS)}")
    return KINDS[kind].run(out, None if only is None else tuple(only), seed)


__all__ = ["KINDS", "StudyKind", "run_kind"]
