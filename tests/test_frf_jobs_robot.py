"""The FRF reports the runs an arm's measured envelope refuses instead of stopping on them."""

from app.experiments.frf import refused_jobs
from app.simulation import Simulation, SimulationConfig
from app.experiments.frf._sets import KNOWN_SETS

import pytest

from controller.errors import RefusedCommand


def test_the_fr3s_map_refuses_the_stiff_set_before_the_frf_runs_it():
    jobs = [("stiff", "free", "truth"), ("section53_lb01", "free", "truth"),
            ("stiff", "held", "truth")]
    keep, refused = refused_jobs(jobs, "paper", "fr3")
    assert "outside the fr3's measured envelope" in refused["stiff/free/truth"]
    assert "K_d/D_d" in refused["stiff/free/truth"]
    # Inside the map it runs; held is outside every map on purpose and is not refused.
    assert keep == [("section53_lb01", "free", "truth"), ("stiff", "held", "truth")]
    # The loop itself refuses what the FRF reports as refused.
    with pytest.raises(RefusedCommand, match="K_d/D_d"):
        Simulation(SimulationConfig(admittance=KNOWN_SETS["stiff"].admittance(), robot="fr3",
                                    force_source="truth"))


def test_an_arm_whose_map_admits_a_set_runs_it():
    assert refused_jobs([("table1", "free", "truth")], "paper", "fr3") == (
        [("table1", "free", "truth")], {})


def test_the_stiff_set_at_lambda_a_20_is_inside_the_coarse_arm_maps_that_refuse_the_stiff_set():
    for robot in ("fr3", "ur5"):
        keep, refused = refused_jobs([("stiff", "free", "truth"), ("stiff_la20", "free", "truth")],
                                     "paper", robot)
        assert keep == [("stiff_la20", "free", "truth")] and list(refused) == ["stiff/free/truth"]
