"""A constant push on the tool, one axis at a time: does the arm settle at ``f / K_d``?

The closed loop (``app.simulation.Simulation``, any control law of
``app.choices.CONTROLLER_NAMES``) holds the section 5.3 admittance at its
rest position in free space, fed by the ground truth (so that what is
measured is the law and the arm, not the force estimate), on the default
plant as robot ``seed``. A ``PUSH_N`` push along x, y or z acts from
``start_s`` to the end. Every force here is ``K_d`` times the tool's
displacement from its rest position just before the push: the force the
admittance renders (eq. 18 at rest). ``push_statics`` is the analysis, shared
with ``vdc-lab study statics``; ``hold_then_push`` the hold and push of the
laws' and arms' tests and of ``vdc-lab study arms``.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT

from app.choices import DEFAULT_CONTROLLER

#: The push [N].
PUSH_N = 10.0
#: The rest position is the mean over this long just before the push [s]:
#: friction leaves it a few micrometres off x_d, which is not the push's doing.
REST_S = 0.2


def push_statics(x: np.ndarray, K_d: np.ndarray, axis: int, k_push: int, k_settled: int,
                 dt: float, push_n: float = PUSH_N) -> dict:
    """The statics of a push along ``axis`` from tick ``k_push`` of the tool positions ``x`` (n, 3) [m].

    Returns (forces are ``K_d`` [N/m] times displacements [N]):
        ``statics_error``: the mean from tick ``k_settled`` on of the pushed
        axis's force over ``push_n``, less 1 [-];
        ``one_second_range``: the smallest and largest 1 s mean of it, the same way [-];
        ``off_axis_n``: the largest mean force on the other two axes [N];
        ``hunting_p2p_n``: the pushed axis's peak-to-peak over the window [N];
        ``hunting_hz``: the largest Welch line of the pushed axis below 2 Hz [Hz].
    """
    per_s = round(1.0 / dt)
    rest = x[k_push - round(REST_S / dt):k_push].mean(axis=0)
    force = (x[k_settled:] - rest) * np.asarray(K_d, dtype=float)
    whole = len(force) // per_s * per_s
    seconds_mean = force[:whole].reshape(-1, per_s, 3).mean(axis=1) if whole else force.mean(axis=0)[None]
    f, p = signal.welch(force[:, axis] - force[:, axis].mean(), fs=1.0 / dt, nperseg=len(force))
    low = (f > 0) & (f < 2.0)
    return {
        "statics_error": float(force[:, axis].mean() / push_n - 1.0),
        "one_second_range": [float(seconds_mean[:, axis].min() / push_n - 1.0),
                             float(seconds_mean[:, axis].max() / push_n - 1.0)],
        "off_axis_n": float(np.max(np.abs(np.delete(force.mean(axis=0), axis)))),
        "hunting_p2p_n": float(np.ptp(force[:, axis])),
        "hunting_hz": float(f[low][np.argmax(p[low])]) if np.any(low) else float("nan"),
    }


def constant_push(axis: int, seed: int = 0, controller: str = DEFAULT_CONTROLLER,
                  seconds: float = 30.0, start_s: float = 2.0, settled_from_s: float = 10.0,
                  observer_model=None, robot: str = DEFAULT_ROBOT) -> dict:
    """Push the tool of robot ``seed`` of arm ``robot`` along ``axis`` (0-2) from
    ``start_s`` to ``seconds`` [s] under ``controller``; ``push_statics`` over
    ``[settled_from_s, seconds]``."""
    from app.simulation import Simulation, SimulationConfig, section53_admittance

    from .common import plant_parameters

    if axis not in (0, 1, 2):
        raise InvalidParameter(f"axis must be 0, 1 or 2 (x, y, z), got {axis!r}")
    if seconds - settled_from_s < 0.5 or settled_from_s < start_s or start_s < REST_S:
        raise InvalidParameter(f"the window [{settled_from_s}, {seconds}] s must lie after the "
                               f"push starts ({start_s} s, itself after {REST_S} s of rest) "
                               "and last 0.5 s or more")
    plant = plant_parameters(seed, model_error_seed=seed, robot=robot)
    plant = plant.replace(obstacle=plant.obstacle.replace(enabled=False))
    adm = section53_admittance()
    sim = Simulation(SimulationConfig(plant=plant, admittance=adm, force_source="truth",
                                      controller=controller, robot=robot),
                     observer_model=observer_model)
    dt = sim.plant.dt
    n, k_push = round(seconds / dt), round(start_s / dt)
    push = np.zeros(6)
    push[axis] = PUSH_N
    x = np.empty((n, 3))
    for k in range(n):
        x[k] = sim.step(push if k >= k_push else None).tool_position
    return push_statics(x, adm.K_d, axis, k_push, round(settled_from_s / dt), dt)


def hold_then_push(sim, push, hold_s: float, settle_s: float, mean_s: float) -> dict:
    """``sim`` (a ``Simulation``) held ``hold_s`` [s] without force, then pushed
    by the wrench ``push`` (6,) [N, N m] at {E} for ``settle_s`` [s] and
    ``mean_s`` [s] more: the tool positions [m] ``x0`` at the start, ``hold``
    (one per tick of the hold), ``rest`` as the push starts and ``pushed``
    (one per tick of the last ``mean_s``); ``drift`` [m] is the tool's largest
    distance from ``x0`` during the hold."""
    x0 = sim.meas.tool_position.copy()
    hold = np.array([sim.step().tool_position for _ in range(int(hold_s * 1000))])
    rest = sim.meas.tool_position.copy()
    sim.run(settle_s, push)
    pushed = np.array([sim.step(push).tool_position for _ in range(int(mean_s * 1000))])
    drift = float(np.max(np.linalg.norm(hold - x0, axis=1)))
    return {"x0": x0, "hold": hold, "rest": rest, "pushed": pushed, "drift": drift}


def rendered_error(positions, rest, K_d, push) -> np.ndarray:
    """``K_d (x - rest) / f - 1`` per axis [-] of the mean of the tool positions
    ``positions`` (k, 3) [m] pushed by the force ``push[:3]`` [N] from ``rest``
    [m]: 0 where the arm renders the spring ``K_d`` [N/m] (3,) exactly."""
    return (np.mean(positions, axis=0) - rest) * np.asarray(K_d) / np.asarray(push)[:3] - 1.0
