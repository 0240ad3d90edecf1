"""z admittances the map calls stable, on the section 5.3 path instead of the sweep's approach.

The z map's runs (``app.sweep.scenario``) hold the tool at home and move x_d
by 2 cm along z once; the soak's "trajectory" scenario drives the tool along
the section 5.3 path (y +-0.1 m over 10 s, z +-0.08 m over 5 s,
``app.trajectory.SineTrajectory``) for as long as it lasts, whatever the
admittance. This runs a ``Simulation`` (default plant, observer-fed, the
controller's envelope limits on) with each ``CASES`` admittance: at rest for
``REST_S``, then on the path for ``PATH_S``; the watch
(``controller.oscillation.OscillationWatch``) rides along and the 20-80 Hz
band RMS of the tool velocity (zero-phase, vector norm) is given per second.
Variants: the path with its velocity and acceleration feed-forward zeroed
(``no_feedforward``: x_d moves, v_d = a_d = 0), and no path (``at_rest``).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from .watch_band import WATCH_BAND as _BAND


REST_S = 1.0
PATH_S = 8.0
#: (name, x/y M/D/K, z M/D/K): the soak's first firing (seed 0, 129.8 s) and map nodes near it.
CASES = (
    ("soak seed 0 at 129.8 s", (26.57, 495.8, 0.0), (70.66, 369.7, 0.0), (30.1, 222.8, 0.0)),
    ("z 20/200/0, x/y the same", (20.0, 200.0, 0.0), (20.0, 200.0, 0.0), (20.0, 200.0, 0.0)),
    ("z 40/200/0, x/y the same", (40.0, 200.0, 0.0), (40.0, 200.0, 0.0), (40.0, 200.0, 0.0)),
    ("z 40/200/0, x/y section 5.3", (200.0, 1000.0, 15000.0), (200.0, 1000.0, 15000.0),
     (40.0, 200.0, 0.0)),
    ("seed 0 at 129.8 s, z K_d 1000", (26.57, 495.8, 0.0), (70.66, 369.7, 0.0),
     (30.1, 222.8, 1000.0)),
)
VARIANTS = ("path", "no_feedforward", "at_rest")


def run_case(xy_x, xy_y, z, variant: str = "path") -> dict:
    from app.simulation import Simulation, SimulationConfig, table1_admittance
    from controller.oscillation import OscillationWatch

    (mx, dx, kx), (my, dy, ky), (mz, dz, kz) = xy_x, xy_y, z
    adm = table1_admittance().replace(M_d=np.array([mx, my, mz]), D_d=np.array([dx, dy, dz]),
                                      K_d=np.array([kx, ky, kz]))
    sim = Simulation(SimulationConfig(admittance=adm))
    watch, rows, fired = OscillationWatch(), [], []
    n_rest, n = int(REST_S * 1000), int((REST_S + PATH_S) * 1000)
    for k in range(n):
        if k == n_rest and variant != "at_rest":
            sim.set_scenario("trajectory")
            if variant == "no_feedforward":
                path, zero = sim.trajectory, np.zeros(3)
                sim.trajectory = type("Positions", (), {
                    "sample": lambda self, t: (path.sample(t)[0], zero, zero)})()
        meas = sim.step(np.zeros(6))
        if watch.update(meas.tool_velocity[:3], meas.human_wrench[:3]):
            fired.append(round(k * 1e-3, 2))
            watch.rearm()
        rows.append(meas.tool_velocity[:3].copy())
        speed = max(np.abs(meas.dq).max(), np.abs(meas.dphi).max())
        if not np.isfinite(speed) or speed > 20.0:
            break
    v = np.array(rows)
    band = np.linalg.norm(signal.sosfiltfilt(_BAND, v, axis=0), axis=1)
    per_s = [round(float(np.sqrt(np.mean(band[i:i + 1000] ** 2))) * 1e3, 1)
             for i in range(0, len(band) - 999, 1000)]
    return {"variant": variant, "band_rms_per_s_mm_s": per_s, "watch_fired_s": fired[:5],
            "firings": len(fired), "ran_s": round(len(v) * 1e-3, 3)}


def path_study(cases=CASES, variants=VARIANTS) -> list[dict]:
    out = []
    for name, x, y, z in cases:
        for variant in variants:
            row = {"case": name, "x": list(x), "y": list(y), "z": list(z), **run_case(x, y, z, variant)}
            print(row, flush=True)
            out.append(row)
    return out


__all__ = ["CASES", "VARIANTS", "path_study", "run_case"]
