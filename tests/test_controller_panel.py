"""The dashboard's Controller folder over the real control loop, without a browser.

The loop is not started (commands apply at once); a user's choice in the
menu or a slider is entered with ``Widgets.choose``, not a handle
assignment (``tests/test_dashboard.py``'s docstring says why).  Every test
runs on one dashboard, after the others: what one leaves behind (a callback
viser has still to run) is the next one's state.
"""

from __future__ import annotations

import linecache
import sys
import threading

import pytest

from app.dashboard import Dashboard, dashboard_loop_config
from app.dashboard import widgets
from app.dashboard.controller_panel import CONTROLLER_HOTKEYS, CONTROLLER_LABELS
from app.runtime.loop import ControlLoop
from tests.test_dashboard import enter, wait_for


def dashboard():
    """A dashboard over a loop as ``vdc-lab`` opens it (the loop not started), stopped at the end."""
    dash = Dashboard(ControlLoop(dashboard_loop_config(realtime=False)), port=0, meshes=False)
    dash.start()
    yield dash
    dash.stop()


@pytest.fixture(scope="module")
def dash():
    yield from dashboard()


def choose(dash, name: str) -> None:
    """Law ``name`` chosen in the menu."""
    enter(dash, "controller", CONTROLLER_LABELS[name])
    wait_for(lambda: dash.loop.snapshot().controller == name, what=f"the loop to run {name}")
    dash.update_plots()


def test_the_menu_switches_the_law_and_the_status_and_the_envelope_follow(dash):
    loop = dash.loop
    assert loop.snapshot().controller == "vdc" and dash.envelope.covered
    assert "controller: **vdc** · rendering: **compensated**" in dash.status.content
    choose(dash, "vdc_rigid")
    loop.run_ticks(50)
    dash.update_plots()
    assert "controller: **vdc_rigid**" in dash.status.content
    assert "vdc_rigid" in dash.controller_panel.note.content
    # The envelopes were swept with vdc: vdc_rigid runs without one, and says so.
    assert loop.envelope is None and not dash.envelope.covered
    assert "No measured envelope of vdc_rigid" in dash.envelope.note.content
    choose(dash, "vdc")
    assert dash.envelope.covered and loop.envelope is not None
    assert loop.snapshot().fault is None


def test_a_law_that_does_not_render_a_term_greys_its_sliders_with_the_reason(dash):
    choose(dash, "operational_space_impedance")
    m_d = dash.fields["M_d x [kg]"].handle
    assert m_d.disabled and "not rendered" in m_d.hint
    k_d = dash.fields["K_d z [N/m]"].handle  # rendered, with a caveat: it keeps working
    assert not k_d.disabled and "in series" in k_d.hint
    assert not dash.fields["D_d y [N s/m]"].handle.disabled
    assert "*f_e*: not read" in dash.controller_panel.note.content
    choose(dash, "vdc")
    assert not m_d.disabled and m_d.hint is None


def test_a_menu_value_that_is_no_law_is_refused_and_the_law_keeps_running(dash):
    field = dash.fields["controller"]
    dash.widgets.choose("controller", "pid")
    wait_for(lambda: "Controller: refused" in dash.status.content, what="the refusal")
    assert field.good == CONTROLLER_LABELS["vdc"] and dash.loop.snapshot().controller == "vdc"


def test_each_law_has_a_key_that_switches_to_it_as_the_menu_does(dash):
    keys = list(CONTROLLER_HOTKEYS.values())
    assert sorted(keys) == ["1", "2", "3", "4", "5"] and set(CONTROLLER_HOTKEYS) == set(CONTROLLER_LABELS)
    for name, key in CONTROLLER_HOTKEYS.items():
        command = dash.controller_panel.commands[name]
        assert command.hotkey == key and CONTROLLER_LABELS[name] in command.label
    dash.controller_panel.choose("vdc_rigid")
    wait_for(lambda: dash.loop.snapshot().controller == "vdc_rigid", what="the loop to run vdc_rigid")
    assert dash.fields["controller"].handle.value == CONTROLLER_LABELS["vdc_rigid"]
    dash.controller_panel.choose("vdc")
    wait_for(lambda: dash.loop.snapshot().controller == "vdc", what="the loop to run vdc")
    assert dash.fields["controller"].handle.value == CONTROLLER_LABELS["vdc"]


def viser_ran_its_callbacks(dash) -> None:
    """Wait until viser's event loop has run every widget callback scheduled
    so far (it runs them in order: a probe widget's, scheduled now, runs last)."""
    ran = threading.Event()
    probe = dash.server.gui.add_number("probe", 0.0, visible=False)

    @probe.on_update
    async def _(event) -> None:
        ran.set()

    probe.value = 1.0  # the test's own widget, outside ``Widgets``: no edit, no echo
    wait_for(ran.is_set, what="viser's event loop to run the callbacks scheduled so far")
    probe.remove()


def waiting_callback(key: str) -> bool:
    """Some thread (viser's event loop) is in widget ``key``'s callback (``Widgets.add``)."""
    for frame in sys._current_frames().values():
        while frame is not None:
            if (frame.f_code.co_name == "callback" and frame.f_code.co_filename == widgets.__file__
                    and frame.f_locals.get("key") == key):
                return True
            frame = frame.f_back
    return False


def test_a_key_pressed_while_the_last_keys_law_is_built_is_not_undone_by_that_keys_echo(dash):
    # viser runs the callback of the first key's menu assignment later, on
    # its event loop, while the second key's law is being built (the second
    # key's thread holds the widgets' lock): read then, the menu still showed
    # the first law, which the callback took for a new choice and switched back to.
    viser_ran_its_callbacks(dash)  # none of an earlier test's is still to run
    with dash.widgets.lock:
        dash.controller_panel.choose("vdc_rigid")
        wait_for(lambda: waiting_callback("controller"), what="the first key's callback to run")
        dash.controller_panel.choose("vdc")
    viser_ran_its_callbacks(dash)
    dash.update_plots()
    assert dash.loop.snapshot().controller == "vdc"
    assert dash.fields["controller"].handle.value == CONTROLLER_LABELS["vdc"]
    assert "controller: **vdc**" in dash.status.content


def test_the_refusals_follow_the_law_an_admittance_outside_vdcs_envelope_runs_on_vdc_rigid(dash):
    loop, key = dash.loop, "M_d z [kg]"
    outside = loop.snapshot().admittance.replace(M_d=[*loop.snapshot().admittance.M_d[:2], 62.5])
    reason = loop.envelope.verdict(outside).reason
    assert "outside the swept range" in reason  # M_d/D_d = 0.5 s on z
    dash.widgets.choose(key, 62.5)
    wait_for(lambda: reason in dash.status.content, what="vdc's envelope refusing M_d z")
    assert loop.snapshot().admittance.M_d[2] == 12.5
    choose(dash, "vdc_rigid")  # swept with vdc only: its hand-set limits apply
    enter(dash, key, 62.5)
    wait_for(lambda: loop.snapshot().admittance.M_d[2] == 62.5, what="vdc_rigid taking M_d z")
    dash.controller_panel.choose("vdc")  # vdc cannot render it: refused, vdc_rigid runs on
    wait_for(lambda: "Controller: refused" in dash.status.content and reason in dash.status.content,
             what="the switch to vdc refused with the envelope's reason")
    loop.run_ticks(5)
    assert loop.snapshot().controller == "vdc_rigid"
    assert dash.fields["controller"].handle.value == CONTROLLER_LABELS["vdc_rigid"]
    enter(dash, key, 12.5)
    wait_for(lambda: loop.snapshot().admittance.M_d[2] == 12.5, what="M_d z back")
    choose(dash, "vdc")
    assert loop.snapshot().fault is None


def blocked_on_the_redraw_lock(thread: threading.Thread) -> bool:
    """``thread`` waits to enter ``Dashboard.update_plots`` (another redraw runs)."""
    frame = sys._current_frames().get(thread.ident)
    return (frame is not None and frame.f_code.co_name == "update_plots"
            and "_plots_lock" in linecache.getline(frame.f_code.co_filename, frame.f_lineno))


def test_a_redraw_on_a_snapshot_read_before_a_switch_does_not_show_the_law_the_loop_left(dash):
    # The publisher thread reads a snapshot, a key switches the law and a
    # direct redraw shows the new one; then the publisher goes on with what
    # it read: it must not grey the sliders of the law that no longer runs.
    choose(dash, "operational_space_impedance")
    loop, real_snapshot = dash.loop, dash.loop.snapshot
    read, go = threading.Event(), threading.Event()

    def snapshot():
        snap = real_snapshot()
        if threading.current_thread().name == "stale-redraw":
            read.set()
            go.wait(30.0)
        return snap

    loop.snapshot = snapshot
    try:
        stale = threading.Thread(target=dash.update_plots, name="stale-redraw")
        stale.start()
        wait_for(read.is_set, what="the stale redraw to read its snapshot")
        dash.controller_panel.choose("vdc")
        wait_for(lambda: real_snapshot().controller == "vdc", what="the loop to run vdc")
        fresh = threading.Thread(target=dash.update_plots, name="fresh-redraw")
        fresh.start()
        wait_for(lambda: not fresh.is_alive() or blocked_on_the_redraw_lock(fresh),
                 what="the fresh redraw to finish or to wait for the stale one")
        go.set()
        stale.join(30.0)
        fresh.join(30.0)
    finally:
        go.set()
        del loop.snapshot  # the instance attribute: the method again
    assert dash.controller_panel.shown == "vdc"
    assert not dash.fields["M_d x [kg]"].handle.disabled
    assert dash.fields["controller"].handle.value == CONTROLLER_LABELS["vdc"]
