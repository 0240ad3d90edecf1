"""``vdc-lab push``: a scripted push on a headless loop, printed and written as CSV, PNG and JSON."""

from __future__ import annotations

import csv
import json

import numpy as np

from app.choices import DEFAULT_OBSERVER_RECIPE
from app.cli import main
from app.push import PushProfile
from app.push.headless import run_push, with_axis_mdk
from app.simulation import table1_admittance


def test_vdc_lab_push_prints_the_error_and_writes_the_plotted_curves(tmp_path, capsys):
    out = tmp_path / "step"
    code = main(["push", "--axis", "fz", "--shape", "step", "--amplitude", "10", "--duration", "0.5",
                 "--mdk", "20,300,1500", "--csv", f"{out}.csv", "--png", f"{out}.png",
                 "--json", f"{out}.json"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "step of 10 N on fz for 0.5 s: done · 500 ticks · RMS error" in printed
    assert "M/D/K = 20/300/1500" in printed
    figures = json.loads((tmp_path / "step.json").read_text())
    assert figures["mdk"] == [20.0, 300.0, 1500.0] and figures["force_source"] == "observer"
    assert figures["observer_recipe"] == DEFAULT_OBSERVER_RECIPE  # the docs' note reads it
    assert f"{figures['error_percent']:.2f} %" in printed
    rows = list(csv.reader((tmp_path / "step.csv").open()))
    assert rows[0] == ["t [s]", "measured [m]", "desired [m]"]
    values = np.array(rows[1:], dtype=float)
    assert values.shape == (500, 3)
    np.testing.assert_allclose(values[:, 0], np.arange(1, 501) * 1e-3, atol=1e-9)
    rms = np.sqrt(np.mean((values[:, 1] - values[:, 2]) ** 2))
    # The error printed is the error of the curves written (every row: 500 < MAX_POINTS).
    assert abs(100 * rms / np.max(np.abs(values[:, 2])) - figures["error_percent"]) < 1e-9
    assert (tmp_path / "step.png").read_bytes()[:4] == b"\x89PNG"


def test_a_bad_push_is_refused_with_its_reason_and_exit_status_2(capsys):
    assert main(["push", "--amplitude", "0"]) == 2
    assert "push amplitude [N] must be non-zero" in capsys.readouterr().err
    assert main(["push", "--mdk", "1,2"]) == 2
    assert "--mdk takes three numbers M,D,K" in capsys.readouterr().err


def test_with_axis_mdk_sets_one_axis_and_makes_a_moment_axis_compliant():
    adm = with_axis_mdk(table1_admittance(), 2, (20.0, 300.0, 1500.0))
    np.testing.assert_array_equal(adm.M_d, [25.0, 25.0, 20.0])
    np.testing.assert_array_equal(adm.K_d, [0.0, 0.0, 1500.0])
    rot = with_axis_mdk(table1_admittance(), 4, (0.2, 2.0, 5.0))
    assert rot.orientation == "compliant" and rot.compliant_axes == (False, True, False)
    np.testing.assert_array_equal(rot.K_rot, [0.0, 5.0, 0.0])


def test_a_moment_push_on_a_compliant_axis_rotates_the_tool_as_the_rotational_admittance_says():
    from app.runtime.config import LoopConfig
    from app.simulation import SimulationConfig

    adm = with_axis_mdk(table1_admittance(), 5, (0.15, 1.5, 10.0))
    c = run_push(PushProfile("nz", "step", 1.0, 1.0), LoopConfig(simulation=SimulationConfig(admittance=adm)))
    assert c.trace.mdk == (0.15, 1.5, 10.0)
    assert abs(c.desired[-1] - 0.1) < 1e-3  # 1 N m / 10 N m/rad, settled
    assert 0.05 < c.measured[-1] < 0.15  # it turned about z, by about the desired 0.1 rad
