"""Where the stiffness estimate's steps come from under the soak's random use.

Runs ``vdc-lab soak``'s random use (``app.soak``; ``--use push``: a smooth
three-axis push in free drag instead) for a few simulated minutes
with one of the stiffness adaptations of ``app.choices.KF_LAWS`` and adds up,
per joint, the change of ``kf_hat`` (before its projection, relative to the
true ``k_f``) that each term of ``s_kf`` asked for (``controller.flexible_joint``):

* ``velocity``: eq. 40's ``w (phi_r - q_r) [(dphi_r - dphi) - (dq_r - dq)]``;
* ``deflection``: ``lambda s_d``; without a dead zone it splits exactly into
  ``deflection_stiffness``, what the filtered *true* torque and deflection
  give (the stiffness error itself), and ``deflection_sensors``, the rest
  (torque-sensor bias, drift and noise, encoder quantisation);
* ``toward_truth``, ``away_from_truth``: the steps ``kf_hat`` actually took
  (after its projection) toward and away from the true ``k_f``, added up, and
  ``ticks_stepping_away``, how many ticks stepped away::

    uv run python -m benchmarks.kf_drift --minutes 2 --seed 0 --kf-law eq40 \\
        --json static/report/soak_kf/drift_eq40_seed0.json

A measurement, not a test: it wraps the joint layer's ``torques`` of one loop.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


#: ``--use``: the soak's random use, or a smooth three-axis push in free drag.
USES = ("soak", "push")
#: The push: its force [N] and the periods [s] of its direction's three components.
PUSH_FORCE, PUSH_PERIODS = 15.0, (12.0, 9.0, 15.0)


def _smooth_push(loop, rng, ticks: int) -> None:
    """Free drag under a push of ``PUSH_FORCE`` whose direction turns smoothly.

    The drag spring's target is set every 100 ms at ``PUSH_FORCE / k`` from
    the tool along ``d(t) = (sin, cos, sin)(2 pi t / PUSH_PERIODS)``, normalised
    (``rng`` unused: the push is scripted).
    """
    k = loop.config.drag_stiffness
    for start in range(0, ticks, 100):
        t = start * 1e-3
        d = np.array([np.sin(2 * np.pi * t / PUSH_PERIODS[0]),
                      np.cos(2 * np.pi * t / PUSH_PERIODS[1]),
                      np.sin(2 * np.pi * t / PUSH_PERIODS[2])])
        loop.set_drag_target(loop.snapshot().tool_position + PUSH_FORCE / k * d / np.linalg.norm(d))
        loop.run_ticks(min(100, ticks - start))


def measure(minutes: float, seed: int, kf_law: str, use: str = "soak") -> dict:
    """The per-joint sums (module docstring) of one run."""
    from app.runtime import ControlLoop, LoopConfig
    from app.simulation import SimulationConfig
    from app.soak import _drive, kf_law_gains
    from controller.adaptation import dead_zone
    from controller.stiffness_adaptation import DEFLECTION_F, TORQUE_F

    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(gains=kf_law_gains(kf_law))))
    sim, joints = loop.sim, loop.sim.controller.joints
    truth = np.asarray(sim.plant.joint_stiffness, dtype=float)
    rate = np.asarray(joints.rho_kf) * joints.dt
    w, lam, width = joints.kf_velocity_weight, joints.kf_position_weight, joints.kf_dead_zone
    alpha = joints._kf_alpha
    n = len(truth)
    sums = {k: np.zeros(n) for k in ("velocity", "deflection", "deflection_stiffness",
                                     "deflection_sensors", "toward_truth", "away_from_truth")}
    steps_away = np.zeros(n, dtype=np.int64)
    true_filter = np.zeros((2, n))  # the true torque and deflection, filtered alike
    torques = joints.torques

    def counted(q, dq, phi, dphi, dq_r, ddq_r, tau_link, adapt=True, tau_t=None, **kw):
        k = joints.kf_hat.copy()
        fresh = joints._kf_filter[2] == 0.0  # the filters restart at this tick's readings
        out = torques(q, dq, phi, dphi, dq_r, ddq_r, tau_link, adapt=adapt, tau_t=tau_t, **kw)
        spring = sim.meas.tau_t_true
        sample = np.array([spring, spring / truth])
        true_filter[:] += alpha * (sample - true_filter)
        true_filter[:, fresh] = sample[:, fresh]
        if adapt and joints.flexible:
            tau_f, defl_f = joints._kf_filter[TORQUE_F], joints._kf_filter[DEFLECTION_F]
            e_tau = tau_f - k * defl_f
            zoned = np.array([dead_zone(e, d) for e, d in zip(e_tau, width)])
            e_true = true_filter[0] - k * true_filter[1]
            sums["velocity"] += rate * w * (joints.tau_tid / k) * (
                (joints.dphi_r - dphi) - (dq_r - dq)) / truth
            sums["deflection"] += rate * lam * defl_f * zoned / k / truth
            sums["deflection_stiffness"] += rate * lam * defl_f * e_true / k / truth
            sums["deflection_sensors"] += rate * lam * defl_f * (e_tau - e_true) / k / truth
            step = (joints.kf_hat - k) * np.sign(truth - k) / truth  # > 0: toward the truth
            sums["toward_truth"] += np.maximum(step, 0.0)
            sums["away_from_truth"] += np.maximum(-step, 0.0)
            steps_away[:] += step < 0.0
        return out

    joints.torques = counted
    kf0 = joints.kf_hat.copy()
    (_drive if use == "soak" else _smooth_push)(loop, np.random.default_rng(seed),
                                                  int(round(minutes * 60_000)))
    result = {"minutes": minutes, "seed": seed, "kf_law": kf_law, "use": use,
              "kf_start_over_true": (kf0 / truth).tolist(),
              "kf_end_over_true": (joints.kf_hat / truth).tolist()}
    if np.any(width > 0):  # the split is exact only without a dead zone
        del sums["deflection_stiffness"], sums["deflection_sensors"]
    result.update({f"sum_{k}": v.tolist() for k, v in sums.items()})
    result["ticks_stepping_away"] = steps_away.tolist()
    return result


def main(argv: list[str] | None = None) -> int:
    from app.choices import DEFAULT_KF_LAW, KF_LAWS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=2.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kf-law", choices=KF_LAWS, default=DEFAULT_KF_LAW)
    parser.add_argument("--use", choices=USES, default="soak")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    result = measure(args.minutes, args.seed, args.kf_law, args.use)
    text = json.dumps(result, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
