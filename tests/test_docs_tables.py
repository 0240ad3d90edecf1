"""The docs' result tables: rendered from the committed summaries, with clear errors otherwise."""

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import vdc_tables  # noqa: E402


def _used_tables() -> set[tuple[str, str]]:
    used = set()
    for page in (ROOT / "docs").rglob("*.md"):
        if "_build" in page.parts:
            continue
        for name, variant in re.findall(r"```\{vdc-table\} (\S+)\n(?:\s*:variant: (\S+)\n)?",
                                        page.read_text()):
            used.add((name, variant or "paper"))
    return used


def test_every_table_a_docs_page_names_renders_from_the_committed_summaries():
    used = _used_tables()
    assert ("table2", "paper") in used and ("table3-spread", "compensated") in used
    for name, variant in used:
        lines, files, command = vdc_tables.render_table(name, variant)
        assert lines[0].startswith("|"), name
        assert all((ROOT / f).is_file() for f in files)
        assert command.startswith(("uv run vdc-lab ", "uv run python -m benchmarks.",
                                       "uv run python -m studies.")), command


def test_the_table2_rows_are_the_estimation_summary_s_figures():
    import json
    est = json.loads((ROOT / "static/report/estimation/summary.json").read_text())["axes"]
    lines, _, _ = vdc_tables.render_table("table2")
    rms = next(line for line in lines if line.startswith("| RMS % of peak (ours)"))
    assert [float(x) for x in re.findall(r"(\d+\.\d+) %", rms)] == [
        round(est[a]["vs_truth"]["rms_error_pct"], 2) for a in ("x", "y", "z", "rx")]


def test_an_unknown_table_or_variant_is_refused_with_the_known_names():
    with pytest.raises(KeyError, match="table2"):
        vdc_tables.render_table("table4")
    with pytest.raises(KeyError, match="compensated"):
        vdc_tables.render_table("table3-spread", "ideal")


def test_a_missing_summary_names_the_command_that_writes_it(tmp_path, monkeypatch):
    monkeypatch.setattr(vdc_tables, "ROOT", tmp_path)
    with pytest.raises(FileNotFoundError, match="uv run vdc-lab experiment contact --duration 60"):
        vdc_tables.render_table("long-contact")


def test_a_table_on_another_observer_recipe_than_the_default_says_so_and_how_to_re_run_it():
    import vdc_recipe_note as notes
    from app.choices import DEFAULT_OBSERVER_RECIPE, OBSERVER_RECIPES

    other = next(r for r in OBSERVER_RECIPES if r != DEFAULT_OBSERVER_RECIPE)
    note = notes.recipe_note("drag", [{"observer_recipe": other}], "uv run vdc-lab X")
    assert other in note[-1] and "`uv run vdc-lab X`" in note[-1]
    assert notes.recipe_note("table2", [{"observer": {"recipe": DEFAULT_OBSERVER_RECIPE}}],
                             "c") == []
    # Observer-fed and written before the recipe was recorded: the default of its day.
    unrecorded = notes.recipe_note("kf-soak", [{}], "c")
    assert (unrecorded == []) == (DEFAULT_OBSERVER_RECIPE == notes.RECIPE_BEFORE_RECORD)
    # A table of runs without the observer says nothing about a recipe.
    assert notes.recipe_note("robots", [{}], "c") == []


def test_the_tables_that_read_the_observer_fed_summaries_are_known_tables():
    import vdc_recipe_note as notes

    assert notes.OBSERVER_FED <= set(vdc_tables.TABLES)
