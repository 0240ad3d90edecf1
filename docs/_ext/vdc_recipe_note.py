"""The note under a generated table whose observer-fed runs used another recipe than the default.

A summary records the observer's recipe (``app.choices.OBSERVER_RECIPES``)
as ``observer_recipe`` (``app.experiments.arm.arm_summary``, ``vdc-lab soak
--json``), ``observer.recipe`` (Table 2's summary) or ``recipe`` (the friction
studies). A summary of an observer-fed run written before the recipe was
recorded ran the default of its day, ``RECIPE_BEFORE_RECORD``: the tables in
``OBSERVER_FED`` read such summaries. A table any of whose summaries ran
another recipe than ``DEFAULT_OBSERVER_RECIPE`` gets a visible note saying
which, and the command that re-runs it, so that no table reads as on the
default when it is not.
"""

from __future__ import annotations

from app.choices import DEFAULT_OBSERVER_RECIPE, OBSERVER_RECIPES

#: The default recipe before summaries recorded it (every summary without a record ran it).
RECIPE_BEFORE_RECORD = "nominal_inertia"

#: The tables whose summaries come from runs with the momentum observer in the
#: loop or under measurement (the observer feeds the admittance, or its
#: estimate is what the table grades). ``estimation6`` runs every recipe and
#: names each row's; tables of plant-only, sensor-fed or truth-fed runs and of
#: benchmarks are not here.
OBSERVER_FED = frozenset({
    "table2", "drag", "table3", "table3-spread", "long-contact",
    "frf-bands", "frf-fits", "frf-held", "frf-force-read", "frf-given-force", "rendering-match",
    "montecarlo-contact", "montecarlo-estimation", "envelope",
    "robot-fr3-table2", "robot-ur5-table2", "robot-fr3-long-contact", "robot-ur5-long-contact",
    "robot-fr3-frf", "robot-ur5-frf",
    "kf-soak", "watch-soak", "watch-soak-stops",
    "sensing-friction-table2", "sensing-friction-six-axis", "sensing-wrench-filter",
    "static-friction-table2", "static-friction-six-axis",
    "friction-baseline", "friction-baseline-quick", "friction-models", "friction-held-out",
    "observer-friction",
    "comparison", "comparison-ur5", "comparison-frf", "comparison-frf-ur5",
    "comparison-claim", "comparison-claim-ur5", "comparison-laws", "comparison-laws-ur5",
})


def recorded_recipe(summary) -> str | None:
    """The recipe ``summary`` records, or None if it records none."""
    if not isinstance(summary, dict):
        return None
    observer = summary.get("observer")
    for value in (summary.get("observer_recipe"),
                  observer.get("recipe") if isinstance(observer, dict) else None,
                  summary.get("recipe")):
        if isinstance(value, str) and value in OBSERVER_RECIPES:
            return value
    return None


def recipe_note(name: str, summaries: list, command: str) -> list[str]:
    """The Markdown lines of table ``name``'s note (none if every run is on the default)."""
    recipes = {recorded_recipe(s) for s in summaries}
    if name in OBSERVER_FED:
        recipes = {RECIPE_BEFORE_RECORD if r is None else r for r in recipes}
    others = sorted(r for r in recipes if r is not None and r != DEFAULT_OBSERVER_RECIPE)
    if not others:
        return []
    when = ", before the default changed" if others == [RECIPE_BEFORE_RECORD] else ""
    return ["", f"**Not on the default observer recipe:** run on the {' and '.join(others)} "
            f"recipe{when} (the default is {DEFAULT_OBSERVER_RECIPE}); re-run with: "
            f"`{command}`."]


__all__ = ["OBSERVER_FED", "RECIPE_BEFORE_RECORD", "recipe_note", "recorded_recipe"]
