"""The z map's own runs with the soak's x and y: does a z node stay stable with soft x/y?

Every run of the z envelope (``app.sweep.scenario``) keeps x and y at section
5.3's admittance, M/D/K = 200/1000/15000 (a stiff spring); the soak draws x and
y with D_d 60-600 N s/m, M_d/D_d 0.02-0.2 s and K_d 0-1000 N/m. This runs the
sweep's scenario on z nodes of the map, with the sweep's classifier
(``app.sweep.classifier``), once per x/y set of ``XY_SETS``: the map's, soft
ones the soak draws, and x/y equal to z. Nothing else changes (the seed, the
force source, the run).
"""

from __future__ import annotations

import numpy as np

#: x/y (M_d, D_d, K_d) per set; None: section 5.3's (the map's runs).
XY_SETS = {"map (section 5.3)": None, "soft 30/300/0": (30.0, 300.0, 0.0),
           "soft 30/300/1000": (30.0, 300.0, 1000.0), "as z": "z"}
#: z nodes (D_d, M_d/D_d, K_d/D_d) near the soak's firings (K_d 0, M_d/D_d 0.135-0.2 s).
NODES = ((200.0, 0.2, 0.0), (400.0, 0.2, 0.0), (200.0, 0.1, 0.0), (100.0, 0.2, 0.0))


def _run(node, xy, stiffness: float, seed: int) -> dict:
    import app.simulation as simulation
    from app.sweep.classifier import classify
    from app.sweep.scenario import RunSpec, run_scenario

    d, lb, la = node
    original = simulation.section53_admittance

    def base():
        p = original()
        if xy is None:
            return p
        m, dd, k = (lb * d, d, la * d) if xy == "z" else xy
        return p.replace(M_d=np.array([m, m, p.M_d[2]]), D_d=np.array([dd, dd, p.D_d[2]]),
                         K_d=np.array([k, k, p.K_d[2]]))

    simulation.section53_admittance = base
    try:
        signals = run_scenario(RunSpec("z", d, lb, la, stiffness, seed))
    finally:
        simulation.section53_admittance = original
    v = classify(signals)
    m = v.metrics
    return {"verdict": v.verdict, **{k: round(float(m[k]), 4) for k in m
                                     if "band_rms" in k or k == "oscillation_index"}}


def coupling_study(nodes=NODES, stiffness: float = 0.0, seed: int = 0) -> list[dict]:
    """Each node of ``nodes`` with each x/y set (module docstring)."""
    out = []
    for node in nodes:
        for name, xy in XY_SETS.items():
            row = {"z": list(node), "stiffness": stiffness, "seed": seed, "xy": name,
                   **_run(node, xy, stiffness, seed)}
            print(row, flush=True)
            out.append(row)
    return out


__all__ = ["NODES", "XY_SETS", "coupling_study"]
