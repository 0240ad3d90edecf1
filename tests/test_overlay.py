"""Replay overlay: two recordings (two admittances) on the same axes."""

from __future__ import annotations

import numpy as np
import pytest

from app.dashboard.overlay import QUANTITIES, overlay_curves
from app.runtime.loop import ControlLoop
from app.runtime.recording import load_log
from app.simulation import table1_admittance
from controller.errors import InvalidParameter


def pulled_recording(d_y: float, seconds: float) -> bytes:
    """``seconds`` of the loop pulled 4 cm toward +y, with D_d y = ``d_y``."""
    import dataclasses

    loop = ControlLoop()
    adm = table1_admittance()
    loop.set_admittance(dataclasses.replace(adm, D_d=np.array([250.0, d_y, 125.0])))
    loop.run_ticks(100)
    loop.set_drag_target(loop.snapshot().tool_position + [0.0, 0.04, 0.0])
    loop.run_ticks(int(seconds * 1000))
    return loop.record(seconds)


@pytest.fixture(scope="module")
def logs():
    return load_log(pulled_recording(250.0, 1.0), "soft"), load_log(pulled_recording(1000.0, 0.8), "damped")


def test_two_recordings_share_a_time_axis_from_their_starts_and_b_is_interpolated_at_a_s_ticks(logs):
    a, b = logs
    t, ya, yb = overlay_curves(a, b, "y [m]")
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.8, abs=1e-3)  # the span both cover
    rows = np.searchsorted(a.t - a.start, t)
    np.testing.assert_array_equal(ya, a.fields["x"][rows, 1])
    # B's own ticks fall on A's (both 1 ms): the interpolation returns B's samples.
    np.testing.assert_allclose(yb, b.fields["x"][rows, 1], atol=1e-12)
    # The more damped admittance yields less to the same pull.
    assert (yb[-1] - yb[0]) < 0.7 * (ya[-1] - ya[0])


def test_a_quantity_a_log_lacks_or_an_unknown_one_is_refused(logs):
    a, b = logs
    with pytest.raises(InvalidParameter, match="overlay quantity must be one of"):
        overlay_curves(a, b, "speed")
    bare = load_log(_npz(t=a.t, q=a.fields["q"]), "bare")
    with pytest.raises(InvalidParameter, match="log bare has no 'f_est' field"):
        overlay_curves(a, bare, "f_est z [N]")
    assert "f_est z [N]" in QUANTITIES


def _npz(**arrays) -> bytes:
    import io

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def test_the_replay_folder_overlays_a_second_log_and_refuses_a_bad_one(logs):
    from app.dashboard.replay import ReplayApp

    a, b = logs
    app = ReplayApp(a, port=0, meshes=False)
    try:
        overlay = app.replayer.overlay
        with pytest.raises(InvalidParameter):
            overlay.open(b"not an npz", "junk")
        assert overlay.second is None
        overlay.open(_npz(**b.fields), "damped.npz")
        t, ya, yb = overlay_curves(a, b, "x [m]")
        data = overlay.plot.data
        np.testing.assert_array_equal(data[0], t)
        np.testing.assert_array_equal(data[1], ya)
        np.testing.assert_array_equal(data[2], yb)
        assert [s["label"] for s in overlay.plot.series][1:] == ["A soft", "B damped.npz"]
        app.widgets.choose("overlay_quantity", "y [m]")  # not a handle assignment (test_dashboard)
        assert app.widgets["overlay_quantity"].good == "y [m]", app.widgets.recent_error()
        np.testing.assert_array_equal(overlay.plot.data[2], overlay_curves(a, b, "y [m]")[2])
        assert "Replay overlay: A vs B" in app._exportable_plots()
    finally:
        app.stop()
