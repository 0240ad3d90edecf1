"""The preset menu names the preset the admittance widgets hold, from the start."""

from __future__ import annotations

from app.dashboard import load_presets
from app.dashboard.presets import CUSTOM, matching_preset
from tests.test_dashboard import TABLE1, enter
from tests.test_dashboard import stepped as dash  # noqa: F401  (a fresh dashboard for this module)

D_X = "D_d x [N s/m]"


def test_the_preset_a_set_of_parameters_matches_is_found_and_others_are_none():
    presets = load_presets()
    for preset in presets:
        assert matching_preset(presets, preset.params).name == preset.name
    table1 = next(p for p in presets if p.name == TABLE1)
    assert matching_preset(presets, table1.params.replace(D_d=[251.0, 250.0, 125.0])) is None
    # Same translation, other orientation mode: the compliant-orientation preset, not Table 1.
    compliant = matching_preset(presets, table1.params.replace(orientation="compliant"))
    assert compliant is not None and compliant.name != TABLE1


def test_at_start_the_preset_menu_names_the_preset_the_sliders_hold(dash):
    dash, loop = dash
    assert matching_preset(dash.presets, loop.snapshot().admittance).name == TABLE1
    assert dash.fields["preset"].handle.value == TABLE1
    assert dash.fields["preset"].good == TABLE1
    note = next(p.note for p in dash.presets if p.name == TABLE1)
    assert note and dash.admittance.preset_note.content == note


def test_a_hand_edit_off_every_preset_reads_custom_and_back_on_one_names_it(dash):
    dash, loop = dash
    enter(dash, D_X, 260.0)
    assert dash.fields["preset"].handle.value == CUSTOM
    assert dash.admittance.preset_note.content == ""
    enter(dash, D_X, 250.0)
    assert dash.fields["preset"].handle.value == TABLE1


def test_after_a_reset_behind_the_dashboards_back_the_menu_names_the_preset_again(dash):
    dash, loop = dash
    adm = loop.snapshot().admittance
    loop.set_admittance(adm.replace(K_d=[10.0, 0.0, 0.0]))
    loop.run_ticks(5)
    dash.update_plots()
    assert dash.fields["preset"].handle.value == CUSTOM
    loop.set_admittance(adm)
    loop.run_ticks(5)
    dash.update_plots()
    assert dash.fields["preset"].handle.value == TABLE1
