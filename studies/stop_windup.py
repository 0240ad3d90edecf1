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

And the soak windows at joint 6's stop (``seed0_120s`` ...), each with its variants:
``studies.stop_window``.

Run: ``uv run vdc-lab study stop_windup --out static/report/watch/stop``
(``stop_windup.json``).
"""

from __future__ import annotations

import os

import numpy as np
from scipy import signal

from .stop_window import (SOAK_BLEND, SOAK_BLENDS, WINDOW_RUNS, WINDOW_VARIANTS, WINDOWS,
                          soak_window)
from .watch_band import WATCH_BAND as _BAND
from .watch_corner_soak import JOINT_6_PULL

STUDIES = {f"{r}_{h}": f"{r} rendering, hold_admittance {h}"
           for r in ("paper", "compensated") for h in ("on", "off", "release")}
STUDIES.update({run: f"soak seed {WINDOWS[w][0]} from {WINDOWS[w][1]:g} to {WINDOWS[w][2]:g} s"
                     + (f", {v}" if v else "") for run, (w, v) in WINDOW_RUNS.items()})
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


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .study_runner import run_named_studies

    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study stop_windup --out {out}",
              "pull_force_n": PULL_FORCE, "bias_n": BIAS_N, "rest_s": REST_S,
              "away_window_s": AWAY_WINDOW_S, "lambda_b_s": LAMBDA_B}

    def run_one(name: str) -> dict:
        if name in WINDOW_RUNS:
            window, variant = WINDOW_RUNS[name]
            return soak_window(*WINDOWS[window], variant=variant,
                               soak_blend=SOAK_BLENDS.get(window, SOAK_BLEND))
        rendering, hold = name.split("_")
        return pull_run(rendering, hold)

    return run_named_studies(out, only, tuple(STUDIES), run_one, "stop_windup.json", header)


__all__ = ["AWAY_WINDOW_S", "BIAS_N", "PULL_FORCE", "SOAK_BLEND", "SOAK_BLENDS", "STUDIES", "WINDOWS",
           "WINDOW_VARIANTS",
           "pull_run", "run_study",
           "soak_window"]
