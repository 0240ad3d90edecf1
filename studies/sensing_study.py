"""What realistic sensing does to the loop, measured: ``vdc-lab study sensing``.

Each study is one closed-loop comparison on the default plant (realistic
sensing), the numbers the README's "Realistic sensing" section quotes:

* ``drive_velocity``: the six-axis interaction (``experiments.estimation6``)
  with no wrench low-pass, the observer told how the drive forms ``dq``
  (matched balance) or not: fraction of ticks with a motor at its limit.
* ``wrench_filter``: the section 5.2 style drag (pushes of 20 N along x and
  15 N along z, fed by the observer and by the F/T sensor) for several
  cut-offs of the admittance's wrench low-pass: the 99th percentile of the
  tick-to-tick motor torque step per joint, and whether a motor saturated.
* ``friction_budget``: the six-axis interaction fed by the ground truth, and
  Table 2's protocol as its experiment runs it; the observer's RMS error per
  axis next to the wrench that the link friction the observer's model lacks
  would put at {E} (``pinv(J^T) (tau_f,true - tau_f,model)`` through the
  observer's own first-order lag), both as % of the peak.  When the two
  agree, the friction mismatch is the error.
* ``static_friction``: the same two runs, the friction mismatch split by the
  ticks at which each joint's link friction held it still (the plant's
  friction constraint in its static zone, ``Gen3Plant.link_friction_sticking``)
  and those at which it slid: the observer's error with only the static part
  taken off (what knowing the friction at rest would leave), with only the
  sliding part taken off (what a perfect model of the friction in motion
  would leave), and each joint's fraction of ticks held.
* ``link_stribeck``: the plant with a Stribeck excess (``friction.link_stribeck``)
  of 0.5 / 0.3 N m on the link side too: torque steps in the drag, and the paper recipe's identified
  viscous friction.
"""

from __future__ import annotations

import logging

import numpy as np
import pinocchio as pin

from app.experiments import estimation6
from app.experiments.common import human_wrench, push_and_return, run_protocol
from app.plant import load_default_plant_parameters
from app.simulation import Simulation, SimulationConfig, measured_envelope
from controller.gains import AdmittanceLimits, FilterSettings, VdcGains
from controller.observer import MomentumObserver, ObserverParameters

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

#: Wrench low-pass cut-offs compared [Hz] (0: none).
CUTOFFS_HZ = (0.0, 5.0, 10.0, 20.0)
SIX_AXIS_S = 8.0
DRAG_S = 12.0
#: A Stribeck excess on the link side, joints 1-4 / 5-7 [N m].
LINK_STRIBECK = (0.5, 0.3)


def _gains(plant, cutoff_hz: float) -> VdcGains:
    return VdcGains(limits=AdmittanceLimits(envelope=measured_envelope()),
                    torque_limit=plant.joints.torque_limit,
                    filters=FilterSettings(wrench_cutoff_hz=cutoff_hz))


def _saturated(logs, plant) -> float:
    return float((np.abs(logs["tau_motor"]) >= 0.999 * plant.joints.torque_limit).any(axis=1).mean())


def _six_axis(plant, gains, source="observer", aligned=True) -> Simulation:
    sim = Simulation(SimulationConfig(plant=plant, gains=gains, force_source=source,
                                      admittance=estimation6.interaction_admittance(),
                                      scenario="trajectory"))
    if not aligned:
        sim.observer = MomentumObserver(sim.observer.arm, ObserverParameters(gain=100.0),
                                        sim.observer.friction)
        sim.reset()
    return sim


def drive_velocity(seed: int = 0) -> dict:
    plant = load_default_plant_parameters().with_seed(seed)
    out = {}
    for aligned in (True, False):
        sim = _six_axis(plant, _gains(plant, 0.0), aligned=aligned)
        logs = run_protocol(sim, SIX_AXIS_S, estimation6.Multisine.random(seed, SIX_AXIS_S).value,
                            "drive velocity")
        out["matched" if aligned else "unmatched"] = {"saturated_tick_fraction": _saturated(logs, plant)}
    return out


def _drag(plant, cutoff_hz: float, source: str) -> dict:
    sim = Simulation(SimulationConfig(plant=plant, gains=_gains(plant, cutoff_hz),
                                      force_source=source))
    bumps = push_and_return(0, 20.0, 1.0, 2.0) + push_and_return(2, 15.0, 7.0, 2.0)
    logs = run_protocol(sim, DRAG_S, lambda t: human_wrench(bumps, t), f"drag {source}")
    steps = np.abs(np.diff(logs["tau_motor"][500:], axis=0))
    return {"torque_step_p99_Nm": np.percentile(steps, 99, axis=0).round(3).tolist(),
            "saturated_tick_fraction": _saturated(logs, plant)}


def wrench_filter(seed: int = 0) -> dict:
    plant = load_default_plant_parameters().with_seed(seed)
    return {f"{c:g} Hz": {src: _drag(plant, c, src) for src in ("observer", "sensor")}
            for c in CUTOFFS_HZ}


def _budget(sim: Simulation, wrench_at, duration: float, on_tick=None,
            axes=tuple(enumerate(estimation6.AXES)), split_static: bool = False) -> dict:
    """Step ``sim``; the observer's error and the unmodelled-friction wrench
    (with ``split_static``, also its part from the joints friction held still)."""
    from scipy.signal import lfilter

    arm, fr = sim.observer.arm, sim.observer.friction
    data = arm.model.createData()
    n = int(round(duration / sim.plant.dt))
    err, mismatch, truth = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    static, held = np.zeros((n, 6)), np.zeros((n, 7), dtype=bool)
    t0 = sim.meas.t
    for k in range(n):
        t = sim.meas.t - t0
        if on_tick is not None:
            on_tick(t)
        meas = sim.step(wrench_at(t))
        true_friction = sim.plant.link_friction_torque()
        model = fr.torque(meas.dq, meas.tau_t - sim.torque_offset)
        jac = pin.computeFrameJacobian(arm.model, data, meas.q, arm.tool_frame_id,
                                       pin.LOCAL_WORLD_ALIGNED)
        to_e = np.linalg.pinv(jac.T)
        mismatch[k] = to_e @ (model - true_friction)
        if split_static:
            held[k] = sim.plant.link_friction_sticking()
            static[k] = to_e @ np.where(held[k], model - true_friction, 0.0)
        err[k] = sim.f_est - meas.f_ext_true
        truth[k] = meas.f_ext_true
    # The observer sees any torque through its first-order lag at K_I.
    a = np.exp(-sim.observer.params.gain * sim.plant.dt)
    mismatch = lfilter([1.0 - a], [1.0, -a], mismatch, axis=0)
    static = lfilter([1.0 - a], [1.0, -a], static, axis=0)
    cols = [k for k, _ in axes]
    peak = np.abs(truth[:, cols]).max(axis=0)
    pct = lambda x: (100.0 * np.sqrt(np.mean(x[:, cols]**2, axis=0)) / peak).round(2).tolist()  # noqa: E731
    out = {"axes": [name for _, name in axes], "observer_error_rms_pct": pct(err),
           "friction_mismatch_rms_pct": pct(mismatch), "rest_rms_pct": pct(err - mismatch)}
    if split_static:
        out.update({"static_friction_rms_pct": pct(static),
                    "sliding_friction_rms_pct": pct(mismatch - static),
                    "without_static_rms_pct": pct(err - static),
                    "without_sliding_rms_pct": pct(err - (mismatch - static)),
                    "held_tick_fraction": held.mean(axis=0).round(3).tolist()})
    return out


def friction_budget(seed: int = 0, split_static: bool = False) -> dict:
    from app.experiments import estimation
    from app.simulation import table1_admittance

    plant = load_default_plant_parameters().with_seed(seed)
    cutoff = FilterSettings().wrench_cutoff_hz
    six = _six_axis(plant, _gains(plant, cutoff), source="truth")
    out = {"six_axis_truth_fed": _budget(six, estimation6.Multisine.random(seed, SIX_AXIS_S).value,
                                         SIX_AXIS_S, split_static=split_static)}
    # Table 2's protocol as the experiment runs it (observer-fed).
    sim = Simulation(SimulationConfig(plant=plant, gains=_gains(plant, cutoff),
                                      admittance=table1_admittance()))
    bumps, rotation_start, duration = estimation.scripted_pushes()
    on_tick = estimation.rotation_switch(sim, rotation_start)
    out["table2"] = _budget(sim, lambda t: human_wrench(bumps, t), duration, on_tick,
                            axes=tuple((k, name) for name, k in estimation.AXES.items()),
                            split_static=split_static)
    return out


def static_friction(seed: int = 0) -> dict:
    return friction_budget(seed, split_static=True)


def link_stribeck(seed: int = 0) -> dict:
    from app.identification import run_identification

    base = load_default_plant_parameters().with_seed(seed)
    out = {}
    for label, excess in (("motor side only (default)", (0.0, 0.0)),
                          ("link side too", LINK_STRIBECK)):
        plant = base.replace(friction=base.friction.replace(
            link_stribeck=np.array([excess[0]] * 4 + [excess[1]] * 3)))
        drag = _drag(plant, FilterSettings().wrench_cutoff_hz, "observer")
        ident = run_identification(40.0, seed=seed, plant_parameters=plant)
        out[label] = {"drag": drag, "paper_recipe_viscous": np.round(
            ident.document["friction_nominal_inertia"]["viscous"], 3).tolist(),
            "true_link_viscous": plant.friction.link_viscous.tolist()}
    return out


#: The studies by name (``--only``), in the order they run.
STUDIES = {"drive_velocity": drive_velocity, "wrench_filter": wrench_filter,
           "friction_budget": friction_budget, "link_stribeck": link_stribeck,
           "static_friction": static_friction}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """Run ``studies`` on seed ``seed`` (default 0); writes ``out/sensing_study.json``,
    returns the results."""
    seed = 0 if seed is None else seed
    return run_named_studies(out, studies, tuple(STUDIES), lambda name: STUDIES[name](seed),
                             "sensing_study.json", {"seed": seed})
