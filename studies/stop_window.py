"""A soak window at joint 6's soft stop, run again from a copy of the loop with one thing changed.

``soak_window`` (``seed0_120s`` ...): the soak itself (``app.soak.SoakRun``, seeded, its
watch observing only from ``t_from`` on, so the firing's moment is the soak's) from
``t_from`` to ``t_to``, per 0.5 s: the share of ticks in which the damper held joint 6,
how often it switched between held and free, the largest step of the other joints'
required velocity from one tick to the next at a switch and otherwise, the step of joint
6's own required velocity before the damper (the plain solution of eq. 35, recomputed from
the tick's Jacobian, required twist and null-space velocity), joint 6's distance to its
stop (the soak's stop, also when a variant moves it), the required tool velocity and
``x_d - x``, the force the admittance read, the tool's 20-80 Hz band RMS (zero-phase, as
the envelope's classifier) and its peak frequency (Welch, 10-100 Hz), the contact share,
and the watch's firings. The soak up to a window's start is run once per seed and study
run: the loop is copied there (``studies.loop_checkpoint``) and every variant of that
window, and a later window of the same seed, goes on from a copy.

A variant changes, from the window's start, either the damper's settings
(``WINDOW_VARIANTS``, a ``JointLimitParameters`` change) or one cause in the plant or the
loop (``WINDOW_CHANGES``): joint 6's soft stop moved outward or taken away, the obstacle
softer or gone, the force read from the plant's truth, no inertia shaping, a more damped
pseudo-inverse; or a candidate loop change or a gain probe: the pseudo-inverse's variable
damping from a larger threshold (``ROBUST_DAMPING``), the link/object or motor velocity gains
scaled (``GAIN_PROBES``), the measured tool acceleration low-passed at another cut-off
(``ACCELERATION_CUTOFFS``), a joint speed limit (``SPEED_LIMITS``, a damper setting).
"""

from __future__ import annotations

import copy
import os
from dataclasses import replace

import numpy as np
from scipy import signal

from .watch_band import WATCH_BAND as _BAND
from .window_candidates import (ACCELERATION_CUTOFFS, GAIN_PROBES, ROBUST_DAMPING,
                                acceleration_cutoff, gain_probe, robust_damping)

#: Soak windows (seed, from, to [s]) around a firing with joint 6 at its stop: seed 0's
#: first and last, seed 2's first and second (of the 10-minute soaks on 0.05 rad/s); seed 2's
#: on 0.2 rad/s (``SOAK_BLENDS``).
WINDOWS = {"seed0_120s": (0, 119.0, 122.0), "seed2_280s": (2, 278.0, 281.0),
           "seed0_598s": (0, 596.0, 599.0), "seed2_394s": (2, 392.0, 395.0),
           "seed2_392s": (2, 390.5, 393.5)}
#: ``resolve_blend`` [rad/s] of the soaks the windows were taken from: the soak runs with it
#: up to a window's start, whatever the default, so that a window stays the recorded soak's.
SOAK_BLEND = 0.05
#: The damper's other settings of the recorded soaks, whatever the defaults (added since).
SOAK_LIMITS = {"resolve_margin": 0.0, "release_band": 0.0, "resolve_damping": 0.0}
#: Windows of the soaks on another ``resolve_blend`` [rad/s]: seed 2's firing at 392.2 s on 0.2.
SOAK_BLENDS = {"seed2_392s": 0.2}
#: ``speedV`` variants' ``speed_limit`` [rad/s]: the Gen3's slowest joint speed in its URDF
#: (joints 5-7, 1.2218 rad/s; joints 1-4 1.3963), and 2.
SPEED_LIMITS = (1.2218, 2.0)
#: Settings of the damper's re-solution changed from the window's start (``soak_window``):
#: ``before``, the re-solution taken in full at any cut (the kernel before ``resolve_blend``);
#: ``no_resolve``, ``resolve_held`` off; ``before_rateR``, as ``before`` with the damper's rate R [1/s];
#: ``blendB``, ``resolve_blend`` B [rad/s]; ``marginM``, ``resolve_margin`` M [rad/s];
#: ``bandB``, ``release_band`` B [rad/s]; ``rdampR``, ``resolve_damping`` R [-]; ``speedV``,
#: ``speed_limit`` V [rad/s].
WINDOW_VARIANTS = {"before": {"resolve_blend": 1e-12}, "no_resolve": {"resolve_held": False},
                   "before_rate2": {"resolve_blend": 1e-12, "rate": 2.0},
                   "before_rate8": {"resolve_blend": 1e-12, "rate": 8.0},
                   "blend0.05": {"resolve_blend": 0.05}, "blend0.2": {"resolve_blend": 0.2},
                   "blend0.5": {"resolve_blend": 0.5},
                   **{f"margin{m:g}": {"resolve_margin": m} for m in (0.0, 0.25, 0.5, 1.0)},
                   **{f"band{b:g}": {"release_band": b} for b in (0.0, 0.25, 0.5, 1.0)},
                   **{f"rdamp{r:g}": {"resolve_damping": r} for r in (0.1, 0.2)},
                   "band0.5_rdamp0.1": {"release_band": 0.5, "resolve_damping": 0.1},
                   **{f"blend0.2_rdamp{r:g}": {"resolve_blend": 0.2, "resolve_damping": r}
                      for r in (0.1, 0.2)},
                   **{f"speed{v:g}": {"speed_limit": v} for v in SPEED_LIMITS}}
#: How far ``joint6_stop_out`` moves joint 6's soft stops outward [rad]: 0.06 of the 0.12 rad
#: between stop and limit, the fault monitor's 0.05 rad margin still beyond them.
JOINT6_STOP_SHIFT = 0.06
#: The obstacle's stiffness in ``obstacle_soft`` [N/m] (the soak's is the default 5 kN/m).
SOFT_OBSTACLE = 1000.0
#: ``damped``: the pseudo-inverse's singular threshold and largest damping (eq. 35) [-]
#: (``FeedbackGains``: 0.05 and 0.05).
DAMPED_SINGULAR = 0.1


def _joint6_stop_out(loop) -> None:
    stops = loop.sim.controller._lim_stops  # read in place by the kernels
    stops[0, 5] -= JOINT6_STOP_SHIFT
    stops[1, 5] += JOINT6_STOP_SHIFT


def _obstacle_soft(loop) -> None:
    loop.sim.plant.set_obstacle(stiffness=SOFT_OBSTACLE)


def _obstacle_off(loop) -> None:
    plant = loop.sim.plant
    set_obstacle = plant.set_obstacle
    plant.set_obstacle = lambda enabled=None, *a, **k: set_obstacle(False, *a, **k)
    plant.set_obstacle(False)


def _joint6_free(loop) -> None:
    stops = loop.sim.controller._lim_stops
    stops[0, 5], stops[1, 5] = -np.inf, np.inf


def _no_inertia(loop) -> None:
    sim = loop.sim
    set_admittance = sim.set_admittance
    sim.set_admittance = lambda params: set_admittance(params.replace(M_d=np.zeros(3)))
    sim.set_admittance(sim.controller.admittance.params)


def _damped(loop) -> None:
    ctrl = loop.sim.controller
    ctrl._thr2 = ctrl._max_damping2 = DAMPED_SINGULAR ** 2  # passed to the kernel every tick


def _truth_fed(loop) -> None:
    sim = loop.sim
    sim.set_force_source("truth")
    sim.set_force_source = lambda source: None  # the soak's later switches are ignored


#: One cause removed from the window's start: joint 6's soft stops moved out by
#: ``JOINT6_STOP_SHIFT`` (barrier and damper alike), or taken away (the fault monitor's hard
#: limit left); the obstacle at ``SOFT_OBSTACLE``; the obstacle gone (the soak's later obstacle
#: events keep it off); the admittance fed by the plant's true external wrench (the soak's later
#: source switches ignored); no inertia shaping (``M_d`` = 0 on every axis, also in the soak's
#: later draws: eq. 19's ``Lambda_b`` term off); the pseudo-inverse damped from
#: ``s_min`` < ``DAMPED_SINGULAR`` on, up to that damping.
WINDOW_CHANGES = {"joint6_stop_out": _joint6_stop_out, "joint6_free": _joint6_free,
                  "obstacle_soft": _obstacle_soft, "obstacle_off": _obstacle_off,
                  "truth_fed": _truth_fed, "no_inertia": _no_inertia, "damped": _damped,
                  **{k: robust_damping(*v) for k, v in ROBUST_DAMPING.items()},
                  **{k: gain_probe(*v) for k, v in GAIN_PROBES.items()},
                  **{k: acceleration_cutoff(v) for k, v in ACCELERATION_CUTOFFS.items()}}
#: Every window run: name -> (window, variant or None).
WINDOW_RUNS = {name: (name, None) for name in WINDOWS}
WINDOW_RUNS.update({f"{name}_{v}": (name, v) for name in WINDOWS
                    for v in (*WINDOW_VARIANTS, *WINDOW_CHANGES)})


def set_limits(ctrl, **settings) -> None:
    """``ctrl``'s ``JointLimitParameters`` with ``settings`` changed, from its next tick on."""
    ctrl.joint_limits = replace(ctrl.joint_limits, **settings)
    ctrl._lim_params[:] = ctrl.joint_limits.kernel_parameters()  # read in place by the kernel


#: Per seed and blend, the latest copy of the soak taken at a window's start (``_soak_at``).
_CHECKPOINTS: dict[tuple[int, float], dict] = {}


def _soak_at(seed: int, t_from: float, ticks_total: int, blend: float):
    """The soak (seed ``seed``, ``resolve_blend`` ``blend`` [rad/s], the watch acting) at
    ``t_from`` [s], as a ``SoakRun`` of ``ticks_total`` ticks: run from a copy of the latest
    checkpoint of that seed and blend at or before ``t_from`` (else from the start), and a copy
    of it kept as their checkpoint."""
    from app.runtime import ControlLoop
    from app.soak import SoakRun

    from .loop_checkpoint import clone

    point = _CHECKPOINTS.get((seed, blend))
    if point is not None and point["t"] <= t_from:
        loop = clone(point["loop"])
        run = SoakRun(loop, copy.deepcopy(point["rng"]), ticks_total)
        run.tick, run.drag_until = point["tick"], point["drag_until"]
        run.report = copy.deepcopy(point["report"])
        run.seen_event = loop.snapshot().stability.last
    else:
        loop = ControlLoop()
        set_limits(loop.sim.controller, resolve_blend=blend, **SOAK_LIMITS)
        run = SoakRun(loop, np.random.default_rng(seed), ticks_total)
    while run.loop.sim.meas.t < t_from:
        run.chunk()
    _CHECKPOINTS[(seed, blend)] = {"loop": clone(run.loop), "rng": copy.deepcopy(run.rng), "tick": run.tick,
                          "drag_until": run.drag_until, "report": copy.deepcopy(run.report),
                          "t": float(run.loop.sim.meas.t)}
    return run


def _plain_solution(c) -> np.ndarray:
    """The tick's required joint velocity before the damper [rad/s]: (35) with its damping
    (``hierarchical_kernels._damped_pseudo_inverse``), from the controller's arrays."""
    jac, post = c.chain.J, c._post
    a = jac @ jac.T
    s_min2 = float(np.linalg.eigvalsh(a)[0])
    if s_min2 < c._thr2:
        a = a + c._max_damping2 * (1.0 - max(s_min2, 0.0) / c._thr2) * np.eye(6)
    return jac.T @ np.linalg.solve(a, c._EV_r - jac @ post) + post


def _smallest_singular_values(jac) -> tuple[float, float]:
    """The smallest singular value of the Jacobian and of its columns but joint 6's [-]."""
    held = jac.copy()
    held[:, 5] = 0.0
    return tuple(float(np.sqrt(max(np.linalg.eigvalsh(j @ j.T)[0], 0.0))) for j in (jac, held))


def soak_window(seed: int, t_from: float, t_to: float, variant: str | None = None,
                soak_blend: float = SOAK_BLEND) -> dict:
    """The soak (on ``resolve_blend`` ``soak_blend`` [rad/s]) from ``t_from`` to ``t_to`` [s],
    watch observing only (module docstring), with ``variant`` (``WINDOW_VARIANTS`` or
    ``WINDOW_CHANGES``) from ``t_from`` on. With ``STOP_WINDOW_TICKS`` set in the environment,
    the per-tick record goes to that folder as ``seed{S}_{from}_{variant}.npy`` too."""
    from app.runtime.kernel_warmup import compile_tick_kernels

    from .watch_patch import patch_watch

    rows, fired, on = [], [], {"v": False}
    box = {}

    def record(g, m, f):
        if not on["v"]:
            return
        c, sim = box["loop"].sim.controller, box["loop"].sim
        low, high = c._lim_stops[0, 5], c._lim_stops[1, 5]
        rate = c._lim_params[0]
        upper = max(rate * (high - m.q[5]), -c._lim_params[3])  # the damper's bounds
        lower = min(-rate * (m.q[5] - low), c._lim_params[3])
        held = abs(c._dq_r[5] - upper) < 1e-12 or abs(c._dq_r[5] - lower) < 1e-12
        soak_low, soak_high = box["stops"]
        rows.append(np.r_[m.t, min(m.q[5] - soak_low, soak_high - m.q[5]), held,
                          c._dq_r[5], c.required_tool_velocity[:3], m.tool_velocity[:3],
                          c.x_d - c.tool_position, sim.f_e[:3], m.in_contact, c._dq_r,
                          _plain_solution(c), _smallest_singular_values(c.chain.J)])
        if f:
            fired.append(round(float(m.t), 2))

    restore = patch_watch(record, lambda: on["v"])
    try:
        compile_tick_kernels()
        run = _soak_at(seed, t_from, int(round(t_to * 1000)), soak_blend)
        loop = box["loop"] = run.loop
        ctrl = loop.sim.controller
        box["stops"] = (float(ctrl._lim_stops[0, 5]), float(ctrl._lim_stops[1, 5]))
        if variant in WINDOW_CHANGES:
            WINDOW_CHANGES[variant](loop)
        else:
            set_limits(ctrl, **(WINDOW_VARIANTS[variant] if variant else {}))
        blend = ctrl.joint_limits.resolve_blend
        on["v"] = True
        while not run.done:
            run.chunk()
        fault = loop.snapshot().fault
        loop.stop()
    finally:
        restore()
    d = np.array(rows)
    if os.environ.get("STOP_WINDOW_TICKS"):
        np.save(os.path.join(os.environ["STOP_WINDOW_TICKS"],
                             f"seed{seed}_{t_from:g}_{variant or 'default'}.npy"), d)
    return {"seed": seed, "from_s": t_from, "to_s": t_to, "variant": variant or "default",
            "resolve_blend": blend, "fault": fault,
            "watch_fired_s": fired, "windows": _per_half_second(d)}


def _per_half_second(d: np.ndarray) -> list[dict]:
    """The per-tick record ``d`` (``soak_window``'s rows) summed up per 0.5 s."""
    band = signal.sosfiltfilt(_BAND, d[:, 7:10], axis=0)
    switch = np.r_[False, d[1:, 2] != d[:-1, 2]]
    other = np.delete(d[:, 17:24], 5, axis=1)  # the other joints' dq_r
    jump = np.r_[0.0, np.abs(np.diff(other, axis=0)).max(axis=1)]
    plain6 = np.r_[0.0, np.abs(np.diff(d[:, 29]))]  # joint 6's dq_r before the damper
    windows = []
    for a in np.arange(d[0, 0], d[-1, 0] - 0.499, 0.5):
        s = (d[:, 0] >= a) & (d[:, 0] < a + 0.5)
        f, p = signal.welch(d[s, 7:10] - d[s, 7:10].mean(axis=0), fs=1000.0, nperseg=int(s.sum()), axis=0)
        windows.append({
            "t": round(float(a), 1), "joint6_held_share": round(float(d[s, 2].mean()), 2),
            "joint6_switches_per_s": round(float(np.abs(np.diff(d[s, 2])).sum() / 0.5), 1),
            "other_dq_r_step_at_switch_mrad_s": (round(float(np.median(jump[s & switch])) * 1e3, 1)
                                                 if (s & switch).any() else None),
            "other_dq_r_step_otherwise_mrad_s": round(float(np.median(jump[s & ~switch])) * 1e3, 1),
            "joint6_plain_step_mrad_s": round(float(np.median(plain6[s])) * 1e3, 1),
            "joint6_plain_mrad_s": [round(float(v) * 1e3) for v in np.percentile(d[s, 29], (5, 95))],
            "s_min": [round(float(d[s, 31].min()), 4), round(float(d[s, 31].max()), 4)],
            "s_min_without_joint6": round(float(d[s, 32].max()), 4),
            "joint6_from_stop_mrad": [round(float(d[s, 1].min()) * 1e3, 1), round(float(d[s, 1].max()) * 1e3, 1)],
            "required_velocity_mm_s": [round(float(v) * 1e3, 1) for v in d[s, 4:7].mean(axis=0)],
            "x_d_minus_x_mm": [round(float(v) * 1e3, 1) for v in d[s, 10:13][-1]],
            "force_n": [round(float(v), 2) for v in d[s, 13:16].mean(axis=0)],
            "band_rms_mm_s": round(float(np.sqrt(np.mean(np.sum(band[s] ** 2, axis=1)))) * 1e3, 1),
            "peak_hz": float(f[np.argmax(p.sum(axis=1) * ((f > 10) & (f < 100)))]),
            "contact_share": round(float(d[s, 16].mean()), 2)})
    return windows


__all__ = ["JOINT6_STOP_SHIFT", "SOAK_BLEND", "SOAK_BLENDS", "SOFT_OBSTACLE", "SPEED_LIMITS", "WINDOWS",
           "WINDOW_CHANGES", "WINDOW_RUNS", "WINDOW_VARIANTS", "set_limits", "soak_window"]
