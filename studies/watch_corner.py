"""The corner where the soak's watch fires, on the soak's path: z map nodes, and one axis at a time.

The soak's watch firings that were not the soft joint limit had the tool on
the section 5.3 path (or in free drag), z ``K_d = 0`` and ``M_d / D_d``
0.186-0.197 s, with x and y soft as the soak draws them; the z map
(``assets/envelope.json``) admits them. This runs a ``Simulation`` (the
default plant with model-error and noise seed ``seed``, observer-fed, the
admittance limits opened as the sweep opens them, so that the map's refusals do not stop a
node being measured) with the admittances of each ``STUDIES`` grid
(``CornerGrid``: z on and between the z map's nodes, x/y from ``XY_SETS``, or
one axis at the node and the others low): ``REST_S`` at rest at home, then the section 5.3 path
(``app.trajectory.SineTrajectory``: y +-0.1 m over 10 s, z +-0.08 m over
5 s) for ``PATH_S``. The stability watch (``controller.oscillation``) rides
along, observing only; the tool velocity's 20-80 Hz band RMS (zero-phase,
vector norm, the envelope classifier's signal) is given per second of the
path and as its largest after the first ``SETTLE_S`` of the path (the path's
start, a step in the feed-forward velocity, rings down in every run), with
the band's peak frequency there.

Run: ``uv run vdc-lab study watch_corner --out static/report/watch --seed S``
(``watch_corner_seedS.json``).
"""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass

import numpy as np
from scipy import signal

from .watch_band import WATCH_BAND as _BAND

REST_S = 0.5
PATH_S = 10.0
#: Seconds of the path left out of ``band_rms_max_mm_s`` (the start's ringing).
SETTLE_S = 2.0
#: x/y (M_d, D_d, K_d) per axis: as z (a draw the x/y envelope accepts), the soak's at its
#: first path firing (seed 0, 129.8 s), or "low": z's D_d and K_d at M_d/D_d = ``LOW_LAMBDA_B``.
XY_SETS = {"as z": None, "soak seed 0 at 129.8 s": ((26.57, 495.8, 0.0), (70.66, 369.7, 0.0)),
           "low": "low"}
#: M_d/D_d [s] of the "low" x/y set and of z in ``z_low`` studies (the map's node below 0.1 s).
LOW_LAMBDA_B = 0.05


@dataclass(frozen=True)
class CornerGrid:
    """One study's runs: every (D_d [N s/m], M_d/D_d [s], K_d [N/m]) of the grid on z with x/y
    ``xy`` (``XY_SETS``); ``z_low``: x/y take the node and z its D_d, K_d at ``LOW_LAMBDA_B``;
    ``only_axis`` "x" or "y" (with ``z_low``): only that axis takes the node, the other the low value."""

    D_d: tuple
    Lambda_b: tuple
    K_d: tuple
    xy: str = "as z"
    z_low: bool = False
    only_axis: str = ""


#: The studies (``--only``): the coarse corner (the soak draws D_d 60-600, M_d/D_d <= 0.2, K_d
#: 0/200/1000), finer steps where it turns, the soak's own x/y, and which axis rings.
STUDIES = {
    "as_z": CornerGrid((100.0, 200.0, 400.0, 600.0), (0.125, 0.15, 0.175, 0.2), (0.0, 200.0)),
    "fine": CornerGrid((100.0, 200.0, 400.0), (0.18, 0.185, 0.19, 0.195), (0.0,)),
    "soak_xy": CornerGrid((100.0, 200.0, 400.0), (0.175, 0.2), (0.0,), "soak seed 0 at 129.8 s"),
    "xy_low": CornerGrid((100.0, 200.0, 400.0), (0.175, 0.2), (0.0,), "low"),
    "z_low": CornerGrid((100.0, 200.0, 400.0), (0.175, 0.2), (0.0,), "as z", True),
    "stiff": CornerGrid((200.0, 400.0, 800.0), (0.175, 0.2), (1000.0,)),
    "beyond": CornerGrid((200.0, 400.0, 800.0), (0.3,), (0.0,)),
    "wide": CornerGrid((50.0, 800.0), (0.175, 0.2), (0.0,)),
    "d50": CornerGrid((50.0,), (0.125, 0.15), (0.0,)),
    "fine_wide": CornerGrid((600.0, 800.0, 1600.0), (0.19,), (0.0,)),
    "x_only": CornerGrid((200.0,), (0.175, 0.2), (0.0,), "as z", True, "x"),
    "y_only": CornerGrid((200.0,), (0.175, 0.2), (0.0,), "as z", True, "y"),
}


def run_node(z, xy, seed: int) -> dict:
    """One z admittance ``z`` = (M_d, D_d, K_d) with x/y ``xy`` (None: as z) on the path."""
    from app.plant import load_default_plant_parameters
    from app.simulation import Simulation, SimulationConfig, table1_admittance
    from app.sweep.scenario import SWEEP_GAINS_LIMITS
    from controller.hierarchical import VdcGains
    from controller.oscillation import OscillationWatch

    if isinstance(xy, str):
        xy = ((LOW_LAMBDA_B * z[1], z[1], z[2]),) * 2
    x, y = (z, z) if xy is None else xy
    adm = table1_admittance().replace(M_d=np.array([x[0], y[0], z[0]]),
                                      D_d=np.array([x[1], y[1], z[1]]),
                                      K_d=np.array([x[2], y[2], z[2]]))
    plant = load_default_plant_parameters()
    plant = plant.replace(model_error=plant.model_error.replace(seed=seed),
                          simulation=plant.simulation.replace(noise_seed=seed))
    gains = VdcGains.for_robot("gen3").replace(limits=SWEEP_GAINS_LIMITS)
    sim = Simulation(SimulationConfig(plant=plant, admittance=adm, gains=gains,
                                      rendering_limits=False))
    watch, rows, fired = OscillationWatch(), [], []
    n_rest, n = int(REST_S * 1000), int((REST_S + PATH_S) * 1000)
    for k in range(n):
        if k == n_rest:
            sim.set_scenario("trajectory")
        meas = sim.step(np.zeros(6))
        if watch.update(meas.tool_velocity[:3], meas.human_wrench[:3]):
            fired.append(round(k * 1e-3 - REST_S, 2))
            watch.rearm()
        rows.append(meas.tool_velocity[:3].copy())
        if not np.all(np.isfinite(meas.dq)) or np.abs(meas.dq).max() > 20.0:
            break
    v = np.array(rows)[n_rest:]
    filtered = signal.sosfiltfilt(_BAND, v, axis=0)
    band = np.linalg.norm(filtered, axis=1)
    per_s = [float(np.sqrt(np.mean(band[i:i + 1000] ** 2))) * 1e3
             for i in range(0, len(band) - 999, 1000)]
    settled = filtered[int(SETTLE_S * 1000):]
    f, p = signal.welch(settled, fs=1000.0, nperseg=1024, axis=0) if len(settled) >= 1024 \
        else (np.array([0.0]), np.zeros((1, 3)))
    peak = float(f[int(np.argmax(p.sum(axis=1)))])
    return {"band_rms_per_s_mm_s": [round(r, 1) for r in per_s],
            "band_rms_max_mm_s": round(max(per_s[int(SETTLE_S):], default=float("nan")), 1),
            "peak_hz": round(peak, 1), "watch_fired_s": fired[:5], "firings": len(fired),
            "ran_s": round(len(v) * 1e-3, 3)}


def corner_study(grid: CornerGrid, seed: int = 0, progress: str | None = None) -> list[dict]:
    """Every node of ``grid`` (``CornerGrid``) on the path (module docstring)."""
    import json

    out = []
    for d, lb, k in itertools.product(grid.D_d, grid.Lambda_b, grid.K_d):
        z, xy, name = (round(lb * d, 6), d, k), XY_SETS[grid.xy], grid.xy
        if grid.z_low:
            node, z = z, (round(LOW_LAMBDA_B * d, 6), d, k)
            xy = (node if grid.only_axis != "y" else z, node if grid.only_axis != "x" else z)
            which = grid.only_axis or "x/y"
            name = f"{which} {lb * d:g}/{d:g}/{k:g}, the others at {LOW_LAMBDA_B} s"
        row = {"z": list(z), "Lambda_b": lb, "xy": name, "seed": seed, **run_node(z, xy, seed)}
        print(row, flush=True)
        out.append(row)
        if progress:
            with open(progress, "w") as fh:
                json.dump(out, fh, indent=0)
    return out


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .study_runner import run_named_studies

    seed = 0 if seed is None else int(seed)
    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study watch_corner --out {out} --seed {seed}",
              "seed": seed, "rest_s": REST_S, "path_s": PATH_S, "settle_s": SETTLE_S}
    return run_named_studies(out, only, tuple(STUDIES), lambda name: corner_study(
        STUDIES[name], seed, progress=os.path.join(out, f"watch_corner_{name}_seed{seed}.partial.json")),
                             f"watch_corner_seed{seed}.json", header)


__all__ = ["STUDIES", "XY_SETS", "CornerGrid", "corner_study", "run_node", "run_study"]
