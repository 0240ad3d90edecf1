"""The experiments that run on any arm do so on the UR5, and say what they ran with.

``vdc-lab experiment frf --robot ur5`` (here its Python entry, one set, one
condition, one source): the paper's VDC on the UR5's realistic default plant
(``PlantParameters.for_robot``), fed by the ground-truth force, so that the
law's rendering is measured, not the nominal observer model's estimate. The set
is the light one (M_d 2.5 kg, D_d 50 N s/m, K_d 100 N/m), which the Gen3
renders at its lowest lines within 0.05 dB and 1.3 deg (``static/report/frf``);
the tolerance on the lowest line of each axis is the Gen3's lowest-line test
(``tests/test_experiments.py``: 0.3 dB and 5 deg, where the response is
quasi-static). The section 5.3 set misses it on the UR5 (about 10 deg at the
lowest lines, docs/robots.md) and is not what this test measures.
"""

from __future__ import annotations

import numpy as np
import pytest

from controller.errors import InvalidParameter, RefusedCommand

from app.experiments import run_experiment
from app.experiments.arm import EXPERIMENTS_ON_ANY_ARM

LOWEST_LINE_DB, LOWEST_LINE_DEG = 0.3, 5.0  # the Gen3's (tests/test_experiments.py)


def test_the_frf_on_the_ur5_names_the_arm_and_renders_its_lowest_lines(tmp_path):
    from app.experiments import frf

    summary = frf.run(str(tmp_path), seed=0, sets=["light"], conditions=["free"],
                      sources=["truth"], workers=1, robot="ur5")
    assert summary["robot"] == "ur5"
    assert "nominal" in summary["observer_model"] and "no identified model" in summary["observer_model"]
    assert summary["envelope"].startswith("measured (assets/envelope_ur5.json, vdc-lab sweep "
                                          "envelope --robot ur5): sets outside it are refused")
    run = summary["runs"]["light"]["free"]["truth"]
    for axis in "xyz":
        a = run[axis]
        print(f"\nur5 {axis}: lowest line {a['frequency_hz'][0]:.1f} Hz "
              f"{a['magnitude_error_db'][0]:+.3f} dB {a['phase_error_deg'][0]:+.2f} deg")
        assert abs(a["magnitude_error_db"][0]) < LOWEST_LINE_DB
        assert abs(a["phase_error_deg"][0]) < LOWEST_LINE_DEG
    assert min(min(run[axis]["coherence"]) for axis in "xyz") > 0.95
    with np.load(tmp_path / "runs" / "light_free_truth.npz") as log:
        assert str(log["robot"]) == "ur5"
    # The logs are the UR5's: analysing them again as the Gen3's is refused.
    with pytest.raises(InvalidParameter, match="run on the ur5, not the gen3: pass --robot ur5"):
        frf.summarise_logs(str(tmp_path), "gen3")


@pytest.mark.parametrize("name", ["estimation", "estimation6", "all", "report"])
def test_an_experiment_that_runs_the_gen3_only_refuses_another_arm_saying_why(tmp_path, name):
    with pytest.raises(RefusedCommand, match=f"'vdc-lab experiment {name}' runs the gen3 only") as e:
        run_experiment(name, out=str(tmp_path), robot="fr3")
    assert ", ".join(EXPERIMENTS_ON_ANY_ARM) in str(e.value)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("argv, says", [
    (["experiment", "drag", "--sets", "light"], "--periods, --sets, --conditions, --sources and "
                                                "--from-logs apply to 'experiment frf' only"),
    (["experiment", "contact", "--sources", "truth"], "apply to 'experiment frf' only"),
    (["experiment", "frf", "--conditions", "free", "--from-logs"], "--from-logs analyses the logs"),
    (["experiment", "frf", "--sources", "truth,psychic"], "unknown force source ['psychic']"),
    (["experiment", "frf", "--sets", "light,heavy"], "unknown admittance set ['heavy']; valid: "
                                                     "table1, section53, stiff, light"),
])
def test_the_run_subsets_are_frf_only_and_name_the_known_ones(capsys, tmp_path, argv, says):
    from app.cli import main

    with pytest.raises(SystemExit) as exc:
        main(argv + ["--out", str(tmp_path), "--robot", "ur5"])
    assert exc.value.code == 2 and says in capsys.readouterr().err
