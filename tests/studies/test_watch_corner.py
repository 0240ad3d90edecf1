"""The corner measurement behind the y refusal: y alone on the section 5.3 path, either side of it."""

from __future__ import annotations

import pytest

from studies import watch_corner


@pytest.mark.slow
def test_on_the_path_y_alone_at_0_2_s_rings_and_fires_the_watch_where_0_19_s_stays_quiet(monkeypatch):
    # Plant seed 1 (the one whose limit cycle grows), D_d 200 N s/m, K_d = 0, x and z at 0.05 s.
    monkeypatch.setattr(watch_corner, "PATH_S", 7.0)
    low = (0.05 * 200.0, 200.0, 0.0)
    runs = {lb: watch_corner.run_node(low, (low, (lb * 200.0, 200.0, 0.0)), seed=1)
            for lb in (0.19, 0.2)}
    assert runs[0.2]["firings"] > 0 and runs[0.2]["band_rms_max_mm_s"] > 10.0, runs[0.2]
    assert runs[0.19]["firings"] == 0 and runs[0.19]["band_rms_max_mm_s"] < 5.0, runs[0.19]
