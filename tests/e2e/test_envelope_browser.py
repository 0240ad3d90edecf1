"""The stability-envelope map in a real browser (Debian's chromium, playwright).

One page: the map image is on it; a refused M_d typed into the slider's box
shows the envelope's reason under the map, and the loop keeps its old
admittance and keeps running.  The loop's envelope is made in the test
(``tests/synthetic_envelope.py``), not read from a generated sweep file.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.e2e.test_browser import (TEST_SCALE, TEST_VIEWPORT, live_session, open_page,
                                    slider_number_input, start_app, wait_until)
from tests.synthetic_envelope import loops_use, synthetic_envelope
from app.dashboard.envelope_panel import MAP_SIZE


def _app_with_the_synthetic_envelope():
    with loops_use(synthetic_envelope()):
        return start_app()


@pytest.fixture()
def live(browser):
    """``test_browser.live_session`` with the synthetic envelope in the loop."""
    yield from live_session(browser, _app_with_the_synthetic_envelope)


def page_images(page) -> list[list[int]]:
    """(natural width, height) of every loaded image on the page."""
    return page.evaluate("() => Array.from(document.images).filter(i => i.complete)"
                         ".map(i => [i.naturalWidth, i.naturalHeight])")


def test_the_map_is_on_the_page_and_a_refused_value_shows_the_envelopes_reason(live):
    loop, dash, browser = live
    page = open_page(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
    page.get_by_text("Measured envelope, z axis").first.wait_for()
    assert loop.envelope.source == "tests/synthetic_envelope.py"
    wait_until(lambda: list(MAP_SIZE) in page_images(page), what="the map image to load")

    loop.resume()
    before = loop.snapshot().admittance
    refused = before.replace(M_d=[*before.M_d[:2], 37.5])
    reason = loop.envelope.verdict(refused).reason
    assert reason.startswith("M_d/D_d = 0.3 s on z:")
    box = slider_number_input(page, "M_d z [kg]")
    box.fill("37.5")
    # Under the map (the status line and the notification say it too).
    page.get_by_text(f"(the old admittance stays): {reason}").first.wait_for()
    wait_until(lambda: box.input_value() == "12.5", what="the box to show the kept 12.5")
    t = loop.snapshot().t
    wait_until(lambda: loop.snapshot().t > t + 0.1, what="the loop to keep running")
    snap = loop.snapshot()
    np.testing.assert_array_equal(snap.admittance.M_d, before.M_d)
    assert snap.fault is None and loop.running
