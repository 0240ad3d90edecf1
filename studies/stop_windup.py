"""The admittance against joint 6's soft stop: does its state wind up along what the stop blocks?

Two runs on the Gen3's loop, the watch observing only (``studies.watch_patch``):

* ``pull`` (``pull_run``): the drag pulls the tool up and forward from home
  (``JOINT_6_PULL``, the move that turns joint 6 into its lower stop) with at most
  ``PULL_FORCE`` for ``PULL_S``, Table 1's admittance (``K_d = 0``) with
  ``M_d/D_d = 0.1 s``; then the hand lets go and, with no hand on the arm, the
  force the admittance reads carries a constant bias of ``BIAS_N`` along the pull
  (a force estimate's error at rest) for ``REST_S``; then the drag pushes the tool
  ``AWAY_M`` back from the stop for ``AWAY_S``.
* per rendering (``"paper"``: eq. 19; ``"compensated"``: the virtual model) and per
  setting of ``JointLimitParameters.hold_admittance``; the held runs keep it through
  the pull and switch it off at the release when ``hold`` is ``"release"``.

Reported: the fault if any (and when in the rest), joint 6's distance to its stop, the required tool
velocity and the virtual model's lead ``(x_c - x)`` along the pull, the tool's
displacement along it, the watch's 20-80 Hz band RMS and its firings, per second
of the rest, and the tool's motion away from the stop in the push's first
``AWAY_WINDOW_S``.

And ``soak_window`` (``seed0_120s`` ...): the soak itself (``app.soak.SoakRun``,
seeded, its watch observing only from ``t_from`` on, so the firing's moment is the
soak's) from ``t_from`` to ``t_to``, per 0.5 s: the share of ticks in which the damper
held joint 6, how often it switched between held and free, joint 6's distance to its
stop, the required tool velocity and ``x_d - x``, the force the admittance read, the
tool's 20-80 Hz band RMS (zero-phase, as the envelope's classifier) and its peak
frequency (Welch, 10-100 Hz), the contact share, and the watch's firings. The soak
up to a window's start is run once per seed and study run: the loop is copied there
(``studies.loop_checkpoint``) and every variant of that window, and a later window of the
same seed, goes on from a copy.

Run: ``uv run vdc-lab study stop_windup --out static/report/watch/stop``
(``stop_windup.json``).
"""

from __future__ import annotations

import copy
import os
from dataclasses import replace

import numpy as np
from scipy import signal

from .watch_band import WATCH_BAND as _BAND
from .watch_corner_soak import JOINT_6_PULL

STUDIES = {f"{r}_{h}": f"{r} rendering, hold_admittance {h}"
           for r in ("paper", "compensated") for h in ("on", "off", "release")}
#: Soak windows (seed, from, to [s]) around a firing with joint 6 at its stop: seed 0's
#: first and last, seed 2's first and second (of the 10-minute soaks on 0.05 rad/s); seed 2's
#: on 0.2 rad/s (``SOAK_BLENDS``).
WINDOWS = {"seed0_120s": (0, 119.0, 122.0), "seed2_280s": (2, 278.0, 281.0),
           "seed0_598s": (0, 596.0, 599.0), "seed2_394s": (2, 392.0, 395.0),
           "seed2_392s": (2, 390.5, 393.5)}
#: ``resolve_blend`` [rad/s] of the soaks the windows were taken from: the soak runs with it
#: up to a window's start, whatever the default, so that a window stays the recorded soak's.
SOAK_BLEND = 0.05
#: Windows of the soaks on another ``resolve_blend`` [rad/s]: seed 2's firing at 392.2 s on 0.2.
SOAK_BLENDS = {"seed2_392s": 0.2}
#: Settings of the damper's re-solution changed from the window's start (``soak_window``):
#: ``before``, the re-solution taken in full at any cut (the kernel before ``resolve_blend``);
#: ``no_resolve``, ``resolve_held`` off; ``before_rateR``, as ``before`` with the damper's rate R [1/s];
#: ``blendB``, ``resolve_blend`` B [rad/s].
WINDOW_VARIANTS = {"before": {"resolve_blend": 1e-12}, "no_resolve": {"resolve_held": False},
                   "before_rate2": {"resolve_blend": 1e-12, "rate": 2.0},
                   "before_rate8": {"resolve_blend": 1e-12, "rate": 8.0},
                   "blend0.05": {"resolve_blend": 0.05}, "blend0.2": {"resolve_blend": 0.2},
                   "blend0.5": {"resolve_blend": 0.5}}
_WINDOW_RUNS = {name: (name, None) for name in WINDOWS}
_WINDOW_RUNS.update({f"{name}_{v}": (name, v) for name in WINDOWS for v in WINDOW_VARIANTS})
STUDIES.update({run: f"soak seed {WINDOWS[w][0]} from {WINDOWS[w][1]:g} to {WINDOWS[w][2]:g} s"
                     + (f", {v}" if v else "") for run, (w, v) in _WINDOW_RUNS.items()})
PULL_FORCE = 20.0
PULL_S = 4.0
BIAS_N = 2.0
REST_S = 5.0
AWAY_M = 0.05
AWAY_S = 1.0
AWAY_WINDOW_S = 0.3
LAMBDA_B = 0.1


def pull_run(rendering: str, hold: str, rest_s: float = REST_S, bias_n: float = BIAS_N) -> dict:
    """The pull, the biased rest and the push away (module docstring); ``hold`` is
    ``"on"``, ``"off"`` or ``"release"`` (on through the pull, off from the release)."""
    from app.runtime import ControlLoop, LoopConfig
    from app.simulation import SimulationConfig, table1_admittance
    from controller.joint_limits import JointLimitParameters

    from .watch_patch import patch_watch

    fired, phase = [], {"name": "pull"}
    restore = patch_watch(lambda g, m, f: f and fired.append((phase["name"], float(m.t))),
                          lambda: True)
    try:
        loop = ControlLoop(LoopConfig(simulation=SimulationConfig(rendering=rendering,
                                                                  force_source="truth"),
                                      max_human_force=PULL_FORCE))
        ctrl = loop.sim.controller
        ctrl.joint_limits = JointLimitParameters(hold_admittance=hold != "off")
        ctrl._lim_params[:] = ctrl.joint_limits.kernel_parameters()  # read in place by the kernel
        loop.reset()
        loop.resume()
        t1 = table1_admittance()
        loop.set_admittance(t1.replace(M_d=np.asarray(t1.D_d) * LAMBDA_B))
        loop.run_ticks(300)
        u = np.asarray(JOINT_6_PULL) / np.linalg.norm(JOINT_6_PULL)
        loop.set_drag_target(loop.snapshot().tool_position + np.asarray(JOINT_6_PULL))
        loop.run_ticks(int(PULL_S * 1000))
        stop = float(ctrl._lim_stops[0, 5])
        out = {"rendering": rendering, "hold_admittance": hold, "bias_n": bias_n,
               "pull_fault": loop.snapshot().fault,
               "joint6_from_stop_at_release_rad": round(float(loop.sim.meas.q[5] - stop), 4)}
        if out["pull_fault"] is not None:
            lead = (ctrl.admittance.virtual_state[0] - ctrl.tool_position) @ u
            out["lead_at_fault_mm"] = round(float(lead) * 1e3, 1) if rendering == "compensated" else None
            return out
        loop.set_drag_target(None)
        if hold == "release":
            ctrl._lim_params[5] = 0.0
        bias = np.r_[bias_n * u, 0.0, 0.0, 0.0]
        update = ctrl.update
        ctrl.update = lambda q, dq, phi, dphi, f_e, *a, **k: update(q, dq, phi, dphi, f_e + bias,
                                                                   *a, **k)
        phase["name"] = "rest"
        x0, rows, fault_s = ctrl.tool_position.copy(), [], None
        for k in range(int(rest_s * 1000)):
            loop.run_ticks(1)
            if fault_s is None and loop.snapshot().fault is not None:
                fault_s = (k + 1) / 1000.0
            m = loop.sim.meas
            rows.append(np.r_[m.tool_velocity[:3], m.q[5] - stop, ctrl.required_tool_velocity[:3] @ u,
                              (ctrl.admittance.virtual_state[0] - ctrl.tool_position) @ u,
                              (ctrl.tool_position - x0) @ u])
        d = np.array(rows)
        band = np.linalg.norm(signal.sosfiltfilt(_BAND, d[:, :3], axis=0), axis=1)
        per_s = [slice(k * 1000, (k + 1) * 1000) for k in range(int(rest_s))]
        out.update({
            "rest_fault": loop.snapshot().fault,
            "rest_fault_s": fault_s,
            "band_rms_per_s_mm_s": [round(float(np.sqrt(np.mean(band[s] ** 2))) * 1e3, 2) for s in per_s],
            "joint6_from_stop_min_per_s_mrad": [round(float(d[s, 3].min()) * 1e3, 2) for s in per_s],
            "required_speed_into_stop_per_s_mm_s": [round(float(d[s, 4].mean()) * 1e3, 2) for s in per_s],
            "model_lead_end_per_s_mm": ([round(float(d[s, 5][-1]) * 1e3, 2) for s in per_s]
                                        if rendering == "compensated" else None),
            "tool_along_pull_end_mm": round(float(d[-1, 6]) * 1e3, 2),
        })
        ctrl.update = update
        phase["name"] = "away"
        x1 = ctrl.tool_position.copy()
        loop.set_drag_target(x1 - AWAY_M * u)
        away = []
        for _ in range(int(AWAY_S * 1000)):
            loop.run_ticks(1)
            away.append(float((x1 - ctrl.tool_position) @ u))
        k = int(AWAY_WINDOW_S * 1000)
        out.update({"away_fault": loop.snapshot().fault,
                    "away_mm_after_window": round(away[k - 1] * 1e3, 2),
                    "away_mm_after_push": round(away[-1] * 1e3, 2),
                    "watch_fired": [(p, round(t, 3)) for p, t in fired]})
        loop.stop()
        return out
    finally:
        restore()


def _set_limits(ctrl, **settings) -> None:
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
        _set_limits(loop.sim.controller, resolve_blend=blend)
        run = SoakRun(loop, np.random.default_rng(seed), ticks_total)
    while run.loop.sim.meas.t < t_from:
        run.chunk()
    _CHECKPOINTS[(seed, blend)] = {"loop": clone(run.loop), "rng": copy.deepcopy(run.rng), "tick": run.tick,
                          "drag_until": run.drag_until, "report": copy.deepcopy(run.report),
                          "t": float(run.loop.sim.meas.t)}
    return run


def soak_window(seed: int, t_from: float, t_to: float, variant: str | None = None,
                soak_blend: float = SOAK_BLEND) -> dict:
    """The soak (on ``resolve_blend`` ``soak_blend`` [rad/s]) from ``t_from`` to ``t_to`` [s],
    watch observing only (module docstring), with the ``WINDOW_VARIANTS[variant]`` settings
    of the damper from ``t_from`` on."""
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
        rows.append(np.r_[m.t, min(m.q[5] - low, high - m.q[5]), held,
                          c._dq_r[5], c.required_tool_velocity[:3], m.tool_velocity[:3],
                          c.x_d - c.tool_position, sim.f_e[:3], m.in_contact, c._dq_r])
        if f:
            fired.append(round(float(m.t), 2))

    restore = patch_watch(record, lambda: on["v"])
    try:
        compile_tick_kernels()
        run = _soak_at(seed, t_from, int(round(t_to * 1000)), soak_blend)
        loop = box["loop"] = run.loop
        _set_limits(loop.sim.controller, **(WINDOW_VARIANTS[variant] if variant else {}))
        blend = loop.sim.controller.joint_limits.resolve_blend
        on["v"] = True
        while not run.done:
            run.chunk()
        loop.stop()
    finally:
        restore()
    d = np.array(rows)
    band = signal.sosfiltfilt(_BAND, d[:, 7:10], axis=0)
    switch = np.r_[False, d[1:, 2] != d[:-1, 2]]
    other = np.delete(d[:, 17:24], 5, axis=1)  # the other joints' dq_r
    jump = np.r_[0.0, np.abs(np.diff(other, axis=0)).max(axis=1)]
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
            "joint6_from_stop_mrad": [round(float(d[s, 1].min()) * 1e3, 1), round(float(d[s, 1].max()) * 1e3, 1)],
            "required_velocity_mm_s": [round(float(v) * 1e3, 1) for v in d[s, 4:7].mean(axis=0)],
            "x_d_minus_x_mm": [round(float(v) * 1e3, 1) for v in d[s, 10:13][-1]],
            "force_n": [round(float(v), 2) for v in d[s, 13:16].mean(axis=0)],
            "band_rms_mm_s": round(float(np.sqrt(np.mean(np.sum(band[s] ** 2, axis=1)))) * 1e3, 1),
            "peak_hz": float(f[np.argmax(p.sum(axis=1) * ((f > 10) & (f < 100)))]),
            "contact_share": round(float(d[s, 16].mean()), 2)})
    return {"seed": seed, "from_s": t_from, "to_s": t_to, "variant": variant or "default",
            "resolve_blend": blend,
            "watch_fired_s": fired, "windows": windows}


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .study_runner import run_named_studies

    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study stop_windup --out {out}",
              "pull_force_n": PULL_FORCE, "bias_n": BIAS_N, "rest_s": REST_S,
              "away_window_s": AWAY_WINDOW_S, "lambda_b_s": LAMBDA_B}

    def run_one(name: str) -> dict:
        if name in _WINDOW_RUNS:
            window, variant = _WINDOW_RUNS[name]
            return soak_window(*WINDOWS[window], variant=variant,
                               soak_blend=SOAK_BLENDS.get(window, SOAK_BLEND))
        rendering, hold = name.split("_")
        return pull_run(rendering, hold)

    return run_named_studies(out, only, tuple(STUDIES), run_one, "stop_windup.json", header)


__all__ = ["AWAY_WINDOW_S", "BIAS_N", "PULL_FORCE", "SOAK_BLEND", "SOAK_BLENDS", "STUDIES", "WINDOWS",
           "WINDOW_VARIANTS",
           "pull_run", "run_study",
           "soak_window"]
