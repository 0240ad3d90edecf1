"""The constant push's statics over robots and friction: ``vdc-lab study statics``.

A 10 N push on the tool, along x, y or z in turn, from 2 s on, against the
section 5.3 admittance held at its rest position (truth-fed, free space, the
default plant with its model error): ``tests/test_closed_loop.py``'s
protocol, run long enough to average over the slow stick-slip hunting that
the joints' static friction leaves around ``f / K_d`` (README, "Free-space
tracking"). Every force here is ``K_d`` times the tool's displacement from
its rest position just before the push: the force the admittance renders.

* ``robots``: Monte Carlo robots 0-4 (``model_error.seed``).
* ``friction``: robot ``seed`` (default 1) with one plant change at a time:
  no motor-side static friction (Coulomb, Stribeck and load terms), no
  link-side Coulomb friction, and the controller's motor-side viscous prior
  at 0 instead of ``PriorsAndBounds.theta_b0``.
"""

from __future__ import annotations

import logging

import numpy as np

from app.experiments.push import push_statics
from app.plant import CONTROL_PERIOD, Gen3Plant, PlantParameters, load_default_plant_parameters
from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter
from controller.gains import VdcGains
from controller.hierarchical import AdmittanceVdcController
from controller.model import nominal_arm_model

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

#: Section 5.3's translational admittance (rotation at AdmittanceParameters' defaults);
#: tests/test_closed_loop.py uses it too.
SECTION53 = AdmittanceParameters(M_d=[200.0, 200.0, 40.0], D_d=[1000.0, 1000.0, 200.0],
                                 K_d=[15000.0, 15000.0, 1200.0])
PUSH_N = 10.0
PUSH_START_S = 2.0
PUSH_END_S = 30.0
#: Statics are averaged from here to the end: four or more hunting periods.
SETTLED_FROM_S = 10.0
ROBOTS = (0, 1, 2, 3, 4)
_ZERO = np.zeros(7)
#: Changes of the ``friction`` group of each plant variant.
PLANT_CHANGES = {
    "default": {},
    "no_motor_static_friction": {"motor_coulomb": _ZERO, "motor_stribeck": _ZERO,
                                 "motor_load_friction": 0.0},
    "no_link_coulomb": {"link_coulomb": _ZERO, "link_load_friction": 0.0},
}


def statics_plant(robot: int, plant_change: str) -> PlantParameters:
    """The default plant as robot ``robot`` (``model_error.seed``), with no obstacle
    and the friction changes ``PLANT_CHANGES[plant_change]``."""
    p = load_default_plant_parameters()
    return p.replace(model_error=p.model_error.replace(enabled=True, seed=robot),
                     obstacle=p.obstacle.replace(enabled=False),
                     friction=p.friction.replace(**PLANT_CHANGES[plant_change]))


def constant_push(params: PlantParameters, axis: int, gains: VdcGains | None = None,
                  seconds: float = PUSH_END_S, settled_from_s: float = SETTLED_FROM_S) -> dict:
    """Push the tool with ``PUSH_N`` along ``axis`` (0-2) from ``PUSH_START_S`` to ``seconds``.

    Returns (forces are ``K_d`` times displacements [N]):
        ``statics_error``: the mean over ``[settled_from_s, seconds]`` of the
        pushed axis's force over ``PUSH_N``, less 1 [-];
        ``one_second_range``: the smallest and largest 1 s mean of it, the same way [-];
        ``off_axis_n``: the largest mean force on the other two axes [N];
        ``hunting_p2p_n``: the pushed axis's peak-to-peak over the window [N];
        ``hunting_hz``: the largest Welch line of the pushed axis below 2 Hz [Hz].
    """
    if axis not in (0, 1, 2):
        raise InvalidParameter(f"axis must be 0, 1 or 2 (x, y, z), got {axis!r}")
    if seconds - settled_from_s < 2.0 or settled_from_s < PUSH_START_S:
        raise InvalidParameter(f"the window [{settled_from_s}, {seconds}] s must lie after the "
                               f"push starts ({PUSH_START_S} s) and last 2 s or more")
    plant = Gen3Plant(params)
    meas = plant.reset()
    ctrl = AdmittanceVdcController(nominal_arm_model(), gains or VdcGains(), SECTION53,
                                   flexible=True)
    ctrl.reset(meas.q, meas.dq, meas.phi, meas.dphi)
    tau = plant.gravity_torque()
    x_d = meas.tool_position.copy()
    zero = np.zeros(3)
    push = np.zeros(6)
    push[axis] = PUSH_N
    n, k_push = round(seconds / CONTROL_PERIOD), round(PUSH_START_S / CONTROL_PERIOD)
    x = np.empty((n, 3))
    for k in range(n):
        meas = plant.step(tau, push if k >= k_push else None)
        tau = ctrl.update(meas.q, meas.dq, meas.phi, meas.dphi, meas.f_ext_true, x_d, zero, zero)
        x[k] = meas.tool_position
    return push_statics(x, SECTION53.K_d, axis, k_push, round(settled_from_s / CONTROL_PERIOD),
                        CONTROL_PERIOD, PUSH_N)


def _cell(robot: int, plant_change: str, motor_viscous_prior: bool, axis: int) -> dict:
    params = statics_plant(robot, plant_change)
    gains = VdcGains()
    if not motor_viscous_prior:
        theta_b0 = np.array(gains.priors.theta_b0)
        theta_b0[:, 1] = 0.0
        gains = gains.replace(priors=gains.priors.replace(theta_b0=theta_b0))
    log.info("statics: robot %d, %s, prior %s, axis %d", robot, plant_change,
             motor_viscous_prior, axis)
    return constant_push(params, axis, gains)


def _run_cells(cells: list[tuple]) -> list[dict]:
    """``_cell(*c)`` for each cell, as Ray tasks on this machine's cores."""
    from app.sweep.runner import start_ray, stop_ray
    import ray

    start_ray()
    try:
        remote = ray.remote(num_cpus=1)(_cell)
        return ray.get([remote.remote(*c) for c in cells])
    finally:
        stop_ray()


def _by_axis(results: list[dict]) -> dict:
    return {"xyz"[axis]: r for axis, r in enumerate(results)}


def robots() -> dict:
    """The default plant and gains on each of ``ROBOTS``."""
    cells = [(robot, "default", True, axis) for robot in ROBOTS for axis in range(3)]
    out = _run_cells(cells)
    return {str(robot): _by_axis(out[3 * i:3 * i + 3]) for i, robot in enumerate(ROBOTS)}


def friction(seed: int = 1) -> dict:
    """Robot ``seed`` with each of ``PLANT_CHANGES``, and without the motor-side viscous prior."""
    variants = [(name, True) for name in PLANT_CHANGES] + [("default", False)]
    cells = [(seed, change, prior, axis) for change, prior in variants for axis in range(3)]
    out = _run_cells(cells)
    names = list(PLANT_CHANGES) + ["no_motor_viscous_prior"]
    return {"robot": seed, **{name: _by_axis(out[3 * i:3 * i + 3]) for i, name in enumerate(names)}}


#: The studies by name (``--only``), in the order they run; each takes the
#: seed given to ``run_study`` (None: its own default).
STUDIES = {"robots": lambda seed: robots(),
           "friction": lambda seed: friction(1 if seed is None else seed)}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """Run ``studies`` (``friction`` on robot ``seed``, default 1); writes
    ``out/statics_study.json``."""
    return run_named_studies(out, studies, tuple(STUDIES), lambda name: STUDIES[name](seed),
                             "statics_study.json", {"seed": seed})
