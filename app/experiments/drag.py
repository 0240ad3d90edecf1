"""Section 5.2, second segment (Figs. 7 and 8): trajectory following under a human force.

With K_d = 0 the tool should move as the admittance (18) says.  The "fitted"
force is (18) evaluated on the measured motion with the desired parameters,
``f_fit = M_d x_ddot + D_d x_dot`` (f_d = 0, x_d = x(0)); the paper reports the
RMS difference between it and the estimated force.  Velocities come from the
encoders through the Jacobian and accelerations by differencing them and the
controller's 5 Hz filter: what a real robot has.

Run 1 pushes along x, y and z with the orientation held; run 2 twists about x
with x-rotation compliance (Table 1's rotational column).
"""

from __future__ import annotations

import os

import numpy as np

from controller.robot import DEFAULT_ROBOT

from app.choices import DEFAULT_CONTROLLER, DEFAULT_OBSERVER_RECIPE
from app.simulation import Simulation, SimulationConfig, table1_admittance
from .arm import arm_summary
from .common import (human_wrench, plant_parameters, push_and_return, run_protocol, savefig,
                     write_outputs)
from .estimation import AXES, PEAKS
from .motion import measured_motion

PAPER_RMS = {"x": 1.74, "y": 1.19, "z": 0.73, "rx": 0.088}


def run(out: str, seed: int = 0, time_scale: float = 1.0, observer_model=None,
        model_error_seed: int | None = None, controller: str = DEFAULT_CONTROLLER,
        robot: str = DEFAULT_ROBOT, observer_recipe: str = DEFAULT_OBSERVER_RECIPE) -> dict:
    """Table 1's free drag by law ``controller`` (``app.controllers``) on arm
    ``robot`` (``app.experiments.arm``: the summary records its observer
    model, its recipe ``observer_recipe``, and envelope check; a given
    ``observer_model`` must be of that recipe)."""
    plant = plant_parameters(seed, model_error_seed, robot)
    adm = table1_admittance()
    width = 2.0 * time_scale
    phase = 3.5 * width
    summary = {"experiment": "drag", **arm_summary(robot, "drag", observer_recipe), "controller": controller,
               "seed": seed, "time_scale": time_scale, "axes": {}}
    all_logs = {}
    runs = {
        "translation": (adm, ["x", "y", "z"]),
        "rotation": (adm.with_rotation_compliance((True, False, False)), ["rx"]),
    }
    for run_name, (params, axes) in runs.items():
        sim = Simulation(
            SimulationConfig(plant=plant, admittance=params, force_source="observer",
                             controller=controller, robot=robot,
                             observer_recipe=observer_recipe),
            observer_model=observer_model,
        )
        bumps, start = [], 0.5 * time_scale
        for name in axes:
            bumps += push_and_return(AXES[name], PEAKS[name], start, width)
            start += phase
        logs = run_protocol(sim, start, lambda t: human_wrench(bumps, t), f"drag/{run_name}")
        motion = measured_motion(logs, sim.plant.dt, rotation=run_name == "rotation")
        if run_name == "translation":
            fitted = params.M_d * motion["acc"] + params.D_d * motion["vel"] + params.K_d * motion["pos"]
            logs["f_fit"] = fitted
            for name in axes:
                k = AXES[name]
                diff = logs["f_est"][:, k] - fitted[:, k]
                summary["axes"][name] = {
                    "rms_est_minus_fit": float(np.sqrt(np.mean(diff**2))),
                    "peak_force": float(np.max(np.abs(logs["f_true"][:, k]))),
                    "displacement_range": float(np.ptp(logs["x"][:, k])),
                    "paper_rms": PAPER_RMS[name],
                    "unit": "N",
                }
        else:
            fitted = params.M_rot[0] * motion["acc"][:, 0] + params.D_rot[0] * motion["vel"][:, 0]
            logs["f_fit"] = np.column_stack([fitted, np.zeros((len(fitted), 2))])
            diff = logs["f_est"][:, 3] - fitted
            summary["axes"]["rx"] = {
                "rms_est_minus_fit": float(np.sqrt(np.mean(diff**2))),
                "peak_torque": float(np.max(np.abs(logs["f_true"][:, 3]))),
                "rotation_range": float(np.ptp(logs["rot"][:, 0])),
                "paper_rms": PAPER_RMS["rx"],
                "unit": "N m",
            }
        sub = os.path.join(out, run_name)
        write_outputs(sub, {"run": run_name}, logs)
        all_logs[run_name] = logs
    write_outputs(out, summary, {f"{r}_{k}": v for r, lg in all_logs.items() for k, v in lg.items()}
                  | all_logs["translation"])
    plot(out, all_logs)
    return summary


def plot(out: str, all_logs: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lg = all_logs["translation"]
    t = lg["t"]
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for k, (name, color) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
        a.plot(t, 100 * (lg["x"][:, k] - lg["x"][0, k]), color=color, label=f"{name}")
        b.plot(t, lg["f_est"][:, k], color=color, label=f"estimated f{name}")
        b.plot(t, lg["f_fit"][:, k], color=color, ls=":", label=f"fitted f{name}")
    a.set_ylabel("displacement [cm]")
    b.set_ylabel("force [N]")
    b.set_xlabel("t [s]")
    a.legend(ncol=3, fontsize=8)
    b.legend(ncol=3, fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle("Trajectory following under a human force (cf. Fig. 7)")
    savefig(fig, out, "fig7_drag_translation.png")

    lg = all_logs["rotation"]
    t = lg["t"]
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    a.plot(t, np.rad2deg(lg["rot"][:, 0]), color="tab:purple")
    a.set_ylabel("rotation about x [deg]")
    b.plot(t, lg["f_est"][:, 3], color="tab:purple", label="estimated")
    b.plot(t, lg["f_fit"][:, 0], color="k", ls=":", label="fitted")
    b.set_ylabel("torque about x [N m]")
    b.set_xlabel("t [s]")
    b.legend(fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle("Orientation compliance under a human torque (cf. Fig. 8)")
    savefig(fig, out, "fig8_drag_rotation.png")
