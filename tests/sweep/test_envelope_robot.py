"""The envelope sweep of any arm: its results and map are of one arm.

``vdc-lab sweep envelope --robot NAME`` runs the arm's own closed loop, names
the arm in the fingerprint of its results (so another arm's ``runs.jsonl`` is
refused) and writes its map to ``assets/envelope_NAME.json``; the loop of
that arm reads it (``app.envelope_assets``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.sweep import EnvelopeGrid, run_envelope_sweep
from app.sweep.fingerprint import code_fingerprint
from app.sweep.scenario import RunSpec, build_simulation
from controller.errors import StaleResults

ONE_POINT = EnvelopeGrid(D_d=(200.0,), Lambda_b=(0.2,), Lambda_a=(6.0,), stiffness=(0.0,),
                         seeds=(0,))


def test_the_fingerprint_names_the_arm():
    assert code_fingerprint() == code_fingerprint("gen3")
    assert len({code_fingerprint(r) for r in ("gen3", "fr3", "ur5")}) == 3


def test_a_run_is_of_its_arm_its_key_says_so_and_the_gen3_keys_stay_as_they_were():
    spec = RunSpec("z", 200.0, 0.2, 6.0, 0.0, 0, robot="ur5")
    assert spec.key.endswith("|robot=ur5")
    assert "robot" not in RunSpec("z", 200.0, 0.2, 6.0, 0.0, 0).key
    sim = build_simulation(spec)
    assert sim.robot.name == "ur5" and sim.controller.kf_hat.shape == (6,)
    # The sweep measures the arm with its limits opened, not the hand-set ones.
    assert sim.gains.limits.envelope is None and sim.gains.limits.max_lambda_a > 1e6


@pytest.mark.parametrize("header", ["ur5", "gen3"])
def test_the_sweep_refuses_results_of_another_arm_and_leaves_them_alone(tmp_path, header):
    # Runs of the FR3, under the FR3's fingerprint or (an older file) the Gen3's.
    spec = RunSpec("z", 200.0, 0.2, 6.0, 0.0, 0, robot="fr3")
    runs = tmp_path / "runs.jsonl"
    runs.write_text(json.dumps({"fingerprint": code_fingerprint(header)}) + "\n"
                    + json.dumps({"key": spec.key, "spec": spec.to_dict(), "verdict": "stable"}) + "\n")
    before = runs.read_text()
    with pytest.raises(StaleResults, match="holds runs of the fr3, not of the ur5"):
        run_envelope_sweep(str(tmp_path), ONE_POINT, progress=False, robot="ur5", ray=False)
    assert runs.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.jsonl"]


def test_a_sweep_of_the_ur5_resumed_under_another_arms_code_is_refused(tmp_path):
    # The UR5's own runs, but a header of the Gen3's fingerprint: other code.
    spec = RunSpec("z", 200.0, 0.2, 6.0, 0.0, 0, robot="ur5")
    runs = tmp_path / "runs.jsonl"
    runs.write_text(json.dumps({"fingerprint": code_fingerprint("gen3")}) + "\n"
                    + json.dumps({"key": spec.key, "spec": spec.to_dict()}) + "\n")
    with pytest.raises(StaleResults, match="made by other code"):
        run_envelope_sweep(str(tmp_path), ONE_POINT, progress=False, robot="ur5", ray=False)


def test_a_tiny_sweep_of_the_ur5_writes_a_map_named_for_it(tmp_path, monkeypatch):
    import app.paths
    from app.cli import main
    from controller.envelope import load_envelope

    assets = tmp_path / "assets"
    assets.mkdir()
    monkeypatch.setattr(app.paths, "asset_path", lambda name: assets / name)
    out = tmp_path / "sweep"
    assert main(["sweep", "envelope", "--robot", "ur5", "--D-d", "200", "--Lambda-b", "0.2",
                 "--Lambda-a", "6", "--stiffness", "0", "--seeds", "0", "--no-ray",
                 "--workers", "1", "--out", str(out)]) == 0
    assert [p.name for p in assets.iterdir()] == ["envelope_ur5.json"]
    doc = json.loads((assets / "envelope_ur5.json").read_text())
    assert doc["robot"] == "ur5" and "of the ur5" in doc["about"]
    assert "1 environments: in free space; 1 seed(s) [0]" in doc["about"]
    assert doc["command"] == (f"vdc-lab sweep envelope --out {out} --robot ur5 --D-d 200 "
                              "--Lambda-b 0.2 --Lambda-a 6 --stiffness 0 --seeds 0")
    assert (out / "map_0.png").exists()
    assert "of the ur5" in (out / "summary.md").read_text()
    assert json.loads((out / "summary.json").read_text())["robot"] == "ur5"
    # The run was the UR5's: six joints' torques were classified.
    record = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()][1]
    assert record["spec"]["robot"] == "ur5" and record["metrics"]["ticks"] == 3100
    envelope = load_envelope(assets / "envelope_ur5.json")
    assert envelope.axes["z"].verdict.shape == (1, 1, 1, 1)
    assert np.all(envelope.axes["z"].D_d == [200.0])


def test_an_arm_without_a_map_for_its_rendering_says_so_when_its_loop_is_built(caplog):
    import logging

    import app.envelope_assets as assets
    from app.simulation import Simulation, SimulationConfig

    assets._warn_once.cache_clear()  # said once per process: say it again here
    with caplog.at_level(logging.WARNING, logger="app.envelope_assets"):
        sim = Simulation(SimulationConfig(robot="ur5", rendering="compensated", torque_tare_s=0.0))
    assert sim.gains.limits.envelope is None  # the hand-set limits apply
    assert ("no measured envelope of the ur5 for the compensated rendering "
            "(assets/envelope_ur5_compensated.json, made by vdc-lab sweep envelope --robot ur5): "
            "the hand-set admittance limits apply") in caplog.text
    # With its map, the arm's loop refuses by it and says nothing.
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="app.envelope_assets"):
        sim = Simulation(SimulationConfig(robot="ur5", torque_tare_s=0.0))
    assert sim.gains.limits.envelope is assets.measured_envelope(robot="ur5")
    assert sim.gains.limits.envelope is not assets.measured_envelope()  # not the Gen3's
    assert caplog.text == ""


def test_the_ur5s_loop_refuses_a_value_outside_the_ur5s_map_with_its_reason_that_the_gen3_takes():
    # The UR5's map shows what a shipped arm's map does.
    from app.envelope_assets import measured_envelope
    from app.simulation import Simulation, SimulationConfig, table1_admittance
    from controller.errors import RefusedCommand

    base = table1_admittance()
    value = base.replace(M_d=np.array([25.0, 25.0, 20.0]), D_d=np.array([250.0, 250.0, 100.0]),
                         K_d=np.array([0.0, 0.0, 600.0]))  # z: D_d 100, M_d/D_d 0.2, K_d/D_d 6
    reason = measured_envelope(robot="ur5").verdict(value).reason
    assert "saturated against a 5 kN/m surface in the sweep" in reason
    ur5 = Simulation(SimulationConfig(robot="ur5", torque_tare_s=0.0))
    with pytest.raises(RefusedCommand) as refused:
        ur5.check_admittance(value)
    assert reason in str(refused.value)
    Simulation(SimulationConfig(torque_tare_s=0.0)).check_admittance(value)  # the Gen3's map takes it


def test_a_map_without_an_admissible_node_is_not_installed(tmp_path, caplog):
    # M_d/D_d = 0.4 s diverged in free space on the UR5's map: alone, nothing is admissible.
    import logging

    grid = EnvelopeGrid(D_d=(200.0,), Lambda_b=(0.4,), Lambda_a=(0.0,), stiffness=(0.0,), seeds=(0,))
    installed = tmp_path / "envelope_ur5.json"
    with caplog.at_level(logging.WARNING, logger="app.sweep.envelope_sweep"):
        summary = run_envelope_sweep(str(tmp_path / "out"), grid, progress=False, robot="ur5",
                                     ray=False, workers=1, assets_path=str(installed))
    assert summary["admissible_nodes"] == 0
    assert not installed.exists() and (tmp_path / "out" / "envelope.json").exists()
    assert "ur5: no admissible node on z; not installed" in caplog.text


def test_the_ur5s_presets_lie_inside_its_map():
    from app.dashboard.presets import load_presets, presets_for
    from app.envelope_assets import measured_envelope

    envelope = measured_envelope(robot="ur5")
    presets = presets_for(load_presets(), "ur5")
    assert len(presets) == 4
    for preset in presets:
        verdict = envelope.verdict(preset.params)
        assert verdict.accepted, (preset.name, verdict.reason)


@pytest.mark.parametrize("robot", ["fr3", "ur5"])
def test_every_preset_an_arm_names_is_inside_its_shipped_map(robot):
    from app.dashboard.presets import load_presets, presets_for
    from app.envelope_assets import envelope_measured_for

    envelope = envelope_measured_for("paper", "observer", robot)
    assert envelope is not None, f"assets/envelope_{robot}.json is not shipped"
    for preset in presets_for(load_presets(), robot):
        verdict = envelope.verdict(preset.params)
        assert verdict.accepted, f"{robot}: {preset.name}: {verdict.reason}"
