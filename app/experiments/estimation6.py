"""Six-axis estimation: a random multisine wrench on all axes at once, while moving.

Protocol: the arm follows the section 5.3 sine (scenario ``"trajectory"``)
with a compliant admittance in translation (``K_d`` 400 / 400 / 200 N/m) and
a compliant orientation about all three axes; a human wrench acts on all six
axes at once, each a sum of ``N_SINES`` sines with random frequencies in
0.15-1.5 Hz and random phases, scaled to peaks of 10 N and 0.8 N m, faded in
and out over 1 s. The observer's estimate is compared with the ground truth,
Table 2 style (max and RMS error, RMS as % of the peak), on every axis, for
both observer recipes and for each model-error seed (a different robot:
inertia, k_f; each gets its own identified observer model, the shipped one
for the robot of ``assets/plant.json``). The summary names the worst seed.
"""

from __future__ import annotations

import dataclasses
import logging
import os

import numpy as np

from app.choices import OBSERVER_RECIPES
from app.observer_model import load_observer_model
from app.simulation import Simulation, SimulationConfig
from controller.admittance import AdmittanceParameters
from controller.robot import DEFAULT_ROBOT

from .arm import arm_summary
from .common import error_stats, plant_parameters, run_protocol, savefig, write_outputs

log = logging.getLogger(__name__)

AXES = ("fx", "fy", "fz", "nx", "ny", "nz")
#: Peak human wrench per axis [N, N m] and the band of the multisine [Hz].
PEAKS = (10.0, 10.0, 10.0, 0.8, 0.8, 0.8)
BAND_HZ = (0.15, 1.5)
N_SINES = 6
FADE_S = 1.0
DURATION_S = 30.0
#: Model-error seeds (robots) of the full run.
MODEL_ERROR_SEEDS = (0, 1, 2, 3, 4)
#: Targets: RMS error as % of the peak, forces and moments.
TARGET_PCT = {"force": 3.0, "moment": 5.0}


def interaction_admittance() -> AdmittanceParameters:
    """Compliant in translation and about all three rotation axes."""
    return AdmittanceParameters(
        M_d=np.array([25.0, 25.0, 12.5]),
        D_d=np.array([250.0, 250.0, 125.0]),
        K_d=np.array([400.0, 400.0, 200.0]),
        K_rot=np.full(3, 2.0),
    ).with_rotation_compliance((True, True, True))


@dataclasses.dataclass(frozen=True)
class Multisine:
    """``w_a(t) = s_a fade(t) sum_j sin(2 pi f_aj t + p_aj)`` per axis a."""

    freq: np.ndarray  # (6, N_SINES) [Hz]
    phase: np.ndarray  # (6, N_SINES) [rad]
    scale: np.ndarray  # (6,) [N or N m]
    duration: float

    @classmethod
    def random(cls, seed: int, duration: float) -> "Multisine":
        rng = np.random.default_rng([seed, 6])
        freq = rng.uniform(*BAND_HZ, (6, N_SINES))
        phase = rng.uniform(0.0, 2.0 * np.pi, (6, N_SINES))
        shape = cls(freq, phase, np.ones(6), duration)
        t = np.arange(0.0, duration, 1e-3)
        peak = np.abs(np.array([shape.value(s) for s in t[::10]])).max(axis=0)
        return cls(freq, phase, np.array(PEAKS) / peak, duration)

    def value(self, t: float) -> np.ndarray:
        """The wrench [N, N m] (6,) at time ``t`` [s]."""
        fade = min(1.0, t / FADE_S, max(0.0, (self.duration - t) / FADE_S))
        fade = 0.5 - 0.5 * np.cos(np.pi * max(fade, 0.0))
        return self.scale * fade * np.sin(2 * np.pi * self.freq * t + self.phase).sum(axis=1)


def _observer_model(params, recipe: str, shipped_seed: int, identify_s: float,
                    robot: str = DEFAULT_ROBOT, identified: dict | None = None):
    """The observer model of this robot of arm ``robot``: the shipped one, or
    identified now (once per robot: ``identified`` keeps each model-error
    seed's document for the other recipe)."""
    if params.model_error.seed == shipped_seed:
        return load_observer_model(recipe=recipe, robot=robot)
    from app.identification import run_identification
    from app.observer_model import observer_model_from_document

    identified = {} if identified is None else identified
    key = int(params.model_error.seed)
    if key not in identified:
        identified[key] = run_identification(identify_s, seed=0, plant_parameters=params,
                                             robot=robot).document
    return observer_model_from_document(identified[key], recipe, robot=robot)


def run_case(params, recipe: str, observer_model, seed: int, duration: float,
             robot: str = DEFAULT_ROBOT) -> dict:
    """One closed-loop run on arm ``robot``; the logs."""
    sim = Simulation(
        SimulationConfig(plant=params, admittance=interaction_admittance(),
                         force_source="observer", scenario="trajectory", observer_recipe=recipe,
                         robot=robot),
        observer_model=observer_model,
    )
    wrench = Multisine.random(seed, duration)
    return run_protocol(sim, duration, wrench.value, f"estimation6 {recipe}")


def axis_stats(logs: dict) -> dict:
    return {name: error_stats(logs["f_est"][:, k], logs["f_true"][:, k])
            for k, name in enumerate(AXES)}


def run(out: str, seed: int = 0, time_scale: float = 1.0, observer_model=None,
        model_error_seeds=MODEL_ERROR_SEEDS, identify_s: float = 60.0,
        robot: str = DEFAULT_ROBOT) -> dict:
    """All recipes x robots of arm ``robot``; writes ``summary.json``, the
    seed-0 log and a figure.

    ``observer_model`` is ignored (each recipe and robot loads or identifies
    its own: the arm's shipped model for its default model-error seed, an
    identification of ``identify_s`` [s] for each other seed); ``time_scale``
    scales the duration.
    """
    base = plant_parameters(seed, robot=robot)
    duration = DURATION_S * time_scale
    summary = {"experiment": "estimation6", **arm_summary(robot, "estimation6", None), "seed": seed,
               "time_scale": time_scale, "model_error_seeds": [int(s) for s in model_error_seeds],
               "identify_s_other_seeds": identify_s,
               "duration_s": duration, "peaks": dict(zip(AXES, PEAKS)), "band_hz": BAND_HZ,
               "ideal_sensors": base.simulation.ideal_sensors, "recipes": {}}
    shown, identified = None, {}
    for recipe in OBSERVER_RECIPES:
        per_seed = {}
        for me_seed in model_error_seeds:
            params = base.replace(model_error=base.model_error.replace(seed=int(me_seed)))
            model = _observer_model(params, recipe, base.model_error.seed, identify_s, robot,
                                    identified)
            logs = run_case(params, recipe, model, seed, duration, robot)
            per_seed[str(me_seed)] = axis_stats(logs)
            saturated = np.abs(logs["tau_motor"]) >= 0.999 * params.joints.torque_limit
            per_seed[str(me_seed)]["saturated_tick_fraction"] = float(saturated.any(axis=1).mean())
            if me_seed == model_error_seeds[0] and recipe == "identified":
                shown = logs
        worst = {name: max(per_seed.values(), key=lambda s: s[name]["rms_error_pct"])[name]
                 for name in AXES}
        worst_seed = {name: max(per_seed, key=lambda k: per_seed[k][name]["rms_error_pct"])
                      for name in AXES}
        summary["recipes"][recipe] = {"per_seed": per_seed, "worst": worst,
                                      "worst_seed": worst_seed}
    summary["targets_pct"] = TARGET_PCT
    summary["better_recipe"] = min(
        OBSERVER_RECIPES,
        key=lambda r: max(summary["recipes"][r]["worst"][a]["rms_error_pct"] for a in AXES))
    write_outputs(out, summary, shown)
    plot(out, shown)
    return summary


def plot(out: str, logs: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = logs["t"]
    fig, axes = plt.subplots(6, 1, figsize=(9, 12), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, AXES)):
        ax.plot(t, logs["f_true"][:, k], color="k", lw=1.0, label="ground truth")
        ax.plot(t, logs["f_est"][:, k], color="tab:red", lw=0.8, ls="--", label="estimated")
        ax.set_ylabel(f"{name} [{'N m' if name.startswith('n') else 'N'}]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", ncol=2, fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Six-axis multisine interaction while moving: estimate vs truth")
    os.makedirs(out, exist_ok=True)
    savefig(fig, out, "estimation6.png")
