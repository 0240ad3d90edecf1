"""How the loop fares away from the default plant, measured: ``vdc-lab study robustness``.

The numbers behind the README's "Robustness" (Monte Carlo, less friction)
and "The compensated rendering" (where the held arm's yield comes from):

* ``friction_scale``: the FRF's 30 s multisine on a set's three axes,
  truth-fed, with every joint friction term of the plant (and the link-side
  prior) scaled by one factor: ticks with a motor at >= 99 % of its peak
  torque, the 10-40 Hz joint speed, the tool's largest excursion.
* ``joint_springs``: the FRF's held arm (section 5.3 set, compensated,
  truth-fed) on plants whose joints are 1, 3 and 30 times stiffer: the
  yield on each axis's own lines at 2-3 Hz, and the response at the
  unexcited lines 5-10 Hz (what is not linear).
* ``robot_oscillation``: Monte Carlo robot ``seed`` (default 3) in the
  section 5.3 contact run, observer-fed, under one change at a time: the
  10-40 Hz RMS of the tool error in the first and the last second.
* ``observer_friction``: the compensated rendering's FRF (free space and
  in contact), observer-fed, with the observer's link friction (eq. 8) as identified,
  replaced by the plant's own friction law and parameters at the true
  velocity, or by the plant's true link friction torque (an oracle: static
  friction included): per set and axis, the frequency up to which the
  target (1 dB, 5 deg) holds and the worst line to 3 Hz.
"""

from __future__ import annotations

import logging

import numpy as np
from scipy import signal

from app.choices import DEFAULT_RENDERING

from app.experiments import frf
from app.experiments.common import plant_parameters, run_protocol
from app.experiments.contact import OBSTACLE_DEPTH
from app.experiments.contact_analysis import oscillation_peak_hz, oscillation_rms
from app.observer_model import load_observer_model
from app.plant import CONTROL_PERIOD
from app.simulation import Simulation, SimulationConfig, measured_envelope, section53_admittance
from controller.errors import InvalidParameter
from controller.gains import (AdaptationRates, AdmittanceLimits, FilterSettings,
                              PriorsAndBounds, VdcGains)
from controller.joint_friction import JointFriction, smoothed_sign

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

#: (set, rendering, friction factors) of ``friction_scale``.
FRICTION_CELLS = (("section53", "compensated", (1.0, 0.5, 0.25, 0.1, 0.05, 0.0)),
                  ("stiff", "compensated", (0.1, 0.0)),
                  ("table1", "compensated", (0.05, 0.0)),
                  ("light", "compensated", (0.05, 0.0)),
                  ("section53", "paper", (1.0, 0.5, 0.25, 0.0)))
STIFFNESS_FACTORS = (1.0, 3.0, 30.0)
#: MuJoCo steps per tick for stiffer joints (the plant refuses omega h > 1).
STIFF_SUBSTEPS = 60
MULTISINE_S = 30.0
ROBOT_RUN_S = 5.0
_FRICTION_FIELDS = ("link_viscous", "link_coulomb", "motor_viscous", "motor_coulomb",
                    "link_stribeck", "motor_stribeck", "link_load_friction", "motor_load_friction")


def scaled_friction(plant, factor: float):
    """``plant`` with every joint friction term times ``factor`` (>= 0)."""
    if not np.isfinite(factor) or factor < 0:
        raise InvalidParameter(f"friction factor must be a finite number >= 0, got {factor!r}")
    friction = plant.friction
    return plant.replace(friction=friction.replace(**{k: np.asarray(getattr(friction, k)) * factor
                                                      for k in _FRICTION_FIELDS}))


def _multisine(sim: Simulation, adm_set, seconds: float, seed: int):
    """Drive ``sim`` with the set's FRF multisine; (F, X, dq, saturated tick fraction)."""
    sines = frf.excitation(adm_set, seed)
    n = int(round(seconds / sim.plant.dt))
    limit = 0.99 * np.asarray(sim.config.plant.joints.torque_limit)
    F, X, dq = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 7))
    w, saturated = np.zeros(6), 0
    for k in range(n):
        for a, ms in enumerate(sines):
            w[a] = ms.value(k * sim.plant.dt)
        meas = sim.plant.step(sim.tau, w)
        sim.control(meas)
        saturated += bool(np.any(np.abs(sim.tau) >= limit))
        F[k], X[k], dq[k] = w[:3], meas.tool_position, meas.dq
    return F, X, dq, saturated / n


def _friction_cell(set_name: str, rendering: str, factor: float, seed: int) -> dict:
    plant = scaled_friction(plant_parameters(seed, seed), factor)
    priors = PriorsAndBounds()
    gains = VdcGains(limits=AdmittanceLimits(envelope=measured_envelope(rendering)),
                     torque_limit=np.array(plant.joints.torque_limit),
                     priors=priors.replace(theta_a0=priors.theta_a0 * factor))
    adm_set = frf.ADMITTANCE_SETS[set_name]
    sim = Simulation(SimulationConfig(plant=plant, admittance=adm_set.admittance(), gains=gains,
                                      force_source="truth", rendering=rendering))
    _, X, dq, saturated = _multisine(sim, adm_set, MULTISINE_S, seed)
    sos = signal.butter(4, (10.0, 40.0), btype="bandpass", fs=1.0 / sim.plant.dt, output="sos")
    fast = signal.sosfiltfilt(sos, dq, axis=0)[-int(round(10.0 / sim.plant.dt)):]
    return {"set": set_name, "rendering": rendering, "friction_factor": factor,
            "saturated_tick_fraction": saturated,
            "joint_speed_10_40hz_rms_last_10s": float(fast.std(axis=0).max()),
            "max_excursion_m": float(np.abs(X - X[0]).max())}


def friction_scale(seed: int = 0) -> dict:
    return {"cells": [_friction_cell(s, r, f, seed) for s, r, factors in FRICTION_CELLS
                      for f in factors]}


def _held_yield(stiffness_factor: float, seed: int) -> dict:
    plant = plant_parameters(seed, seed)
    if stiffness_factor != 1.0:
        plant = plant.replace(
            simulation=plant.simulation.replace(physics_substeps=STIFF_SUBSTEPS),
            joints=plant.joints.replace(
                joint_stiffness=np.asarray(plant.joints.joint_stiffness) * stiffness_factor))
    adm_set = frf.ADMITTANCE_SETS["section53"]
    sim = Simulation(SimulationConfig(plant=plant, admittance=adm_set.admittance(frf.HELD_SCALE),
                                      gains=VdcGains(torque_limit=np.array(plant.joints.torque_limit)),
                                      force_source="truth", rendering="compensated"))
    periods = 3
    F, X, _, _ = _multisine(sim, adm_set, periods * frf.PERIOD, seed)
    n_per = int(round(frf.PERIOD / sim.plant.dt))
    out = {}
    for a, lines in enumerate(frf.axis_lines()):
        spec = [np.fft.rfft(v[n_per:, a].reshape(periods - 1, n_per).mean(axis=0)) * 2 / n_per
                for v in (X, F)]
        own = lines[(lines >= 20) & (lines <= 30)]  # 2-3 Hz at 0.1 Hz per line
        ratio = np.abs(spec[0][own]) / np.abs(spec[1][own])
        out["xyz"[a]] = {"lines_hz": (own / frf.PERIOD).tolist(), "yield_m_per_n": ratio.tolist(),
                         "mean_yield_m_per_n": float(ratio.mean()),
                         "own_line_amplitude_m": float(np.abs(spec[0][own]).mean()),
                         "unexcited_5_10hz_amplitude_m": float(np.abs(spec[0][51:101]).mean())}
    return out


def joint_springs(seed: int = 0) -> dict:
    return {"stiffness_factors": list(STIFFNESS_FACTORS),
            "runs": {f"{f:g}": _held_yield(f, seed) for f in STIFFNESS_FACTORS}}


#: name -> (SimulationConfig changes, VdcGains groups, admittance M_d factor).
ROBOT_VARIANTS = {
    "as shipped": ({}, {}, 1.0),
    "observer K_I 50 1/s": ({"observer_gain": 50.0}, {}, 1.0),
    "observer K_I 200 1/s": ({"observer_gain": 200.0}, {}, 1.0),
    "link/object inertia frozen": ({}, {"adaptation": AdaptationRates(rho_link=0.0,
                                                                        rho_object=0.0)}, 1.0),
    "motor side frozen": ({}, {"adaptation": AdaptationRates(rho_b=np.zeros(3))}, 1.0),
    "every adaptation frozen": ({}, {"adaptation": AdaptationRates(
        rho_link=0.0, rho_object=0.0, rho_a=np.zeros(2), rho_b=np.zeros(3), rho_kf=0.0)}, 1.0),
    "M_d x 0.25": ({}, {}, 0.25),
    "x_ddot filter 2.5 Hz": ({}, {"filters": FilterSettings(task_acceleration_cutoff_hz=2.5)}, 1.0),
    "fed by the F/T sensor": ({"force_source": "sensor"}, {}, 1.0),
    "compensated rendering": ({"rendering": "compensated"}, {}, 1.0),
}


def _robot_run(robot: int, config_changes: dict, gain_changes: dict, mass_factor: float) -> dict:
    plant = plant_parameters(robot, robot)
    adm = section53_admittance()
    adm = adm.replace(M_d=tuple(np.asarray(adm.M_d) * mass_factor))
    values = {"plant": plant, "admittance": adm, "force_source": "observer",
              "scenario": "trajectory", **config_changes}
    rendering = values.get("rendering", DEFAULT_RENDERING)
    values["gains"] = VdcGains(limits=AdmittanceLimits(envelope=measured_envelope(rendering)),
                               torque_limit=np.array(plant.joints.torque_limit), **gain_changes)
    sim = Simulation(SimulationConfig(**values))
    sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
    logs = run_protocol(sim, ROBOT_RUN_S, lambda t: None, f"robot {robot}")
    error = logs["x"] - logs["x_d"]
    rms = oscillation_rms(error, sim.plant.dt)
    return {"first_s_rms_m": dict(zip("xyz", rms[0].tolist())),
            "last_s_rms_m": dict(zip("xyz", rms[-1].tolist())),
            "peak_hz_y_last_half": oscillation_peak_hz(error[len(error) // 2:, 1], sim.plant.dt)}


def robot_oscillation(seed: int = 3) -> dict:
    return {"robot": seed, "duration_s": ROBOT_RUN_S,
            "variants": {name: _robot_run(seed, *v) for name, v in ROBOT_VARIANTS.items()}}


#: The observer's link friction in ``observer_friction``.
OBSERVER_FRICTION_VARIANTS = ("identified (as shipped)", "the plant's law at the true velocity",
                              "the plant's true friction torque")


class _FrictionGiven:
    """The observer with ``friction(dq, tau_t)`` [N m] taken off the torque
    it is given, its own friction model being zero: the same balance as
    eq. 8's ``tau_t - tau_f``, with ``tau_f`` from elsewhere."""

    def __init__(self, observer, friction) -> None:
        self._observer, self._friction = observer, friction

    def update(self, q, dq, tau_t):
        return self._observer.update(q, dq, tau_t - self._friction(dq, tau_t))

    def __getattr__(self, name):
        return getattr(self._observer, name)


def _give_friction(variant: str):
    """``configure(sim)`` for ``frf.run_condition`` that gives the observer
    the link friction of ``variant`` (None for the identified model)."""
    if variant == OBSERVER_FRICTION_VARIANTS[0]:
        return None
    _, identified = load_observer_model(None, recipe="nominal_inertia")

    def configure(sim: Simulation) -> None:
        plant = sim.plant
        if variant == OBSERVER_FRICTION_VARIANTS[2]:
            def friction(dq, tau_t):
                return plant.link_friction_torque()
        else:  # eq. 8 with this robot's viscous, Coulomb and load terms, identified sign smoothing
            inv_vs = 1.0 / np.broadcast_to(identified.smoothing_velocity, (7,))
            true = plant.true_friction
            viscous, coulomb, load = true.viscous[0], true.coulomb[0], true.load[0]

            def friction(dq, tau_t):
                v = plant.data.qvel[plant.q_dofadr]
                level = coulomb + load * np.abs(tau_t)
                return viscous * v + level * smoothed_sign(v, inv_vs, identified.sign_shape)
        sim.observer = _FrictionGiven(sim.observer, friction)
    return configure


def observer_friction(seed: int = 0) -> dict:
    arm, identified = load_observer_model(None, recipe="nominal_inertia")
    lead = frf.virtual_lead("compensated", "observer")
    cells = []
    for condition in ("free", "contact"):
        for set_name in frf.ADMITTANCE_SETS:
            for variant in OBSERVER_FRICTION_VARIANTS:
                model = (arm, identified if variant == OBSERVER_FRICTION_VARIANTS[0]
                         else JointFriction.zero())
                logs = frf.run_condition(set_name, condition, "observer", seed,
                                         frf.DEFAULT_PERIODS, observer_model=model,
                                         rendering="compensated", configure=_give_friction(variant))
                result = frf.analyse(logs, frf.ADMITTANCE_SETS[set_name], CONTROL_PERIOD,
                                     condition, "observer", lead)
                cells.append({"set": set_name, "condition": condition, "friction": variant, **{
                    a: {k: result[a][k] for k in ("valid_up_to_hz", "max_abs_db_to_3hz",
                                                  "max_abs_deg_to_3hz")} for a in "xyz"}})
    return {"rendering": "compensated", "source": "observer", "cells": cells}


#: The studies by name (``--only``), in the order they run.
STUDIES = {"friction_scale": friction_scale, "joint_springs": joint_springs,
           "robot_oscillation": robot_oscillation, "observer_friction": observer_friction}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """Run ``studies`` (robot_oscillation on robot ``seed``, default 3; the
    others on seed ``seed``, default 0); writes ``out/robustness_study.json``."""
    def one(name: str) -> dict:
        default = 3 if name == "robot_oscillation" else 0
        return STUDIES[name](default if seed is None else seed)

    return run_named_studies(out, studies, tuple(STUDIES), one, "robustness_study.json",
                             {"seed": seed})
