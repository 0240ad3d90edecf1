"""The experiments run on any arm: on the UR5 they say what they ran with.

``vdc-lab experiment frf --robot ur5`` (here its Python entry, one set, one
condition, one source): the paper's VDC on the UR5's realistic default plant
(``PlantParameters.for_robot``), fed by the ground-truth force, so that the
law's rendering is measured, not the observer's estimate. The set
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

from app.choices import DEFAULT_OBSERVER_RECIPE
from controller.errors import InvalidParameter

LOWEST_LINE_DB, LOWEST_LINE_DEG = 0.3, 5.0  # the Gen3's (tests/test_experiments.py)


def test_the_frf_on_the_ur5_names_the_arm_and_renders_its_lowest_lines(tmp_path):
    from app.experiments import frf

    summary = frf.run(str(tmp_path), seed=0, sets=["light"], conditions=["free"],
                      sources=["truth"], workers=1, robot="ur5")
    assert summary["robot"] == "ur5"
    assert summary["observer_model"] == ("identified (assets/observer_models/ur5.json, "
                                         f"vdc-lab identify --robot ur5), recipe "
                                         f"{DEFAULT_OBSERVER_RECIPE}")
    assert summary["observer_recipe"] == DEFAULT_OBSERVER_RECIPE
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


@pytest.mark.parametrize("argv, says", [
    (["experiment", "drag", "--sets", "light"], "--periods, --period, --sets, --conditions, "
                                                "--sources and --from-logs apply to 'experiment "
                                                "frf' only"),
    (["experiment", "contact", "--sources", "truth"], "apply to 'experiment frf' only"),
    (["experiment", "frf", "--conditions", "free", "--from-logs"], "--from-logs analyses the logs"),
    (["experiment", "frf", "--sources", "truth,psychic"], "unknown force source ['psychic']"),
    (["experiment", "frf", "--sets", "light,heavy"], "unknown admittance set ['heavy']; valid: "
                                                     "table1, section53, stiff, light, "
                                                     "section53_lb01, stiff_la20"),
])
def test_the_run_subsets_are_frf_only_and_name_the_known_ones(capsys, tmp_path, argv, says):
    from app.cli import main

    with pytest.raises(SystemExit) as exc:
        main(argv + ["--out", str(tmp_path), "--robot", "ur5"])
    assert exc.value.code == 2 and says in capsys.readouterr().err


def test_the_estimation_protocol_runs_on_the_ur5_with_its_identified_model_and_names_it(tmp_path):
    """Table 2's protocol, shortened to a fifth (pushes 0.4 s wide), on the UR5:
    the observer reads the model identified on the UR5, and its estimate
    follows the ground truth on the pushed axes (measured at this length:
    RMS 6.1, 4.8, 7.6 % of the peak on x, y, z; the paper's Gen3 at full
    length: 5.3-9.3 %; bound 12 %)."""
    from app.experiments import estimation

    summary = estimation.run(str(tmp_path), seed=0, time_scale=0.2, robot="ur5")
    assert summary["robot"] == "ur5"
    assert "assets/observer_models/ur5.json" in summary["observer_model"]
    assert len(summary["observer"]["friction"]["viscous"]) == 6
    for axis in "xyz":
        stats = summary["axes"][axis]["vs_truth"]
        print(f"\nur5 estimation {axis}: RMS {stats['rms_error_pct']:.2f} % of the peak")
        assert stats["rms_error_pct"] < 12.0
    with np.load(tmp_path / "log.npz") as log:
        assert log["q"].shape[1] == 6


def test_the_contact_runs_each_arms_contact_preset_and_the_paper_set_where_none_is_named():
    from app.experiments.contact import contact_admittance
    from app.simulation import section53_admittance

    gen3, name = contact_admittance("gen3")
    assert name is None
    np.testing.assert_allclose(gen3.M_d, section53_admittance().M_d)
    fr3, name = contact_admittance("fr3")
    assert name == "FR3: section 5.3 at Lambda_b = 0.1 s"
    np.testing.assert_allclose(fr3.M_d, section53_admittance().M_d / 2)
    np.testing.assert_allclose(fr3.K_d, section53_admittance().K_d)
