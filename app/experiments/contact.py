"""Section 5.3 (Figs. 10 and 11, Table 3): compliant motion against an obstacle.

The tool follows x_d(t) = x0 + [0, 0.1 sin(pi t/5), 0.08 sin(2 pi t/5)] m for
two periods with Lambda_a = diag(15, 15, 6), Lambda_b = 0.2 I,
Lambda_c = diag(0.001, 0.001, 0.005) and f_d = 0, so it is stiff in x-y and
compliant in z (M_d, D_d, K_d = 40, 200, 1200 in z).  A horizontal obstacle
5.45 cm below x0 stops it in z.  The run is made twice: with the admittance
fed by the wrist F/T sensor and by the observer.

Table 3: M, D and K in z identified by least squares over the last contact
interval, from what a real robot measures (encoder positions, differenced and
filtered as in the controller) and the measured contact force.
"""

from __future__ import annotations

import os

import numpy as np
from scipy import signal

from controller.identification import identify_admittance

from app.simulation import Simulation, SimulationConfig, section53_admittance
from .common import plant_parameters, run_protocol, savefig, write_outputs

OBSTACLE_DEPTH = 0.0545  # obstacle surface below x0 [m]
PAPER_TABLE3 = {
    "desired": {"M": 40.0, "D": 200.0, "K": 1200.0},
    "sensor": {"M": 47.4, "D": 187.6, "K": 1228.8},
    "observer": {"M": 54.5, "D": 180.2, "K": 1288.6},
}
PAPER_MAX_Y_ERROR = 0.0025  # [m]
PAPER_DEEPEST_FORCE = 30.60  # [N]


def contact_intervals(contact: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [start, end) where ``contact`` is True."""
    edges = np.diff(np.concatenate([[0], contact.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def run(out: str, seed: int = 0, time_scale: float = 1.0, observer_model=None,
        model_error_seed: int | None = None) -> dict:
    adm = section53_admittance()
    base = plant_parameters(seed, model_error_seed)
    duration = 20.0 * time_scale
    summary = {"experiment": "contact", "seed": seed, "time_scale": time_scale, "runs": {},
               "desired": PAPER_TABLE3["desired"], "paper": PAPER_TABLE3}
    all_logs = {}
    for source in ("sensor", "observer"):
        sim = Simulation(
            SimulationConfig(plant=base, admittance=adm, force_source=source, scenario="trajectory"),
            observer_model=observer_model,
        )
        if time_scale != 1.0:
            sim.trajectory = type(sim.trajectory)(x0=sim.trajectory.x0, period=10.0 * time_scale)
        sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
        logs = run_protocol(sim, duration, lambda t: None, f"contact/{source}")
        result = analyse(logs, sim.plant.dt, adm)
        summary["runs"][source] = result
        write_outputs(os.path.join(out, source), result, logs)
        plot(os.path.join(out, source), logs, source)
        all_logs[source] = logs
    write_outputs(out, summary, all_logs["observer"])
    return summary


def identify_in_contact(logs: dict, sl: slice, dt: float, cutoff_hz: float = 5.0):
    """M, D, K in z over ``sl`` from what the robot itself measures (Table 3).

    The z error ``e = x - x_d`` comes from the encoders' forward kinematics;
    its velocity and acceleration from differencing it, as the controller
    does; the force from the F/T sensor.  Offline, like the paper's least
    squares, every one of these signals goes through the same zero-phase
    4th-order Butterworth low-pass at the paper's 5 Hz over the whole run
    before the contact interval is cut out: eq. (18) is linear, so filtering
    all signals alike keeps it exact while it removes the differentiation
    noise (which would otherwise bias M and D toward zero), and filtering
    the whole run keeps the filter's edge effects away from the interval.
    """
    e = logs["x"][:, 2] - logs["x_d"][:, 2]
    de = np.gradient(e, dt)
    dde = np.gradient(de, dt)
    sos = signal.butter(4, cutoff_hz, fs=1.0 / dt, output="sos")
    z = signal.sosfiltfilt(sos, np.column_stack([e, de, dde, logs["f_sensor"][:, 2]]), axis=0)
    return identify_admittance(z[sl, 0], z[sl, 1], z[sl, 2], z[sl, 3])


def analyse(logs: dict, dt: float, adm) -> dict:
    contact = logs["contact"].astype(bool)
    intervals = [iv for iv in contact_intervals(contact) if iv[1] - iv[0] > 50]
    result: dict = {"contact_intervals_s": [(float(logs["t"][a]), float(logs["t"][b - 1]))
                                            for a, b in intervals]}
    if not intervals:
        result["error"] = "no contact happened"
        return result
    y_err = logs["x"][:, 1] - logs["x_d"][:, 1]
    result["max_y_error_in_contact"] = float(np.max(np.abs(y_err[contact])))
    result["paper_max_y_error"] = PAPER_MAX_Y_ERROR
    # Last interval, trimmed by 50 ms at each end to keep the impact transients out.
    a, b = intervals[-1]
    trim = int(0.05 / dt)
    sl = slice(a + trim, b - trim)
    f_meas = logs["f_sensor"][:, 2]
    m, d, k = identify_in_contact(logs, sl, dt)
    desired_mdk = {"M": float(adm.M_d[2]), "D": float(adm.D_d[2]), "K": float(adm.K_d[2])}
    result["table3"] = {
        "identified": {"M": m, "D": d, "K": k},
        "error_pct": {
            "M": 100 * abs(m - desired_mdk["M"]) / desired_mdk["M"],
            "D": 100 * abs(d - desired_mdk["D"]) / desired_mdk["D"],
            "K": 100 * abs(k - desired_mdk["K"]) / desired_mdk["K"],
        },
        "interval_s": [float(logs["t"][sl.start]), float(logs["t"][sl.stop - 1])],
    }
    # The paper's 30.60 N check at the deepest desired point of that interval.
    i = a + int(np.argmin(logs["x_d"][a:b, 2]))
    predicted = desired_mdk["K"] * (logs["x"][i, 2] - logs["x_d"][i, 2])
    # The full eq. (18) at that instant also has the M_d term: x_d accelerates there.
    acc_d = (logs["x_d"][i + 1, 2] - 2 * logs["x_d"][i, 2] + logs["x_d"][i - 1, 2]) / dt**2
    predicted_full = predicted - desired_mdk["M"] * acc_d
    result["deepest_point"] = {
        "t": float(logs["t"][i]),
        "x_d_z": float(logs["x_d"][i, 2]),
        "x_z": float(logs["x"][i, 2]),
        "predicted_force_eq18": float(predicted),
        "predicted_force_eq18_with_inertia": float(predicted_full),
        "measured_force": float(f_meas[i]),
        "paper_predicted": PAPER_DEEPEST_FORCE,
    }
    return result


def plot(out: str, logs: dict, source: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = logs["t"]
    fig = plt.figure(figsize=(11, 5))
    ax_path = fig.add_subplot(1, 2, 1)
    ax_path.plot(100 * logs["x_d"][:, 1], 100 * logs["x_d"][:, 2], "k--", lw=1, label="desired")
    ax_path.plot(100 * logs["x"][:, 1], 100 * logs["x"][:, 2], "tab:blue", lw=1.2, label="actual")
    ax_path.set_xlabel("y [cm]")
    ax_path.set_ylabel("z [cm]")
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.legend(fontsize=8)
    ax_path.grid(alpha=0.3)
    ax_err = fig.add_subplot(2, 2, 2)
    ax_err.plot(t, 1000 * (logs["x"][:, 1] - logs["x_d"][:, 1]), "tab:blue")
    ax_err.set_ylabel("y error [mm]")
    ax_err.grid(alpha=0.3)
    ax_f = fig.add_subplot(2, 2, 4, sharex=ax_err)
    ax_f.plot(t, logs["f_sensor"][:, 2], color="0.5", lw=0.8, label="F/T sensor")
    ax_f.plot(t, logs["f_est"][:, 2], "tab:red", lw=1.0, label="estimated")
    ax_f.plot(t, logs["f_true"][:, 2], "k", lw=0.8, ls=":", label="ground truth")
    ax_f.set_ylabel("contact force z [N]")
    ax_f.set_xlabel("t [s]")
    ax_f.legend(fontsize=8)
    ax_f.grid(alpha=0.3)
    fig_no = 10 if source == "sensor" else 11
    fig.suptitle(f"Compliant motion/force with the {source}'s force (cf. Fig. {fig_no})")
    savefig(fig, out, f"fig{fig_no}_contact_{source}.png")
