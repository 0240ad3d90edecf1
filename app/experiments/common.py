"""Shared pieces of the experiments: scripted human wrenches, logging, outputs."""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from controller.errors import SimulationDiverged
from controller.robot import DEFAULT_ROBOT

from app.runtime.record import EXPERIMENT_FIELDS, PER_JOINT, select
from app.simulation import Simulation

log = logging.getLogger(__name__)

#: Field names and units of every experiment's ``log.npz`` (the tick-record
#: schema, ``app.runtime.record``; the README's table is generated from it).
LOG_FIELDS = {f.name: f"{f.description} [{f.unit}] ({f.shape_text()})"
              for f in select(EXPERIMENT_FIELDS)}


@dataclass(frozen=True)
class Bump:
    """A raised-cosine pulse of a human wrench component.

    Attributes:
        axis: 0..5 = fx, fy, fz, nx, ny, nz.
        peak: peak value [N or N m] (sign gives the direction).
        start: start time [s].
        duration: pulse length [s].
    """

    axis: int
    peak: float
    start: float
    duration: float

    def value(self, t: float) -> float:
        s = (t - self.start) / self.duration
        if s <= 0.0 or s >= 1.0:
            return 0.0
        return self.peak * 0.5 * (1.0 - np.cos(2.0 * np.pi * s))


def push_and_return(axis: int, peak: float, start: float, width: float) -> list[Bump]:
    """A push along +axis, a pause, then the same pull back (the tool returns)."""
    return [Bump(axis, peak, start, width), Bump(axis, -peak, start + 1.5 * width, width)]


def human_wrench(bumps: list[Bump], t: float) -> np.ndarray:
    w = np.zeros(6)
    for b in bumps:
        w[b.axis] += b.value(t)
    return w


def plant_parameters(seed: int, model_error_seed: int | None = None, robot: str = DEFAULT_ROBOT):
    """The default plant of arm ``robot`` (``assets/plant.json`` on the Gen3,
    ``PlantParameters.for_robot`` on another) with sensor-noise ``seed``;
    ``model_error_seed`` (``model_error.seed``) picks another robot of that
    arm (another inertial model error; None keeps the default one)."""
    from app.plant import PlantParameters, load_default_plant_parameters

    plant = (load_default_plant_parameters() if robot == DEFAULT_ROBOT
             else PlantParameters.for_robot(robot)).with_seed(seed)
    if model_error_seed is None:
        return plant
    return plant.replace(model_error=plant.model_error.replace(seed=int(model_error_seed)))


def run_protocol(
    sim: Simulation,
    duration: float,
    wrench_at: callable,
    desc: str,
    on_tick: callable | None = None,
) -> dict[str, np.ndarray]:
    """Run ``sim`` for ``duration`` [s] with human wrench ``wrench_at(t)``; log every tick.

    Returns the ``EXPERIMENT_FIELDS`` of the tick-record schema, one row per
    tick: ``t`` from the protocol's start, ``rot`` from its start orientation.
    """
    from scipy.spatial.transform import Rotation

    n = int(round(duration / sim.plant.dt))
    fields = [f for f in select(EXPERIMENT_FIELDS) if f.sample is not None]
    # Per-joint fields take the arm's joints (the schema's shapes are the Gen3's 7).
    joints = (sim.robot.n_joints,)
    logs = {f.name: np.zeros((n, *(joints if f.name in PER_JOINT else f.shape))) for f in fields}
    writers = [(logs[f.name], f.sample) for f in fields]
    rotations = np.zeros((n, 3, 3))
    r0 = sim.meas.tool_rotation.copy()
    t0 = sim.meas.t
    with tqdm(total=n, desc=desc, unit="tick", mininterval=0.5, leave=False) as bar:
        for k in range(n):
            t = sim.meas.t - t0
            if on_tick is not None:
                on_tick(t)
            meas = sim.step(wrench_at(t))
            if not np.all(np.isfinite(meas.q)):
                raise SimulationDiverged(f"{desc}: the simulation diverged at t = {t:.3f} s")
            for array, sample in writers:
                array[k] = sample(meas, sim)
            rotations[k] = meas.tool_rotation
            if k % 100 == 99:
                bar.update(100)
    logs["t"] -= t0
    logs["rot"] = Rotation.from_matrix(rotations @ r0.T).as_rotvec().reshape(n, 3)
    for f in fields:
        if f.dtype == "bool":
            logs[f.name] = logs[f.name].astype(bool)
    return {name: logs[name] for name in EXPERIMENT_FIELDS}


def error_stats(estimate: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """Max and RMS of ``estimate - reference``, and each as % of max |reference|."""
    err = estimate - reference
    peak = float(np.max(np.abs(reference)))
    max_err = float(np.max(np.abs(err)))
    rms = float(np.sqrt(np.mean(err**2)))
    return {
        "max_error": max_err,
        "rms_error": rms,
        "peak": peak,
        "max_error_pct": 100.0 * max_err / peak if peak > 0 else float("nan"),
        "rms_error_pct": 100.0 * rms / peak if peak > 0 else float("nan"),
    }


def write_summary(out: str, summary: dict) -> None:
    """``out/summary.json`` (numpy values as plain JSON)."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2, default=json_default)


def write_outputs(out: str, summary: dict, logs: dict[str, np.ndarray]) -> None:
    """``summary.json`` and the per-tick ``log.npz`` (generated data, not kept in git)."""
    write_summary(out, summary)
    np.savez_compressed(os.path.join(out, "log.npz"), **logs)
    log.info("wrote %s", out)


def json_default(obj):
    """``json.dump``'s ``default`` for numpy arrays and scalars."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def savefig(fig, out: str, name: str) -> str:
    path = os.path.join(out, name)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
