"""The dashboard against the real control loop, without a browser.

Gizmo drags are fed through viser's own message dispatch (the code a
websocket message from a browser runs, guard included:
``dispatch_client_message``), so the phase handling, the pose update and
the callback ordering are viser's.  A user's edit of a widget is entered
with ``Widgets.choose``, which applies it (or refuses it) on the test's
thread and returns when it is done, not with a handle assignment
(``handle.value = v``): viser runs that one's callback later and without a
client, the path of the dashboard's own echoes (``app.dashboard.widgets``),
and made while the last edit's callback is still running it is put back to
that edit's value.  A browser's edits through the widgets' callbacks are the
websocket tests' (``tests/e2e/test_hostile_input.py``).  The
loop is driven tick by tick with ``run_ticks`` where the physics is checked
(deterministic in simulated time), and runs on its own thread where the
test is that bad input does not stop it.
"""

from __future__ import annotations

import io
import logging
import threading
import time

import numpy as np
import pytest
from viser import _messages as msg

from app.dashboard import (
    ARROW_OFFSET,
    DEFAULT_ARROW_SCALE,
    PARAMETER_SPECS,
    Dashboard,
    load_presets,
    parameter_value,
    warn_if_public,
)
from app.runtime.loop import ControlLoop
from app.dashboard import SUPPORTED_VISER, UnsupportedViser, check_viser_version
from app.dashboard._viser_guard import dispatch_client_message
from app.dashboard.meshes import anchor_links, load_visuals
from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter
from tests.held_setter import hold_after_posting, waits_for_the_widgets_lock

TABLE1 = "Table 1: free drag"
SECTION53 = "Section 5.3: stiff in x-y, compliant in z"
PULL = np.array([0.0, 0.05, 0.0])  # gizmo offset from the tool [m]
CLIENT = 7  # a client id, as viser would number a browser tab


def wait_for(condition, timeout=120.0, what="condition"):
    """Poll until ``condition()`` holds (viser runs callbacks on its own thread);
    ``timeout`` [s] only bounds a failure (a loaded machine can be slow)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for {what}")


def send(dash: Dashboard, message) -> None:
    """Dispatch a client message exactly as viser does for one from a websocket."""
    dispatch_client_message(dash.server, CLIENT, message)


def drag_to(dash: Dashboard, position) -> None:
    send(dash, msg.TransformControlsDragStartMessage(name="/drag"))
    send(dash, msg.TransformControlsUpdateMessage(
        name="/drag", wxyz=(1.0, 0.0, 0.0, 0.0), position=tuple(float(v) for v in position)))


def release(dash: Dashboard) -> None:
    send(dash, msg.TransformControlsDragEndMessage(name="/drag"))


def enter(dash: Dashboard, key: str, value) -> None:
    """A user's edit of widget ``key`` that the dashboard accepts (module docstring)."""
    dash.widgets.choose(key, value)
    assert dash.fields[key].good == value, dash.widgets.recent_error()


def spec(label_start: str):
    return next(s for s in PARAMETER_SPECS if s.label.startswith(label_start))


def drag_experiment(dash: Dashboard, loop: ControlLoop, ticks: int = 600) -> dict:
    """Hold the gizmo 5 cm from the tool along +y for ``ticks`` ms; then release."""
    loop.run_ticks(300)  # settle at home
    p0 = loop.snapshot().tool_position.copy()
    drag_to(dash, p0 + PULL)
    loop.run_ticks(ticks // 2)
    dash.publish(loop.snapshot())
    arrows_mid = {k: h.points.copy() for k, h in dash.arrows.items()}
    loop.run_ticks(ticks - ticks // 2)
    snap = loop.snapshot()
    dash.publish(snap)
    arrows_end = {k: (h.points.copy(), h.visible) for k, h in dash.arrows.items()}
    history = loop.history(ticks / 1000.0 + 0.1)  # from 0.1 s before the pull, at rest
    release(dash)
    loop.run_ticks(600)  # the release ramp (0.3 s) and some
    after = loop.snapshot()
    dash.publish(after)
    return dict(p0=p0, snap=snap, history=history, arrows_mid=arrows_mid,
                arrows_end=arrows_end, after=after, gizmo_after=np.array(dash.gizmo.position))


@pytest.fixture(scope="module")
def stepped():
    """Dashboard over a loop that the test advances with run_ticks."""
    loop = ControlLoop()
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    yield dash, loop
    dash.stop()


@pytest.fixture(scope="module")
def drags(stepped):
    """The same pull with Table 1's damping and with four times that damping in y."""
    dash, loop = stepped
    enter(dash, "preset", TABLE1)
    soft_params = loop.snapshot().admittance
    soft = drag_experiment(dash, loop)
    loop.reset()
    loop.run_ticks(10)
    enter(dash, spec("D_d y").label, 1000.0)
    enter(dash, spec("M_d y").label, 100.0)
    loop.run_ticks(10)
    stiff_params = loop.snapshot().admittance
    stiff = drag_experiment(dash, loop)
    return dict(soft=soft, stiff=stiff, soft_params=soft_params, stiff_params=stiff_params)


def test_presets_file_holds_the_papers_parameter_sets():
    presets = {p.name: p.params for p in load_presets()}
    t1 = presets[TABLE1]
    np.testing.assert_allclose(t1.D_d, [250, 250, 125])
    np.testing.assert_allclose(t1.M_d, [25, 25, 12.5])
    np.testing.assert_allclose(t1.K_d, 0)
    np.testing.assert_allclose(t1.D_rot, 1.5)
    np.testing.assert_allclose(t1.M_rot, 0.15)
    # Table 1's derived rows, computed by the controller's own eq. (20).
    np.testing.assert_allclose(t1.Lambda_b, 0.1)
    np.testing.assert_allclose(t1.Lambda_c, [0.004, 0.004, 0.008])
    s53 = presets[SECTION53]
    np.testing.assert_allclose(s53.Lambda_a, [15, 15, 6], rtol=1e-12)
    np.testing.assert_allclose(s53.Lambda_b, 0.2, rtol=1e-12)
    np.testing.assert_allclose(s53.Lambda_c, [0.001, 0.001, 0.005], rtol=1e-12)
    rot = presets["Table 1: free drag, compliant orientation"].lambdas()[:, 3]
    np.testing.assert_allclose(rot, [0.0, 0.1, 2.0 / 3.0])  # Table 1, x rot.
    assert len(presets) >= 4
    for params in presets.values():
        for s in PARAMETER_SPECS:
            assert s.low <= parameter_value(params, s) <= s.high, s.label


def test_the_viser_guard_accepts_the_installed_viser_and_refuses_others_naming_the_range():
    import viser

    assert check_viser_version() == viser.__version__
    assert SUPPORTED_VISER[0] <= tuple(int(p) for p in viser.__version__.split(".")[:3]) < SUPPORTED_VISER[1]
    for version in ("1.0.9", "1.2.0", "2.0.0", "0.2.7"):
        with pytest.raises(UnsupportedViser, match=r"viser >= 1\.1\.0, < 1\.2\.0"):
            check_viser_version(version)
    check_viser_version("1.1.99")


def test_dashboard_binds_to_this_machine_by_default_and_warns_for_all_interfaces(stepped, caplog):
    dash, _ = stepped
    assert dash.server.get_host() == "127.0.0.1"
    assert dash.url == f"http://127.0.0.1:{dash.server.get_port()}"
    assert dash.server.get_port() > 0
    with caplog.at_level(logging.WARNING, logger="app.dashboard"):
        assert not warn_if_public("127.0.0.1")
        assert warn_if_public("0.0.0.0")
    assert any("all interfaces" in r.getMessage() for r in caplog.records)


def test_gen3_meshes_hang_on_the_published_links_and_the_fingertips_end_at_the_tool_point(stepped):
    _, loop = stepped
    meshes = load_visuals("gen3")
    assert {m.anchor for m in meshes} == set(anchor_links("gen3"))
    assert all(m.source.endswith(".dae") for m in meshes), "visual COLLADA meshes load"
    snap = loop.snapshot()
    T = np.asarray(snap.link_poses[anchor_links("gen3").index("bracelet_link")])
    tips = np.concatenate([m.vertices for m in meshes if "finger_tip" in m.name])
    world = tips @ T[:3, :3].T + T[:3, 3]
    # {E} is the fingertip end (controller.model): nothing of the fingers
    # reaches past it along the tool axis.
    reach = (world - snap.tool_position) @ np.asarray(snap.tool_rotation)[:, 2]
    assert abs(reach.max()) < 0.003
    # The collision STLs are the fallback, and they load too.
    assert len(load_visuals("gen3", prefer_visual=False)) >= 17


def test_dragging_the_gizmo_pulls_the_tool_toward_it(drags):
    soft = drags["soft"]
    moved = soft["snap"].tool_position - soft["p0"]
    assert moved[1] > 0.01, moved
    assert np.linalg.norm(moved[[0, 2]]) < 0.2 * moved[1], moved
    assert soft["snap"].dragging


def test_the_tool_yields_as_the_admittance_says_more_damping_moves_it_less(drags):
    soft, stiff = drags["soft"], drags["stiff"]
    np.testing.assert_allclose(drags["stiff_params"].D_d, [250, 1000, 125])
    dy_soft = soft["snap"].tool_position[1] - soft["p0"][1]
    dy_stiff = stiff["snap"].tool_position[1] - stiff["p0"][1]
    assert dy_stiff > 0.0
    # Ideal admittance with the 400 N/m drag spring: 2.9 cm against 0.9 cm.
    # The flexible arm also yields a few mm to the force step before the
    # controller reacts, which narrows the ratio; it stays well above 1.
    assert dy_soft > 1.5 * dy_stiff, (dy_soft, dy_stiff)
    # Eq. (18) along y with the plant's true external force: at the end of
    # the pull the tool moves at v = f / D_d (M_d a is small there).
    for case, params in ((soft, drags["soft_params"]), (stiff, drags["stiff_params"])):
        h = case["history"]
        t, y, f = h["t"], h["x"][:, 1], h["f_true"][:, 1]
        v_end = np.polyfit(t[-11:], y[-11:], 1)[0]  # [m/s] over the last 0.1 s
        f_end = f[-11:].mean()
        assert f_end > 5.0
        assert v_end == pytest.approx(f_end / params.D_d[1], rel=0.15), (v_end, f_end, params.D_d[1])


def test_arrows_end_at_the_tool_and_scale_with_the_wrenches(drags):
    soft = drags["soft"]
    snap = soft["snap"]
    for key, attr in (("est", "f_est"), ("true", "f_true"), ("human", "f_human")):
        points, visible = soft["arrows_end"][key]
        assert visible, key
        # The head is at {E}, shifted sideways by ARROW_OFFSET across the force.
        shift = points[0, 1] - snap.tool_position
        assert np.linalg.norm(shift) == pytest.approx(abs(ARROW_OFFSET[key]), abs=1e-6)
        assert abs(shift @ getattr(snap, attr)[:3]) < 1e-6
        np.testing.assert_allclose(points[0, 1] - points[0, 0],
                                   DEFAULT_ARROW_SCALE * getattr(snap, attr)[:3], atol=1e-5)
        assert not np.allclose(points, soft["arrows_mid"][key]), f"{key} arrow did not move"
    f_human = snap.f_human[:3]
    assert f_human[1] > 5.0 and np.linalg.norm(f_human[[0, 2]]) < 0.3 * f_human[1]
    assert not soft["arrows_end"]["sensor"][1], "the F/T arrow is off by default"


def test_on_release_the_force_ramps_to_zero_and_the_gizmo_returns_to_the_tool(drags):
    after = drags["soft"]["after"]
    assert not after.dragging
    np.testing.assert_allclose(after.f_human, 0.0, atol=1e-9)
    np.testing.assert_allclose(drags["soft"]["gizmo_after"], after.tool_position, atol=1e-6)


def test_a_preset_updates_the_controller_every_slider_and_the_lambdas(stepped, drags):
    dash, loop = stepped
    enter(dash, "preset", SECTION53)
    loop.run_ticks(10)
    adm = loop.snapshot().admittance
    np.testing.assert_allclose(adm.D_d, [1000, 1000, 200])
    np.testing.assert_allclose(adm.K_d, [15000, 15000, 1200])
    np.testing.assert_allclose(adm.M_d, [200, 200, 40])
    for s in PARAMETER_SPECS:
        assert dash.fields[s.label].handle.value == pytest.approx(parameter_value(adm, s)), s.label
    assert "| Λa [1/s] | 15 | 15 | 6 |" in dash.lambdas.content


def test_changes_made_behind_the_dashboard_show_in_its_sliders(stepped, drags):
    dash, loop = stepped
    adm = loop.snapshot().admittance
    changed = AdmittanceParameters(
        M_d=adm.M_d, D_d=np.array([1333.0, 1444.0, 222.0]), K_d=adm.K_d,
        M_rot=adm.M_rot, D_rot=adm.D_rot, K_rot=adm.K_rot)
    loop.set_admittance(changed)
    loop.set_force_source("truth")
    loop.run_ticks(10)
    dash.update_plots()
    assert dash.fields["D_d x [N s/m]"].handle.value == 1333.0
    assert dash.fields["D_d y [N s/m]"].handle.value == 1444.0
    assert dash.fields["force_source"].handle.value == "ground truth"
    assert dash.fields["preset"].handle.value == "(custom)"
    loop.set_force_source("observer")


def test_plots_show_the_loops_history(stepped, drags):
    dash, loop = stepped
    loop.run_ticks(200)
    dash.publish(loop.snapshot())
    dash.update_plots()
    h = loop.history(dash.plot_seconds)
    t, f_est, f_true = dash.plots["fy"].data
    np.testing.assert_allclose(t, h["t"])
    np.testing.assert_allclose(f_est, h["f_est"][:, 1])
    np.testing.assert_allclose(f_true, h["f_true"][:, 1])
    assert len(dash.plots["position"].data) == 7
    assert len(dash.plots["kf"].data) == 8
    # The live controller reports eq. 42's flow at every cutting point: one series each.
    from controller.vdc import power_flow_names

    names = [s["label"] for s in dash.plots["power"].series[1:]]
    assert names == list(power_flow_names(7)) == list(loop.snapshot().power_flows)
    assert "Hz" in dash.status.content and "p99" in dash.status.content


def test_record_returns_the_last_seconds_as_an_npz_file(stepped, drags):
    dash, loop = stepped
    loop.run_ticks(1200)
    enter(dash, "record_seconds", 1.0)
    name, content = dash.controls.recording()
    assert name.endswith("-1s.npz")
    data = np.load(io.BytesIO(content))
    assert len(data["t"]) == 1000
    np.testing.assert_allclose(np.diff(data["t"]), 1e-3, rtol=1e-6)


@pytest.fixture()
def running():
    loop = ControlLoop()
    loop.start()
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    yield dash, loop
    dash.stop()
    loop.stop()


BAD_SLIDER_VALUES = [
    ("D_d x", float("nan")), ("D_d y", float("inf")), ("K_d z", float("-inf")),
    ("D_d z", -5.0), ("D_d x", 0.0), ("M_d y", -1.0), ("K_d x", 1e9), ("D_rot", float("nan")),
]


def test_malformed_and_out_of_range_input_is_refused_visibly_and_the_loop_keeps_running(running):
    dash, loop = running
    wait_for(lambda: loop.snapshot().t > 0.05, what="the loop to tick")
    before = loop.snapshot().admittance
    t0 = loop.snapshot().t
    for start, bad in BAD_SLIDER_VALUES:
        field = dash.fields[spec(start).label]
        good = field.good
        dash.widgets.choose(spec(start).label, bad)
        assert field.good == good and field.handle.value == good, f"{start} took {bad}"
        # The status line is rewritten by the publisher (10 Hz): it may still
        # show the previous refusal for a moment.
        wait_for(lambda: "refused" in dash.status.content and spec(start).label in dash.status.content,
                 what=f"the status line to name the refused {start}")
    for key, bad in (("force_source", "plasma"), ("scenario", "<script>"),
                     ("obstacle_height", float("nan")), ("drag_stiffness", -3.0)):
        field = dash.fields[key]
        good = field.good
        dash.widgets.choose(key, bad)
        assert field.good == good and field.handle.value == good, f"{key} took {bad!r}"
    # A gizmo pose that is not a finite point is refused and releases the drag.
    send(dash, msg.TransformControlsDragStartMessage(name="/drag"))
    send(dash, msg.TransformControlsUpdateMessage(
        name="/drag", wxyz=(1.0, 0.0, 0.0, 0.0), position=(float("nan"), 0.0, 0.0)))
    assert "Drag refused" in dash.status.content
    assert np.all(np.isfinite(dash.gizmo.position))
    wait_for(lambda: loop.snapshot().t > t0 + 0.2, what="the loop to keep ticking")
    snap = loop.snapshot()
    assert loop.running and snap.fault is None and not snap.dragging
    for name in ("M_d", "D_d", "K_d", "M_rot", "D_rot", "K_rot"):
        np.testing.assert_array_equal(getattr(snap.admittance, name), getattr(before, name))


def test_an_edit_chosen_while_the_last_edit_is_still_being_applied_reaches_the_loop(
        running, monkeypatch):
    """The interleaving that undoes a handle assignment, for the tests' edits
    (``Widgets.choose``): the next value comes after the last edit reached the
    loop but before that edit's callback finished.  The callback is held there
    (its setter has posted) until the next edit waits for the widgets' lock.  A
    handle assignment made in that window is put back to 259 and lost."""
    dash, loop = running
    key = "D_d x [N s/m]"
    field = dash.fields[key]
    posted, go = hold_after_posting(field, 259.0, monkeypatch, 120.0)
    # The last edit, in a callback on viser's event loop as a browser's is (here
    # without a client: nothing else of this file's runs while it is held).
    field.handle.value = 259.0
    try:
        wait_for(lambda: loop.snapshot().admittance.D_d[0] == 259.0 and posted.is_set(),
                 what="D_d x = 259 to reach the loop")
        following = threading.Thread(target=dash.widgets.choose, args=(key, 250.0),
                                     name="the next edit")
        following.start()
        wait_for(lambda: waits_for_the_widgets_lock(following),
                 what="the next edit to wait for the last one's callback")
    finally:
        go.set()
    following.join(120.0)
    wait_for(lambda: loop.snapshot().admittance.D_d[0] == 250.0,
             what="D_d x = 250, chosen meanwhile, to reach the loop")
    assert field.good == 250.0 and field.handle.value == 250.0


def test_pause_single_step_resume_and_reset_buttons_drive_the_loop(stepped, drags):
    dash, loop = stepped
    loop.run_ticks(20)
    assert loop.snapshot().fault is None, loop.snapshot().fault
    dash.controls.toggle_pause()
    assert dash.pause_button.label == "Resume"
    t0 = loop.snapshot().t
    loop.run_ticks(200)
    assert loop.snapshot().t == t0, "paused: simulated time stands still"
    enter(dash, "steps", 20)
    dash.controls.single_step()
    loop.run_ticks(200)
    assert loop.snapshot().t == pytest.approx(t0 + 0.020, abs=1e-9)
    dash.controls.toggle_pause()
    assert dash.pause_button.label == "Pause"
    loop.run_ticks(200)
    assert loop.snapshot().t == pytest.approx(t0 + 0.220, abs=1e-9)
    dash.controls.reset()
    loop.run_ticks(10)
    # The logs restart with the reset (simulated time is the plant's to keep).
    assert len(loop.history(10.0)["t"]) <= 1
    dash.update_plots()
    adm = loop.snapshot().admittance
    for s in PARAMETER_SPECS:
        assert dash.fields[s.label].handle.value == pytest.approx(parameter_value(adm, s)), s.label


def test_the_damping_ratio_box_sets_d_d_and_follows_it_and_refuses_an_axis_without_spring(stepped, drags):
    dash, loop = stepped
    enter(dash, "K_d x [N/m]", 1000.0)
    enter(dash, "M_d x [kg]", 10.0)
    enter(dash, "D_d x [N s/m]", 200.0)
    loop.run_ticks(10)
    assert float(dash.fields["zeta_x"].handle.value) == pytest.approx(1.0, rel=1e-6)
    assert "| ζ [-] | 1 |" in dash.lambdas.content
    assert "| ω_n [rad/s] | 10 |" in dash.lambdas.content
    enter(dash, "zeta_x", "0.5")
    assert dash.fields["D_d x [N s/m]"].good == pytest.approx(100.0), "D_d x from ζ"
    loop.run_ticks(10)
    assert loop.snapshot().admittance.D_d[0] == 2 * 0.5 * np.sqrt(10.0 * 1000.0)
    assert dash.fields["D_d x [N s/m]"].handle.value == pytest.approx(100.0)
    # The admittance's own limits hold for a D_d from ζ too (here D_d >= 50 N s/m).
    field = dash.fields["zeta_x"]
    dash.widgets.choose("zeta_x", "0.2")
    assert field.good == "0.5" and field.handle.value == "0.5", "ζ x took 0.2"
    wait_for(lambda: "D_d on x is 40; must be >= 50" in dash.status.content,
             what="the refusal of D_d 40 shown")
    # No spring on y (K_d y = 0 after the presets above): ζ is undefined there.
    enter(dash, "K_d y [N/m]", 0.0)
    loop.run_ticks(10)
    assert dash.fields["zeta_y"].handle.value.startswith("undefined")
    before = loop.snapshot().admittance.D_d.copy()
    field = dash.fields["zeta_y"]
    for bad, words in (("0.7", "undefined where M_d K_d = 0"), ("fast", "must be a number"),
                       ("-1", "must be > 0"), ("1e9", "outside the D_d range")):
        if bad == "1e9":
            enter(dash, "K_d y [N/m]", 100.0)
        good = field.good
        dash.widgets.choose("zeta_y", bad)
        assert field.good == good and field.handle.value == good, f"ζ y took {bad!r}"
        # The status line is redrawn by the publisher too: wait for the refusal.
        wait_for(lambda: words in dash.status.content, what=f"the refusal of {bad!r} shown")
    loop.run_ticks(10)
    np.testing.assert_array_equal(loop.snapshot().admittance.D_d, before)


def test_a_preset_written_as_a_damping_ratio_sets_d_d_and_both_forms_are_not_accepted(stepped, drags, tmp_path):
    dash, loop = stepped
    name = "Critically damped spring (zeta = 1)"
    enter(dash, "preset", name)
    loop.run_ticks(10)
    np.testing.assert_allclose(loop.snapshot().admittance.D_d, 400.0, rtol=1e-15)
    assert [dash.fields[f"zeta_{a}"].handle.value for a in "xyz"] == ["1", "1", "1"]
    both = tmp_path / "p.json"
    both.write_text('{"presets": [{"name": "x", "M_d": [1, 1, 1], "K_d": [1, 1, 1], "D_d": [1, 1, 1], "zeta": 1}]}')
    with pytest.raises(InvalidParameter, match="preset 'x': give D_d or zeta, not both"):
        load_presets(str(both))
    both.write_text('{"presets": [{"name": "x", "M_d": [1, 1, 1], "K_d": [1, 0, 1], "zeta": 1}]}')
    with pytest.raises(InvalidParameter, match="undefined where M_d K_d = 0 \\(axis y"):
        load_presets(str(both))


def test_record_as_mcap_returns_a_file_the_mcap_reader_opens(stepped, drags):
    from mcap.reader import make_reader

    dash, loop = stepped
    loop.run_ticks(600)
    name, content = dash.controls.recording(0.5, "mcap")
    assert name.endswith("-0.5s.mcap")
    summary = make_reader(io.BytesIO(content)).get_summary()
    counts = {c.topic: summary.statistics.channel_message_counts[i] for i, c in summary.channels.items()}
    assert counts["/tf"] == 500 and counts["/wrench/estimate"] == 500


def test_the_live_dashboard_opens_a_recording_pauses_the_loop_and_goes_back_to_live(stepped, drags, tmp_path):
    from app.runtime.recording import load_log

    dash, loop = stepped
    loop.set_drag_target(loop.snapshot().tool_position + PULL)
    loop.run_ticks(400)
    loop.set_drag_target(None)
    path = tmp_path / "rec.npz"
    path.write_bytes(loop.record(0.4))
    run = load_log(path)
    enter(dash, "replay_path", str(tmp_path / "missing.npz"))
    dash.replayer._open_path(None)
    assert "no such file" in dash.status.content and not dash.replayer.active
    dash.replayer.open(str(path))
    assert dash.controls.paused and not dash.gizmo.visible
    t_pick = float(run.t[300])
    enter(dash, "replay_time", t_pick)
    assert dash.replayer.time == t_pick, "the timeline"
    dash.replayer.draw()
    frame = dash.replayer.current_frame()
    assert frame.t == t_pick
    np.testing.assert_allclose(frame.tool_position, run.fields["x"][300])
    f = run.fields["f_est"][300, :3]
    assert np.linalg.norm(f) > 2.0 and dash.arrows["est"].visible
    points = dash.arrows["est"].points
    np.testing.assert_allclose(points[0, 1] - points[0, 0], DEFAULT_ARROW_SCALE * f, atol=1e-5)
    dash.back_to_live()
    assert not dash.replayer.active and dash.gizmo.visible
    dash.controls.toggle_pause()
    assert not dash.controls.paused


def test_the_default_camera_frames_the_whole_arm_and_keeps_the_tool_near_the_centre(stepped):
    from app.dashboard.scene import framing_camera

    _, loop = stepped
    loop.reset()
    loop.run_ticks(10)
    snap = loop.snapshot()
    fov = np.deg2rad(75.0)  # viser's (three.js's) vertical field of view
    origins = np.asarray(snap.link_poses)[:, :3, 3]
    position, look_at = framing_camera(origins, snap.tool_position, fov)
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)

    def angles(p):  # (horizontal, vertical) angle of p off the view axis [rad]
        v = p - position
        return np.arctan2(v @ right, v @ forward), np.arctan2(v @ up, v @ forward)

    pts = np.vstack([origins, snap.tool_position])
    h, v = np.array([angles(p) for p in pts]).T
    assert np.all(np.abs(v) < fov / 2) and np.all(np.abs(h) < fov / 2), "every link is in view"
    assert v.max() - v.min() > 0.5 * fov, "the arm fills at least half the picture's height"
    th, tv = angles(snap.tool_position)
    assert abs(th) < 0.25 * fov and abs(tv) < 0.25 * fov, "the tool (and its gizmo) near the centre"
