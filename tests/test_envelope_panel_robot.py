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
        if robot == "ur5":  # its map, not the Gen3's
            assert loop.envelope is measured_envelope(robot="ur5") is not None
            assert loop.envelope is not measured_envelope()
            wait_for(lambda: panel.renders >= 1, what="the UR5's map")
            assert panel.image.visible
        else:  # the FR3's sweep admitted no node: no map installed, and the folder says so
            assert loop.envelope is None and not panel.image.visible
            assert "No measured envelope of vdc on the fr3 covers z" in panel.note.content
    finally:
        dash.stop()
