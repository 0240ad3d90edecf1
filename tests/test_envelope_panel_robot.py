"""The dashboard's Stability envelope folder shows the arm's own map, or says the arm has none."""

from __future__ import annotations

import pytest

from app.dashboard import Dashboard
from app.envelope_assets import measured_envelope
from app.runtime.loop import ControlLoop, LoopConfig
from app.simulation import SimulationConfig
from tests.test_dashboard import wait_for


@pytest.mark.parametrize("robot", ["ur5", "fr3"])
def test_the_envelope_folder_is_the_arms_own(robot):
    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(robot=robot)))
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    try:
        panel = dash.envelope
        # its map, not the Gen3's
        assert loop.envelope is measured_envelope(robot=robot) is not None
        assert loop.envelope is not measured_envelope()
        wait_for(lambda: panel.renders >= 1, what=f"the {robot}'s map")
        assert panel.image.visible
    finally:
        dash.stop()


def test_the_envelope_folder_says_so_where_the_arm_has_no_map_for_the_rendering():
    # The UR5's map is of the paper's rendering; the compensated one has none.
    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(robot="ur5", rendering="compensated")))
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    try:
        panel = dash.envelope
        assert loop.envelope is None and not panel.image.visible
        assert "No measured envelope of" in panel.note.content and "ur5" in panel.note.content
    finally:
        dash.stop()
