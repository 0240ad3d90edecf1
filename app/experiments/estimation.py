"""Table 2 / Figs. 4-5: the momentum observer against the ground truth and the F/T sensor.

Protocol (section 5.2, first segment): with the Table 1 admittance (K_d = 0)
and the observer's estimate feeding the admittance, a scripted human pushes
along x, then y, then z (each a push and a pull back), then twists about x
with x-rotation compliance switched on.  The estimate is compared with the
plant's ground-truth external wrench and with the wrist F/T sensor.
"""

from __future__ import annotations

import numpy as np


from app.choices import DEFAULT_OBSERVER_RECIPE
from app.simulation import Simulation, SimulationConfig, table1_admittance
from controller.robot import DEFAULT_ROBOT

from .arm import arm_summary
from .common import (error_stats, human_wrench, plant_parameters, push_and_return, run_protocol,
                     savefig, write_outputs)

#: Table 2 of the paper (x, y, z [N]; x rot. [N m]).
PAPER_TABLE2 = {
    "x": {"max_error": 5.53, "rms_error": 1.30, "rms_error_pct": 5.27},
    "y": {"max_error": 5.84, "rms_error": 1.40, "rms_error_pct": 7.22},
    "z": {"max_error": 4.12, "rms_error": 1.18, "rms_error_pct": 9.25},
    "rx": {"max_error": 0.37, "rms_error": 0.12, "rms_error_pct": 5.60, "max_error_pct": 17.94},
}
AXES = {"x": 0, "y": 1, "z": 2, "rx": 3}
#: Peak human wrench per phase, close to the paper's largest measured values.
PEAKS = {"x": 25.0, "y": 20.0, "z": 13.0, "rx": 1.5}


def scripted_pushes(time_scale: float = 1.0):
    """The human's wrench script and the time the torque phase starts [s]."""
    width = 2.0 * time_scale
    phase = 3.5 * width
    bumps = []
    start = 0.5 * time_scale
    for name in ("x", "y", "z", "rx"):
        bumps += push_and_return(AXES[name], PEAKS[name], start, width)
        start += phase
    rotation_start = 0.5 * time_scale + 3 * phase
    return bumps, rotation_start, start


def rotation_switch(sim: Simulation, rotation_start: float, time_scale: float = 1.0):
    """The protocol's ``on_tick(t)``: switches x-rotation compliance on once, 0.2 s
    (time-scaled) before the torque phase starts at ``rotation_start`` [s], so
    the admittance is rotation-compliant when the twist arrives."""
    state = {"on": False}

    def on_tick(t: float) -> None:
        if not state["on"] and t >= rotation_start - 0.2 * time_scale:
            sim.set_admittance(sim.admittance.with_rotation_compliance((True, False, False)))
            state["on"] = True

    return on_tick


def run(out: str, seed: int = 0, time_scale: float = 1.0, observer_model=None,
        model_error_seed: int | None = None, robot: str = DEFAULT_ROBOT,
        observer_recipe: str = DEFAULT_OBSERVER_RECIPE) -> dict:
    """The protocol on arm ``robot`` with ``observer_model`` (None: the arm's
    identified one, ``vdc-lab identify --robot NAME``, in ``observer_recipe``,
    ``app.choices.OBSERVER_RECIPES``; a given model must be of that recipe);
    the summary names both."""
    plant = plant_parameters(seed, model_error_seed, robot)
    sim = Simulation(
        SimulationConfig(plant=plant, admittance=table1_admittance(), force_source="observer",
                         robot=robot, observer_recipe=observer_recipe),
        observer_model=observer_model,
    )
    bumps, rotation_start, duration = scripted_pushes(time_scale)
    on_tick = rotation_switch(sim, rotation_start, time_scale)
    logs = run_protocol(sim, duration, lambda t: human_wrench(bumps, t), "estimation", on_tick)
    summary = {"experiment": "estimation", **arm_summary(robot, "estimation", observer_recipe), "seed": seed,
               "time_scale": time_scale, "axes": {}, "observer": observer_record(sim)}
    for name, k in AXES.items():
        summary["axes"][name] = {
            "vs_truth": error_stats(logs["f_est"][:, k], logs["f_true"][:, k]),
            "vs_sensor": error_stats(logs["f_est"][:, k], logs["f_sensor"][:, k]),
            "sensor_vs_truth": error_stats(logs["f_sensor"][:, k], logs["f_true"][:, k]),
            "paper_reported": PAPER_TABLE2[name],
            "unit": "N m" if name == "rx" else "N",
        }
    write_outputs(out, summary, logs)
    plot(out, logs)
    return summary


def observer_record(sim: Simulation) -> dict:
    """The observer model a run used: recipe, friction class and the joints whose
    load term the identification kept."""
    from app.observer_model import DEFAULT_FRICTION_MODEL

    fr = sim.observer.friction
    return {"recipe": sim.config.observer_recipe, "friction_class": DEFAULT_FRICTION_MODEL,
            "load_joints": [int(j) + 1 for j in np.flatnonzero(fr.load > 0)],
            "friction": fr.to_dict()}


def plot(out: str, logs: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = logs["t"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for ax, (name, k) in zip(axes, AXES.items()):
        ax.plot(t, logs["f_sensor"][:, k], color="0.6", lw=0.8, label="F/T sensor")
        ax.plot(t, logs["f_true"][:, k], color="k", lw=1.2, label="ground truth")
        ax.plot(t, logs["f_est"][:, k], color="tab:red", lw=1.0, ls="--", label="estimated")
        unit = "N m" if name == "rx" else "N"
        ax.set_ylabel(f"{'n' if name == 'rx' else 'f'}$_{name[-1]}$ [{unit}]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", ncol=3, fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Estimated vs. measured wrench at {E} (cf. Figs. 4 and 5)")
    savefig(fig, out, "fig4_5_estimation.png")
