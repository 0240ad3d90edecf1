"""The Stability envelope folder of the dashboard, over the real control loop.

The loop's envelope is made in the test (``tests/synthetic_envelope.py``),
not read from the generated ``assets/envelope.json``: what is shown, not
what a sweep found, is tested here.

The loop is not started (commands apply at once, deterministic); a
slider edit is entered with ``Widgets.choose``, not a handle assignment
(``tests/test_dashboard.py``'s docstring says why).  The map is drawn on the panel's own thread, so the tests wait
for it.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from app.dashboard import Dashboard
from app.dashboard.envelope_image import CURRENT_COLOUR, REFUSED_COLOUR
from app.dashboard.envelope_panel import EnvelopePanel, LatestOnly
from app.runtime.loop import ControlLoop
from tests.synthetic_envelope import loops_use, synthetic_envelope
from tests.test_dashboard import enter, wait_for


@pytest.fixture(scope="module")
def dash():
    with loops_use(synthetic_envelope()):
        loop = ControlLoop()
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    wait_for(lambda: dash.envelope.renders >= 1, what="the first map")
    yield dash
    dash.stop()


def marked(dash, lambda_b, lambda_a):
    """The colour the map sent shows at (M_d/D_d, K_d/D_d) on its current slice."""
    panel = dash.envelope
    image = panel.slice_image(panel.view.slice.index)
    return tuple(int(c) for c in panel.rgb[image.pixel(lambda_b, lambda_a)])


def test_the_map_shows_the_loops_admittance_and_follows_a_posted_change(dash):
    panel, loop = dash.envelope, dash.loop
    assert loop.envelope.source == "tests/synthetic_envelope.py" and panel.image is not None
    assert panel.view.point == (125.0, 0.1, 0.0)
    assert marked(dash, 0.1, 0.0) == CURRENT_COLOUR
    assert "inside the envelope" in panel.note.content
    # The publisher passing the same admittance asks for no new map.
    requests = panel.requests
    for _ in range(3):
        dash.update_plots()
    assert panel.requests == requests
    enter(dash, "K_d z [N/m]", 250.0)  # K_d/D_d = 2 1/s
    assert loop.snapshot().admittance.K_d[2] == 250.0, "K_d z posted"
    dash.update_plots()
    wait_for(lambda: panel.view is not None and panel.view.point == (125.0, 0.1, 2.0),
             what="the map of the new admittance")
    assert marked(dash, 0.1, 2.0) == CURRENT_COLOUR
    assert marked(dash, 0.1, 0.0) != CURRENT_COLOUR
    assert "K_d/D_d = 2 1/s" in panel.note.content
    enter(dash, "K_d z [N/m]", 0.0)
    assert loop.snapshot().admittance.K_d[2] == 0.0, "K_d z back to 0"
    dash.update_plots()


def test_a_refused_slider_value_shows_the_envelopes_reason_and_the_old_admittance_stays(dash):
    panel, loop = dash.envelope, dash.loop
    before = loop.snapshot().admittance
    refused = before.replace(M_d=[*before.M_d[:2], 37.5])  # M_d/D_d = 0.3 s on z
    reason = loop.envelope.verdict(refused).reason
    assert reason.startswith("M_d/D_d = 0.3 s on z:")
    field = dash.fields["M_d z [kg]"]
    dash.widgets.choose("M_d z [kg]", 37.5)
    wait_for(lambda: reason in panel.note.content, what="the envelope's reason under the map")
    assert "Refused" in panel.note.content
    assert reason in dash.status.content
    assert field.good == 12.5 and field.handle.value == 12.5, "the slider keeps 12.5"
    loop.run_ticks(5)
    after = loop.snapshot().admittance
    np.testing.assert_array_equal(after.M_d, before.M_d)
    assert loop.snapshot().fault is None
    wait_for(lambda: panel.view.refused is not None, what="the refused point on the map")
    assert marked(dash, 0.3, 0.0) == REFUSED_COLOUR
    assert marked(dash, 0.1, 0.0) == CURRENT_COLOUR


def test_a_value_refused_by_another_rule_leaves_the_envelope_note_alone(dash):
    panel = dash.envelope
    before = panel.requests
    dash.widgets.choose("D_d x [N s/m]", 10.0)  # x: hand-set limit D_d >= 50
    wait_for(lambda: "D_d x [N s/m]: refused" in dash.status.content, what="the refusal")
    assert panel.requests == before


def test_without_an_envelope_the_folder_says_the_hand_set_limits_apply(dash):
    panel = EnvelopePanel(dash.server.gui, None, dash.loop.snapshot().admittance)
    assert not panel.image.visible and "No measured envelope" in panel.note.content
    panel.show(dash.loop.snapshot().admittance)  # nothing to draw, no error
    panel.stop()


def test_the_drawing_thread_runs_the_newest_job_and_drops_those_it_overtook():
    ran, gate, started = [], threading.Event(), threading.Event()

    def first():
        started.set()
        gate.wait(10.0)
        ran.append("first")

    worker = LatestOnly("test-latest")
    worker.submit(first)
    assert started.wait(10.0)
    worker.submit(lambda: ran.append("second"))
    worker.submit(lambda: ran.append("third"))
    gate.set()
    wait_for(lambda: len(ran) == 2, what="the newest job")
    worker.stop()
    assert ran == ["first", "third"]
