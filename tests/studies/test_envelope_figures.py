"""The envelope page's figures (studies/envelope_figures.py) on a small synthetic map."""

from __future__ import annotations

from studies.envelope_figures import figures


def point(k, D, lb, la, verdict, seeds=None):
    return {"stiffness": k, "D_d": D, "Lambda_b": lb, "Lambda_a": la, "verdict": verdict,
            "seeds": seeds or {"0": verdict, "1": verdict}}


def run(k, D, lb, la, seed, verdict, **metrics):
    return {"spec": {"stiffness": k, "D_d": D, "Lambda_b": lb, "Lambda_a": la, "seed": seed},
            "verdict": verdict, "metrics": metrics}


def test_the_figures_count_stable_admissible_and_disagreeing_nodes_and_what_moved():
    now = [point(0.0, 200.0, 0.2, 6.0, "stable"), point(5000.0, 200.0, 0.2, 6.0, "stable"),
           point(0.0, 25.0, 0.0, 0.0, "stable"),
           point(5000.0, 25.0, 0.0, 0.0, "saturated", {"0": "saturated", "1": "stable"})]
    before = [dict(p, verdict="stable") for p in now]
    runs = [run(5000.0, 200.0, 0.2, 6.0, s, "stable", **{"velocity_band_rms[free rest]": v,
                                                          "force_band_rms[contact hold]": 0.4})
            for s, v in ((0, 0.004), (1, 0.008))]
    out = figures(now, runs, before)
    assert out["stable"] == {"0": 2, "5000": 1} and out["admissible"] == 1
    assert out["seeds_disagree"] == 1 and out["admissible_before"] == 2
    assert out["left_admissible"] == ["25/0/0"] and out["joined_admissible"] == []
    assert out["changed"]["5000"] == ["25/0/0: stable -> saturated"] and out["changed"]["0"] == []
    assert out["section53"]["velocity_band_rms"] == [0.004, 0.008]
    assert abs(out["section53"]["velocity_margin"] - 1.25) < 1e-9
