"""The step-response tolerance of ``tests/test_push_panel.py``, measured: right loop against wrong ones.

The test pushes 10 N on z for 2 s (``PushProfile("fz", "step", 10, 2)``)
into a loop rendering M/D/K = 20/300/1500 on z and compares the tool's motion
with the analytic response (``app.push.compare_push``: RMS error over the
peak desired response [%]). Here the same pushes, through the same code path
(``ControlLoop.start_push``, 0.3 s at rest first), on each sensor-noise seed
(``PlantParameters.with_seed``; the robot, and so the observer's identified
model, stays the default one), each observer recipe and force source:

- ``right``: the loop renders 20/300/1500; its error against 20/300/1500;
- ``mass x2``: the loop renders 40/300/1500; its error against 20/300/1500;
- ``K 1200`` / ``K 1800``: the right loop's motion against 20/300/K.

Besides the test's error over the whole push, the error over its first
``EARLY_S`` (where the mass shapes the response; later the steady state
F / K does) and over a ``LONG_S`` step::

    uv run python -m benchmarks.push_tolerance --json /tmp/push_tolerance.json

A measurement, not a test; the test's tolerance is stated against it.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from benchmarks.output import report

#: The pushed axis' desired admittance and the wrong mass a loop renders instead.
MDK, WRONG_M = (20.0, 300.0, 1500.0), 40.0
#: The wrong stiffnesses the right loop's motion is compared against.
WRONG_K = (1200.0, 1800.0)
#: Step amplitude [N], the test's duration and a longer one [s], the early part [s].
AMPLITUDE, DURATION, LONG_S, EARLY_S = 10.0, 2.0, 4.0, 0.5
#: Sensor-noise seeds (the default plant's is 0).
SEEDS = (0, 1, 2, 3, 4)
#: (observer recipe, force source) pairs.
CASES = (("identified", "observer"), ("nominal_inertia", "observer"), ("identified", "truth"))


def push(recipe: str, source: str, seed: int, m: float, duration: float):
    """The recorded trace of one step push (module docstring)."""
    from app.plant import load_default_plant_parameters
    from app.push import PushProfile
    from app.runtime.config import LoopConfig
    from app.runtime.loop import ControlLoop
    from app.simulation import SimulationConfig
    from controller.admittance import AdmittanceParameters

    admittance = AdmittanceParameters(M_d=[25.0, 25.0, m], D_d=[250.0, 250.0, MDK[1]],
                                      K_d=[0.0, 0.0, MDK[2]])
    plant = load_default_plant_parameters().with_seed(seed)
    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(
        admittance=admittance, force_source=source, observer_recipe=recipe, plant=plant)))
    loop.run_ticks(300)
    loop.start_push(PushProfile("fz", "step", AMPLITUDE, duration))
    loop.run_ticks(int(round(duration * 1000)))
    return loop.push_trace()


def errors(trace, mdk) -> dict:
    """The error [%] of ``trace`` against ``mdk``: whole push and its first ``EARLY_S``."""
    from app.push import compare_push

    whole = compare_push(dataclasses.replace(trace, mdk=mdk)).error_percent
    n = int(round(EARLY_S * 1000))
    early = compare_push(dataclasses.replace(trace, mdk=mdk, t=trace.t[:n], force=trace.force[:n],
                                             motion=trace.motion[:n])).error_percent
    return {"whole": float(whole), "early": float(early)}


def measure(recipe: str, source: str, seed: int) -> dict:
    right = push(recipe, source, seed, MDK[0], DURATION)
    heavy = push(recipe, source, seed, WRONG_M, DURATION)
    long_right = push(recipe, source, seed, MDK[0], LONG_S)
    long_heavy = push(recipe, source, seed, WRONG_M, LONG_S)
    row = {"recipe": recipe, "force_source": source, "seed": seed,
           "right": errors(right, MDK), "mass x2": errors(heavy, MDK),
           "right long": errors(long_right, MDK)["whole"],
           "mass x2 long": errors(long_heavy, MDK)["whole"],
           "steady_ratio": float(right.motion[-100:].mean() / (AMPLITUDE / MDK[2]))}
    for k in WRONG_K:
        row[f"K {k:g}"] = errors(right, (MDK[0], MDK[1], k))
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.push_tolerance",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--json", help="also write the figures here")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    args = parser.parse_args(argv)
    rows = [measure(recipe, source, seed) for recipe, source in CASES for seed in args.seeds]
    lines = [f"10 N z step, M/D/K {MDK[0]:g}/{MDK[1]:g}/{MDK[2]:g}; error [%] over {DURATION:g} s "
             f"(first {EARLY_S:g} s), and over a {LONG_S:g} s step"]
    for r in rows:
        lines.append(
            f"{r['recipe']:>15} {r['force_source']:>8} seed {r['seed']}: right "
            f"{r['right']['whole']:.2f} ({r['right']['early']:.2f}); mass x2 "
            f"{r['mass x2']['whole']:.2f} ({r['mass x2']['early']:.2f}); "
            + "; ".join(f"K {k:g} {r[f'K {k:g}']['whole']:.2f} ({r[f'K {k:g}']['early']:.2f})"
                        for k in WRONG_K)
            + f"; {LONG_S:g} s: right {r['right long']:.2f}, mass x2 {r['mass x2 long']:.2f}; "
            f"steady state {r['steady_ratio']:.3f} of F/K")
    return report("\n".join(lines), {"rows": rows}, args.json)


if __name__ == "__main__":
    raise SystemExit(main())
