"""The names a user chooses among, each list and each default defined once.

Light on purpose (no imports): the CLI builds its argument choices from it
without loading MuJoCo or pinocchio. What each name stands for lives beside
its use: ``app.rendering.RENDERINGS``, ``app.simulation.Simulation`` (the
force sources) and ``app.observer_model.load_observer_model`` (the recipes).
"""

#: How the admittance is rendered (``app.rendering``): the paper's
#: structure (eqs. 19, 28) or the compensated one.
RENDERING_NAMES = ("paper", "compensated")
#: The rendering a loop uses unless told otherwise: the paper's experiments
#: reproduce the paper's controller.
DEFAULT_RENDERING = "paper"

#: Where the admittance reads the wrench f_e: the momentum observer, the
#: wrist F/T sensor, or the plant's ground truth.
FORCE_SOURCES = ("observer", "sensor", "truth")
DEFAULT_FORCE_SOURCE = "observer"
#: The force sources a stability envelope is swept for (``vdc-lab sweep
#: envelope --force-source``): the ground truth has no sensor path to measure.
ENVELOPE_FORCE_SOURCES = ("observer", "sensor")

#: The observer's model recipes (``app.observer_model``): ``"nominal_inertia"``,
#: the nominal rigid-body model with the friction identified against it (the
#: paper's section 5.1: dynamics from the vendor, friction identified), and
#: ``"identified"``, inertia and friction identified together.
OBSERVER_RECIPES = ("nominal_inertia", "identified")
#: The recipe with the smaller errors on the realistic plant: on the six-axis
#: interaction (``vdc-lab experiment estimation6``, every arm), on Table 2's
#: protocol (``vdc-lab experiment estimation --observer-recipe``) and against
#: the eq. 8 models (``vdc-lab study friction_baseline``); docs/experiments/estimation.md.
DEFAULT_OBSERVER_RECIPE = "identified"

#: The control laws a loop can run (``app.controllers``): the paper's VDC,
#: the same VDC without its flexible-joint layer (eqs. 38-41), and three
#: baselines a lab would otherwise run on a torque-controlled arm.
CONTROLLER_NAMES = ("vdc", "vdc_rigid", "torque_feedback_impedance", "position_admittance",
                    "operational_space_impedance")
#: The law a loop runs unless told otherwise: the paper's.
DEFAULT_CONTROLLER = "vdc"

#: The stiffness adaptations ``vdc-lab soak --kf-law`` can run (``app.soak.KF_LAWS``):
#: the default gains' deflection term behind its dead zone, and the law before
#: it (eq. 40's velocity term plus the deflection term without dead zone).
KF_LAWS = ("dead_zone", "eq40")
DEFAULT_KF_LAW = "dead_zone"

#: The law and rendering the dashboard (``vdc-lab``) opens on: those whose
#: measured frequency response is closest to what the sliders say, within
#: their envelope (``app.experiments.rendering_match``; docs/dashboard.md,
#: "Defaults"). The experiments keep the paper's (``DEFAULT_RENDERING``).
DASHBOARD_CONTROLLER = "vdc"
DASHBOARD_RENDERING = "compensated"


def dashboard_rendering(robot: str) -> str:
    """The rendering the dashboard opens on for ``robot``: ``DASHBOARD_RENDERING``
    on the Gen3, where it was measured closest to the sliders; the experiments'
    ``DEFAULT_RENDERING`` on any other arm, where that was not measured (and the
    compensated rendering trips the stability watch on the FR3 at rest: docs/robots.md)."""
    return DASHBOARD_RENDERING if robot == "gen3" else DEFAULT_RENDERING

#: The sizes of ``vdc-lab compare`` (``app.compare.GRIDS``): seconds for tests,
#: a quick one for a loaded machine, the docs page's, and the experiments' own
#: lengths with more seeds.
COMPARE_GRIDS = ("tiny", "quick", "docs", "full")
DEFAULT_COMPARE_GRID = "docs"

__all__ = ["COMPARE_GRIDS", "CONTROLLER_NAMES", "DASHBOARD_CONTROLLER", "DASHBOARD_RENDERING", "dashboard_rendering", "DEFAULT_COMPARE_GRID", "DEFAULT_CONTROLLER", "DEFAULT_KF_LAW", "KF_LAWS", "DEFAULT_FORCE_SOURCE", "DEFAULT_OBSERVER_RECIPE", "DEFAULT_RENDERING", "ENVELOPE_FORCE_SOURCES",
           "FORCE_SOURCES", "OBSERVER_RECIPES", "RENDERING_NAMES"]
