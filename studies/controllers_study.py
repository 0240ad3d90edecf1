"""How the baselines' gains were chosen, and why two miss f / K_d: ``vdc-lab study controllers``.

* ``tuning``: each baseline's free settings on a small grid, on a tuning
  scenario no evaluation uses (``TUNING_SET``: a 10 N push on z for 2 s,
  released, observer-fed, the default plant, seed 0). A run is *stable*
  when no motor reaches its torque limit and the 20-80 Hz RMS of the motor
  torques stays under ``RINGING_LIMIT_NM``. The rule (docs/controllers.md):
  the torque feedback takes the smallest stable ``B_th / B``; the rigid
  impedance the damping velocity that rings least at every ``D_d`` of the
  grid; the position loop the stable integral corner ``k_i / k_p`` whose
  push settles closest to f / K_d.
* ``statics``: the constant push of ``tests/test_controllers.py`` on every
  law, on the default plant and on it without static friction (Coulomb,
  Stribeck and load terms of links and motors): what holds the impedance
  laws short of f / K_d.
* ``residual``: what is left without static friction, one cause at a time
  (``studies.impedance_statics``).
"""

from __future__ import annotations

import logging

import numpy as np
from scipy import signal

from app.simulation import Simulation, SimulationConfig
from app.choices import CONTROLLER_NAMES
from controller.admittance import AdmittanceParameters
from controller.errors import SimulationDiverged
from controller.operational_space_impedance import DAMPING_VELOCITIES, OperationalSpaceImpedance
from controller.position_admittance import PositionAdmittance
from controller.torque_feedback import JointTorqueFeedback

from .watch_band import WATCH_BAND
from .impedance_statics import STATICS_PUSH, STATICS_SET, ladder_plant, residual
from .study_runner import run_named_studies

log = logging.getLogger(__name__)

TUNING_SET = AdmittanceParameters(M_d=[5.0] * 3, D_d=[200.0] * 3, K_d=[500.0] * 3)
RINGING_LIMIT_NM = 0.5
INERTIA_RATIOS = (1.0, 0.5, 0.3, 0.2, 0.1)
DAMPINGS = (50.0, 100.0, 200.0, 400.0)
INTEGRAL_CORNERS = (0.0, 2.5, 5.0, 10.0)  # k_i / k_p [1/s]


def _configure(sim: Simulation, law: str, value: float) -> None:
    """Swap in the baseline ``law`` with its free setting at ``value``."""
    c = sim.controller
    if law == "torque_feedback_impedance":
        c.feedback = JointTorqueFeedback(c.feedback.settings.replace(inertia_ratio=value), c._kf)
    elif law == "operational_space_impedance":
        sim.controller = OperationalSpaceImpedance(sim.arm, sim.controller.gains, sim.admittance,
                                                   damping_velocity=DAMPING_VELOCITIES[int(value)])
    elif law == "position_admittance":
        loop = c.joint_loop
        sim.controller = PositionAdmittance(sim.arm, sim.controller.gains, sim.admittance,
                                            joint_loop=loop.replace(k_i=value * loop.k_p))
    meas = sim.meas
    sim.controller.reset(meas.q, meas.dq, meas.phi, meas.dphi, x_d=sim.x_d)


def tuning_cell(law: str, value: float, d_d: float) -> dict:
    """One tuning run: ``law`` with its setting at ``value``, ``D_d`` = ``d_d``."""
    adm = TUNING_SET.replace(D_d=np.full(3, d_d))
    sim = Simulation(SimulationConfig(controller=law, admittance=adm))
    _configure(sim, law, value)
    limit = sim.gains.torque_limit
    push = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    n = 3500
    tau = np.zeros((n, 7))
    x = np.zeros((n, 3))
    try:
        for k in range(n):
            sim.step(push if 500 <= k < 2500 else None)
            tau[k], x[k] = sim.tau, sim.meas.tool_position
    except SimulationDiverged:
        return {"law": law, "value": value, "D_d": d_d, "stable": False, "diverged": True}
    ringing = float(np.max(np.sqrt(np.mean(signal.sosfiltfilt(WATCH_BAND, tau, axis=0)[500:] ** 2,
                                           axis=0))))
    saturated = float(np.mean(np.any(np.abs(tau) >= limit - 1e-9, axis=1)))
    rest = x[400:500].mean(axis=0)
    static = float((x[2000:2500, 2].mean() - rest[2]) * adm.K_d[2] / 10.0 - 1.0)
    return {"law": law, "value": value, "D_d": d_d, "diverged": False,
            "saturated_fraction": saturated, "ringing_nm": ringing, "statics_error": static,
            "stable": saturated == 0.0 and ringing < RINGING_LIMIT_NM}


def statics_cell(law: str, static_friction: bool) -> dict:
    """The push of tests/test_controllers.py by ``law``, truth-fed."""
    p = ladder_plant(static_friction, model_error=True, realistic_sensors=True)
    sim = Simulation(SimulationConfig(plant=p, controller=law, admittance=STATICS_SET,
                                      force_source="truth"))
    sim.run(1.0)
    rest = sim.meas.tool_position.copy()
    sim.run(3.0, STATICS_PUSH)
    pushed = np.mean([sim.step(STATICS_PUSH).tool_position for _ in range(2000)], axis=0)
    error = (pushed - rest) * STATICS_SET.K_d / STATICS_PUSH[:3] - 1.0
    return {"law": law, "static_friction": static_friction, "statics_error": error.tolist()}


def _run_cells(fn, cells: list[tuple]) -> list[dict]:
    """``fn(*c)`` for each cell, as Ray tasks on this machine's cores (in this
    process if Ray does not start on a loaded machine)."""
    from app.sweep.runner import start_ray, stop_ray
    import ray

    try:
        start_ray()
    except Exception:  # Ray raises a bare Exception when its raylet starts too slowly
        log.warning("controllers: Ray did not start; running the %d runs in this process",
                    len(cells))
        return [fn(*c) for c in cells]
    try:
        remote = ray.remote(num_cpus=1)(fn)
        return ray.get([remote.remote(*c) for c in cells])
    finally:
        stop_ray()


def tuning() -> dict:
    cells = ([("torque_feedback_impedance", r, TUNING_SET.D_d[0]) for r in INERTIA_RATIOS]
             + [("operational_space_impedance", float(i), d) for i in range(len(DAMPING_VELOCITIES))
                for d in DAMPINGS]
             + [("position_admittance", c, TUNING_SET.D_d[0]) for c in INTEGRAL_CORNERS])
    runs = _run_cells(tuning_cell, cells)
    for r in runs:
        if r["law"] == "operational_space_impedance":
            r["value"] = DAMPING_VELOCITIES[int(r["value"])]
    return {"set": {"M_d": TUNING_SET.M_d[0], "D_d": TUNING_SET.D_d[0], "K_d": TUNING_SET.K_d[0]},
            "ringing_limit_nm": RINGING_LIMIT_NM, "runs": runs}


def statics() -> dict:
    cells = [(law, friction) for law in CONTROLLER_NAMES for friction in (True, False)]
    return {"push_n": STATICS_PUSH[:3].tolist(), "K_d": STATICS_SET.K_d[0],
            "runs": _run_cells(statics_cell, cells)}


#: The studies by name (``--only``).
STUDIES = {"tuning": lambda seed: tuning(), "statics": lambda seed: statics(),
           "residual": lambda seed: residual()}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """Run ``studies``; writes ``out/controllers_study.json`` (seed 0 only)."""
    return run_named_studies(out, studies, tuple(STUDIES), lambda name: STUDIES[name](seed),
                             "controllers_study.json", {"seed": 0})
