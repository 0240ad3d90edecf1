"""Refusals beside the measured envelope: the box, its message, the retreat and the packaged ones."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.envelope_assets import measured_envelope
from app.simulation import table1_admittance
from controller.envelope_refusal import EnvelopeRefusal, load_refusals
from controller.envelope_retreat import nearest_admissible
from controller.errors import InvalidParameter, RefusedCommand, VdcError
from tests.synthetic_envelope import synthetic_envelope

BOX = EnvelopeRefusal("z", (100.0, 1600.0), (0.15, 0.2), (0.0, 2.0), "rang on the path (test)")


def _z(M, D, K):
    base = table1_admittance()
    return base.replace(M_d=[25.0, 25.0, M], D_d=[250.0, 250.0, D], K_d=[0.0, 0.0, K])


def test_a_refusal_refuses_its_box_above_the_last_quiet_value_and_says_why():
    plain = synthetic_envelope()
    env = plain.with_refusals([BOX])
    inside = _z(0.19 * 300.0, 300.0, 0.0)
    assert plain.verdict(inside).accepted  # the grid alone admits it
    v = env.verdict(inside)
    assert not v.accepted and v.axis == "z"
    assert "M_d/D_d = 0.19 s" in v.reason and "rang on the path (test)" in v.reason
    with pytest.raises(RefusedCommand, match="above 0.15 s"):
        env.check(inside)
    # The last quiet value itself, a K_d/D_d past the box and a D_d below it are accepted.
    for params in (_z(0.15 * 300.0, 300.0, 0.0), _z(0.19 * 300.0, 300.0, 6.0 * 300.0),
                   _z(0.19 * 60.0, 60.0, 0.0)):
        assert env.verdict(params).accepted, env.verdict(params).reason


def test_a_node_inside_a_refusal_is_not_admissible_and_the_retreat_never_lands_there():
    env = synthetic_envelope().with_refusals([BOX])
    z = env.axes["z"]
    refused = env.refused_nodes("z")
    b = list(z.Lambda_b).index(0.2)
    assert refused[list(z.D_d).index(200.0), b, 0] and not refused[list(z.D_d).index(50.0), b, 0]
    assert not env.admissible("z")[list(z.D_d).index(200.0), b, 0]
    # From just beyond the box the nearest node would be 0.2 s on the box's own D_d: not now.
    moved = nearest_admissible(env, _z(0.25 * 200.0, 200.0, 0.0))
    assert env.verdict(moved).accepted
    assert float(moved.Lambda_b[2]) != pytest.approx(0.2)


@pytest.mark.parametrize("bad, match", [
    (dict(axis="w"), "axis"), (dict(D_d=(800.0, 100.0)), "increasing"),
    (dict(Lambda_b=(0.1,)), "two numbers"), (dict(Lambda_a=(0.0, float("inf"))), "finite"),
    (dict(reason=" "), "reason"),
])
def test_malformed_refusals_are_refused_with_the_reason(bad, match):
    fields = dict(axis="z", D_d=(100.0, 800.0), Lambda_b=(0.15, 0.2), Lambda_a=(0.0, 2.0),
                  reason="r")
    fields.update(bad)
    with pytest.raises(InvalidParameter, match=match):
        EnvelopeRefusal(**fields)


def test_a_refusal_on_an_axis_the_grid_does_not_judge_refuses_beside_the_hand_limits(tmp_path):
    env = synthetic_envelope().with_refusals([EnvelopeRefusal("y", (100.0, 800.0), (0.15, 0.2),
                                                              (0.0, 2.0), "y rang (test)")])
    base = _z(0.1 * 250.0, 250.0, 0.0)
    assert env.verdict(base).accepted
    v = env.verdict(base.replace(M_d=[25.0, 0.2 * 250.0, 25.0]))
    assert not v.accepted and v.axis == "y" and "y rang (test)" in v.reason
    path = tmp_path / "r.json"
    path.write_text(json.dumps({"refusals": [{"envelopes": ["e.json"], "axis": "z"}]}))
    with pytest.raises(InvalidParameter, match="lacks"):
        load_refusals(path, "e.json")
    assert load_refusals(path, "other.json") == ()
    path.write_text(json.dumps({"refusals": [{"axis": "z"}]}))
    with pytest.raises(InvalidParameter, match="envelopes"):
        load_refusals(path, "e.json")


@pytest.mark.parametrize("D, quiet, rang", [(200.0, 0.19, 0.195), (50.0, 0.15, 0.175)])
def test_the_loop_refuses_y_where_the_path_rang_and_says_so(D, quiet, rang):
    # On the section 5.3 path, y alone at M_d/D_d 0.2 s rings and fires the watch, x alone and z
    # alone do not; at D_d 100-1600, 0.19 s stays quiet and 0.195 s fires, at D_d 50, 0.15 s
    # and 0.175 s (vdc-lab study watch_corner). The hand-set limit (0.2 s) let all through.
    from app.runtime import ControlLoop

    loop = ControlLoop()
    try:
        base = table1_admittance()
        y = lambda lb, k=0.0: base.replace(M_d=[25.0, lb * D, 12.5], D_d=[250.0, D, 125.0],
                                           K_d=[0.0, k, 0.0])
        with pytest.raises(RefusedCommand, match=f"M_d/D_d = {rang:g} s.* on y: refused beside"):
            loop.set_admittance(y(rang))
        loop.set_admittance(y(quiet))  # the last quiet value is accepted
        # A stiff y (K_d/D_d past the measured 0-2 1/s) is not what rang, and x is not y.
        loop.set_admittance(y(rang, k=6.0 * D))
        loop.set_admittance(base.replace(M_d=[0.2 * D, 25.0, 12.5], D_d=[D, 250.0, 125.0]))
    finally:
        loop.stop()


def test_every_preset_and_the_soaks_draws_stay_accepted_by_the_packaged_refusals():
    from app.dashboard.presets import load_presets
    from app.soak_admittance import random_admittance

    envelope = measured_envelope()
    assert {r.axis for r in envelope.refusals} == {"y"}
    for preset in load_presets():
        assert envelope.verdict(preset.params).accepted, preset.name
    rng = np.random.default_rng(0)
    for _ in range(200):
        params = random_admittance(rng)
        assert params.Lambda_b[1] <= 0.19 + 1e-9 or params.Lambda_a[1] > 2.0
