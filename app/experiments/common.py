"""Shared pieces of the experiments: scripted human wrenches, logging, outputs."""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from controller.errors import SimulationDiverged

from app.simulation import Simulation

log = logging.getLogger(__name__)

#: Field names and units of every experiment's ``log.npz`` (see the README).
LOG_FIELDS = {
    "t": "time [s]",
    "f_true": "ground-truth external wrench at {E}, world axes [N, N m] (N x 6)",
    "f_sensor": "wrist F/T sensor reading at {E}, world axes [N, N m] (N x 6)",
    "f_est": "observer estimate at {E}, world axes [N, N m] (N x 6)",
    "f_human": "scripted human wrench at {E}, world axes [N, N m] (N x 6)",
    "x": "tool position {E}, world [m] (N x 3)",
    "x_d": "desired tool position, world [m] (N x 3)",
    "v": "tool linear velocity from the encoders (J dq), world [m/s] (N x 3)",
    "a_ctrl": "the controller's filtered tool acceleration (the x_ddot of eq. 19) [m/s^2] (N x 3)",
    "xd_dot": "desired tool velocity [m/s] (N x 3)",
    "xd_ddot": "desired tool acceleration [m/s^2] (N x 3)",
    "rot": "tool rotation vector from the start orientation, world [rad] (N x 3)",
    "contact": "tool touches the obstacle (N, bool)",
    "q": "link-side joint angles [rad] (N x 7)",
    "dq": "link-side joint velocities [rad/s] (N x 7)",
    "phi": "motor-side joint angles [rad] (N x 7)",
    "tau_t": "measured joint torques [N m] (N x 7)",
    "tau_motor": "commanded motor torques [N m] (N x 7)",
    "kf_hat": "adapted joint stiffness [N m/rad] (N x 7)",
}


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


def rotation_vector(r_ref: np.ndarray, r: np.ndarray) -> np.ndarray:
    """World-axes rotation vector of ``r`` relative to ``r_ref`` [rad]."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r @ r_ref.T).as_rotvec()


def run_protocol(
    sim: Simulation,
    duration: float,
    wrench_at: callable,
    desc: str,
    on_tick: callable | None = None,
) -> dict[str, np.ndarray]:
    """Run ``sim`` for ``duration`` [s] with human wrench ``wrench_at(t)``; log every tick."""
    n = int(round(duration / sim.plant.dt))
    logs = {k: [] for k in LOG_FIELDS}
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
            logs["t"].append(meas.t - t0)
            logs["f_true"].append(meas.f_ext_true)
            logs["f_sensor"].append(meas.ft_wrench)
            logs["f_est"].append(sim.f_est)
            logs["f_human"].append(sim.human)
            logs["x"].append(meas.tool_position)
            logs["x_d"].append(sim.x_d)
            logs["v"].append(meas.tool_velocity[:3])
            logs["a_ctrl"].append(np.array(sim.controller.tool_acceleration[:3]))
            logs["xd_dot"].append(sim.v_d)
            logs["xd_ddot"].append(sim.a_d)
            logs["rot"].append(rotation_vector(r0, meas.tool_rotation))
            logs["contact"].append(meas.in_contact)
            logs["q"].append(meas.q)
            logs["dq"].append(meas.dq)
            logs["phi"].append(meas.phi)
            logs["tau_t"].append(meas.tau_t)
            logs["tau_motor"].append(sim.tau)
            logs["kf_hat"].append(np.array(sim.controller.kf_hat, dtype=float))
            if k % 100 == 99:
                bar.update(100)
    return {k: np.asarray(v) for k, v in logs.items()}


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
