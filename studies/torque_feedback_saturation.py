"""Why the torque-feedback impedance saturated on every envelope node: ``vdc-lab study torque_feedback_saturation``.

The envelope sweep's section 5.3 z node (``app.sweep.scenario``: D_d 200 N s/m,
Lambda_b 0.2 s, Lambda_a 6 1/s, free space, seed 0, observer-fed; x and y keep
section 5.3's D_d 1000 N s/m, K_d 15 kN/m, as on every node) run with
``torque_feedback_impedance`` at ``B_th / B`` = ``SWEPT_RATIO``, the ratio the
comparison's envelope ran (the law's default before the tuning grid took in
more damping, docs/controllers.md):

* ``node``: the whole run (3.1 s), classified as the sweep classifies it
  (``app.sweep.classifier``), and per joint the share of ticks at 99 % of
  the peak torque and the first such tick;
* ``cases``: its first ``SECONDS`` (the settle at home, 0.2 s, the approach
  and the dwell, up to the push), one change at a time: the sensors made exact one kind at
  a time, the torque loop's ``B_th / B`` and ``zeta_J``, and the x, y damping
  the law multiplies. Per case: the share of ticks at a limit, when and on
  which joint the first one falls, each joint's largest ``|tau| / peak``, the
  frequency of the first saturating joint's torque (Welch peak), and the
  **motor-side damping per tick** of each joint, ``(B / B_th) (J^T D J)_jj dt
  / B_j``: the task damping ``D`` that ``u`` carries, amplified by the torque
  feedback's gain, against the plant's rotor inertia ``B_j`` (a rotor under
  velocity feedback sampled and held every tick is unstable beyond 2, sooner on
  a lagging speed);
* ``nodes``: every z node of the comparison's envelope grid in free space and
  against the design surface, run and classified as the sweep does, with the
  law as it is built now (its default ``B_th / B``).
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
from scipy import signal

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

FILENAME = "torque_feedback_saturation.json"
LAW = "torque_feedback_impedance"
#: Simulated length of each case [s]: the settle (0.2 s), the approach (0.5 s) and
#: the dwell (0.4 s), up to the push.
SECONDS = 1.1
#: The sweep node: D_d [N s/m], Lambda_b [s], Lambda_a [1/s]; free space, seed 0.
POINT = (200.0, 0.2, 6.0)
#: |tau| / peak counted as saturated (the classifier's ``saturation_level``).
LEVEL = 0.99
#: ``B_th / B`` of ``node`` and ``cases``: the one the comparison's envelope ran.
SWEPT_RATIO = 0.2


def _spec():
    from app.sweep.scenario import RunSpec

    return RunSpec("z", *POINT, 0.0, 0, controller=LAW)


def _plant(**groups):
    """A change of the plant: ``group={field: value}``."""
    def change(plant):
        for name, values in groups.items():
            plant = plant.replace(**{name: getattr(plant, name).replace(**values)})
        return plant
    return change, None, None


def _loop(**settings):
    """A change of the torque loop (``TorqueFeedbackSettings`` from ``SWEPT_RATIO``)."""
    return None, settings, None


def _xy_damping(d_d):
    """x and y at ``d_d`` [N s/m] with z's Lambda_b and Lambda_a (as the z node)."""
    def change(admittance):
        d = np.array(admittance.D_d, dtype=float)
        d[:2] = d_d
        return admittance.replace(D_d=d, M_d=POINT[1] * d, K_d=POINT[2] * d)
    return None, None, change


_EXACT_TORQUE = {"noise": 0.0, "bias": 0.0, "drift": 0.0, "resolution": np.zeros(7)}

#: name -> (plant change, torque-loop settings, admittance change); None: as swept.
CASES = {
    f"as swept (B_th / B {SWEPT_RATIO:g})": (None, None, None),
    "ideal sensors": _plant(simulation={"ideal_sensors": True}),
    "motor encoders unquantised": _plant(encoders={"motor_resolution": 0.0}),
    "link encoders unquantised": _plant(encoders={"link_resolution": 0.0}),
    "torque sensors exact": _plant(torque_sensors=_EXACT_TORQUE),
    "velocity low-pass 450 Hz": _plant(encoders={"velocity_cutoff_hz": 450.0}),
    "zeta_J 0": _loop(damping_ratio=0.0),
    "B_th / B 0.3": _loop(inertia_ratio=0.3),
    "B_th / B 0.5": _loop(inertia_ratio=0.5),
    "B_th / B 0.7": _loop(inertia_ratio=0.7),
    "B_th / B 1 (no torque feedback)": _loop(inertia_ratio=1.0),
    "x, y D_d 200 N s/m": _xy_damping(200.0),
    "x, y D_d 200 N s/m, motor encoders unquantised": (
        _plant(encoders={"motor_resolution": 0.0})[0], None, _xy_damping(200.0)[2]),
}


def _swept_law(sim, **settings):
    """The law on ``sim``'s loop at ``SWEPT_RATIO`` with ``settings`` changed, not started."""
    from controller.torque_feedback import TorqueFeedbackSettings
    from controller.torque_feedback_impedance import TorqueFeedbackImpedance

    loop = TorqueFeedbackSettings(**{"inertia_ratio": SWEPT_RATIO, **settings})
    return TorqueFeedbackImpedance(sim.arm, sim.gains, sim.admittance, torque_feedback=loop)


def _swap_at_first_tick():
    """An ``observe`` for ``run_scenario``: at the first tick, the loop's law swapped for
    the one at ``SWEPT_RATIO`` (``Simulation.set_controller``), whose command replaces the
    first one before the plant applies it (the loop builds laws at the default only)."""
    swapped = []

    def observe(sim, meas) -> None:
        if swapped:
            return
        swapped.append(True)
        sim.set_controller(LAW, _swept_law(sim))
        sim.tau = sim.controller.update(meas.q, meas.dq, meas.phi, meas.dphi, sim.f_e, sim.x_d,
                                        sim.v_d, sim.a_d, tau_t=meas.tau_t)
    return observe


def _simulation(plant_change, loop, admittance_change):
    """The node's closed loop with the changes (``app.sweep.scenario.build_simulation``),
    its law at ``SWEPT_RATIO`` with ``loop``'s settings changed."""
    from app.simulation import Simulation
    from app.sweep import scenario as S

    sim = S.build_simulation(_spec())
    if plant_change or admittance_change:
        config = sim.config
        config = dataclasses.replace(
            config, plant=plant_change(config.plant) if plant_change else config.plant,
            admittance=(admittance_change(config.admittance) if admittance_change
                        else config.admittance))
        sim = Simulation(config, observer_model=S._observer_model())
    sim.set_controller(LAW, _swept_law(sim, **(loop or {})))
    return sim


def motor_damping_per_tick(sim) -> np.ndarray:
    """``(B / B_th) (J^T D J)_jj dt / B_j`` [-] per joint at the law's present
    ``q_bar`` (module docstring), ``B_j`` the plant's rotor inertia."""
    law = sim.controller
    law.kinematics(law.q_bar)
    damping = np.diag(law.J.T @ np.diag(law._D) @ law.J)
    rotor = np.asarray(sim.plant.params.joints.rotor_inertia, dtype=float)
    return law.feedback.gain * damping * law.dt / rotor


def _saturation(tau: np.ndarray, peak: np.ndarray) -> dict:
    ratio = np.abs(tau) / peak
    at_limit = ratio >= LEVEL
    ticks = at_limit.any(axis=1)
    out = {"saturated_fraction": round(float(ticks.mean()), 3),
           "saturated_fraction_per_joint": np.round(at_limit.mean(axis=0), 3).tolist(),
           "max_tau_over_peak": np.round(ratio.max(axis=0), 3).tolist(),
           "first_saturation": None}
    if ticks.any():
        k = int(np.flatnonzero(ticks)[0])
        j = int(np.argmax(ratio[k]))
        out["first_saturation"] = {"t_s": round(k * 1e-3, 3), "joint": j + 1}
        f, p = signal.welch(tau[:, j] - tau[:, j].mean(), fs=1e3, nperseg=min(256, len(tau)))
        out["oscillation_hz"] = round(float(f[np.argmax(p)]), 1)
    return out


def run_case(name: str) -> dict:
    """The node's first ``SECONDS`` with case ``name`` (module docstring)."""
    from app.sweep import scenario as S

    sim = _simulation(*CASES[name])
    damping = motor_damping_per_tick(sim)
    sim.set_scenario("trajectory")
    depth = min(S.MAX_DEPTH, S.TARGET_FORCE / (POINT[0] * POINT[2]))
    sim.trajectory = S._ScriptedApproach(sim.x_home.copy(), 2, S.GAP + depth, 1.0)
    n = int(round(SECONDS / 1e-3))
    tau = np.zeros((n, sim.robot.n_joints))
    for k in range(n):
        sim.step(np.zeros(6))
        tau[k] = sim.tau
    peak = np.asarray(sim.plant.params.joints.torque_limit, dtype=float)
    return {"motor_damping_per_tick": np.round(damping, 2).tolist(), **_saturation(tau, peak)}


def node() -> dict:
    """The whole node as the envelope sweep runs and classifies it, at ``SWEPT_RATIO``."""
    from app.sweep.classifier import classify
    from app.sweep.scenario import run_scenario

    signals = run_scenario(_spec(), observe=_swap_at_first_tick())
    verdict = classify(signals)
    keep = ("peak_torque_ratio", "saturated_fraction", "longest_saturation_s")
    return {"verdict": verdict.verdict,
            "classifier": {k: round(float(verdict.metrics[k]), 3) for k in keep},
            "seconds": round(len(signals.tau) * signals.dt, 3),
            **_saturation(signals.tau, signals.torque_limit)}


#: Environments of the ``nodes`` study [N/m]: free space (the one the law saturated in too).
NODES_STIFFNESS = (0.0,)


def nodes() -> dict:
    """Every z node of the comparison's envelope grid (``app.compare`` "docs") in
    ``NODES_STIFFNESS``, run and classified as the sweep does, with the law as built now."""
    from app.compare._grid import GRIDS
    from app.sweep.classifier import classify
    from app.sweep.scenario import run_scenario
    from controller.torque_feedback import TorqueFeedbackSettings

    grid = dataclasses.replace(GRIDS["docs"].envelope, stiffness=NODES_STIFFNESS)
    runs, counts = [], {f"{k:g}": {} for k in NODES_STIFFNESS}
    for spec in grid.specs():
        spec = dataclasses.replace(spec, controller=LAW)
        verdict = classify(run_scenario(spec))
        cell = counts[f"{spec.stiffness:g}"]
        cell[verdict.verdict] = cell.get(verdict.verdict, 0) + 1
        runs.append({"D_d": spec.D_d, "Lambda_b": spec.Lambda_b, "Lambda_a": spec.Lambda_a,
                     "stiffness": spec.stiffness, "verdict": verdict.verdict,
                     "peak_torque_ratio": round(float(verdict.metrics["peak_torque_ratio"]), 3),
                     "saturated_fraction": round(float(verdict.metrics["saturated_fraction"]), 3)})
    return {"inertia_ratio": TorqueFeedbackSettings().inertia_ratio, "verdict_counts": counts,
            "runs": runs}


STUDIES = {"node": node, "cases": lambda: {name: run_case(name) for name in CASES},
           "nodes": nodes}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """The studies into ``out/torque_feedback_saturation.json``."""
    from controller.errors import InvalidParameter

    if seed is not None:
        raise InvalidParameter("study torque_feedback_saturation runs seed 0 (the sweep's): it "
                               "takes no --seed")
    header = {"point": {"D_d": POINT[0], "Lambda_b": POINT[1], "Lambda_a": POINT[2], "axis": "z",
                        "environment": "free space", "seed": 0, "controller": LAW},
              "seconds": SECONDS, "swept_inertia_ratio": SWEPT_RATIO}
    return run_named_studies(out, studies, tuple(STUDIES), lambda n: STUDIES[n](), FILENAME, header)


__all__ = ["CASES", "STUDIES", "motor_damping_per_tick", "run_case", "run_study"]
