"""MuJoCo's solver and integrator settings on the default plant: what each costs, what it moves.

A benchmark, not a test. Each candidate changes the plant's ``model.opt`` after
construction; the closed loop of ``vdc-lab bench`` (``app.bench.human_push``,
the default :class:`~app.simulation.Simulation`) then runs twice per candidate:

* **readings**: ``--ticks`` ticks from reset, recording every tick's
  measurement buffer, compared with the shipped settings' run field by field
  (largest absolute difference, and whether it stays within 1e-12 relative plus
  1e-11 of the field's scale, the tolerance of the plant's readings tests);
* **cost**: ``app.bench.bench_tick`` on a fresh simulation, in interleaved
  rounds so that the machine's load hits every candidate alike (median of the
  round medians) of the whole tick and the plant step; and the solver's mean
  iteration count per physics step.

::

    uv run python -m benchmarks.solver_options [--ticks 3000] [--rounds 2] [--json PATH]
"""

from __future__ import annotations

import argparse
import os
import sys

import mujoco
import numpy as np

from benchmarks import output

#: Readings compared (``Measurement`` fields).
FIELDS = ("q", "dq", "phi", "tau_t", "ft_wrench", "tool_position")


def _option(**changes):
    def apply(model: mujoco.MjModel) -> None:
        for name, value in changes.items():
            if name == "disable":
                model.opt.disableflags |= value
            else:
                setattr(model.opt, name, value)
    return apply


_D = mujoco.mjtDisableBit
#: Candidate name -> change of ``model.opt`` (``shipped`` is the plant as built).
CANDIDATES = {
    "shipped": _option(),
    "implicitfast": _option(integrator=mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
    "unused features off": _option(disable=_D.mjDSBL_CLAMPCTRL | _D.mjDSBL_SENSOR
                                   | _D.mjDSBL_EQUALITY | _D.mjDSBL_MIDPHASE
                                   | _D.mjDSBL_FILTERPARENT),
    "sparse Jacobian": _option(jacobian=mujoco.mjtJacobian.mjJAC_SPARSE),
    "tolerance 1e-6": _option(tolerance=1e-6),
    "ls_iterations 5": _option(ls_iterations=5),
    "no warm start": _option(disable=_D.mjDSBL_WARMSTART),
    "CG solver": _option(solver=mujoco.mjtSolver.mjSOL_CG),
    "PGS solver": _option(solver=mujoco.mjtSolver.mjSOL_PGS),
}


def _simulation(change):
    from app.simulation import Simulation, SimulationConfig

    sim = Simulation(SimulationConfig())
    change(sim.plant.model)
    sim.reset()
    return sim


def readings(change, ticks: int) -> tuple[dict, float]:
    """Every tick's readings, field -> (ticks, n), and the mean solver iterations per step."""
    from app.bench import human_push

    sim = _simulation(change)
    out = {name: [] for name in FIELDS}
    iterations = 0
    for k in range(ticks):
        meas = sim.step(human_push(k))
        for name in FIELDS:
            out[name].append(np.ravel(getattr(meas, name)))
        iterations += int(sim.plant.data.solver_niter[0])
    return {name: np.array(rows) for name, rows in out.items()}, iterations / ticks


def deviation(run: dict, reference: dict) -> dict:
    """Largest |difference| per field and whether all fields agree to rounding error."""
    out, agree = {}, True
    for name in FIELDS:
        a, b = reference[name], run[name]
        scale = np.maximum(1.0, np.abs(a).max(axis=0))
        agree &= bool(np.all(np.abs(a - b) <= 1e-12 * np.abs(a) + 1e-11 * scale))
        out[name] = float(np.abs(a - b).max())
    return {"max_abs": out, "within_rounding": agree}


def cost(change, ticks: int) -> dict:
    from app.bench import bench_tick

    sim = _simulation(change)
    tick = bench_tick(ticks, sim)
    return {"whole_tick_us": tick["whole_tick"]["median_us"],
            "plant_step_us": tick["plant_step"]["median_us"]}


def measure(ticks: int, rounds: int) -> dict:
    reference, _ = readings(CANDIDATES["shipped"], ticks)
    result = {}
    for name, change in CANDIDATES.items():
        run, iterations = readings(change, ticks)
        result[name] = {"solver_iterations": iterations, **deviation(run, reference), "rounds": []}
    for _ in range(rounds):
        for name, change in CANDIDATES.items():
            result[name]["rounds"].append(cost(change, ticks))
    for entry in result.values():
        for key in ("whole_tick_us", "plant_step_us"):
            entry[key] = float(np.median([r[key] for r in entry["rounds"]]))
    return {"ticks": ticks, "rounds": rounds, "load_average": list(os.getloadavg()),
            "candidates": result}


def format_report(result: dict) -> str:
    lines = [f"{'candidate':<22}{'whole [us]':>11}{'plant [us]':>11}{'iter':>6}"
             f"  {'same readings':<14}largest change (q [rad], tau_t [N m], ft [N])"]
    for name, e in result["candidates"].items():
        d = e["max_abs"]
        lines.append(f"{name:<22}{e['whole_tick_us']:>11.1f}{e['plant_step_us']:>11.1f}"
                     f"{e['solver_iterations']:>6.2f}  "
                     f"{'yes' if e['within_rounding'] else 'NO':<14}"
                     f"{d['q']:.1e}, {d['tau_t']:.1e}, {d['ft_wrench']:.1e}")
    lines.append(f"{result['ticks']} ticks per run, {result['rounds']} interleaved cost rounds; "
                 f"load average {result['load_average'][0]:.2f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000, help="ticks per run (default 3000)")
    parser.add_argument("--rounds", type=int, default=2, help="interleaved cost rounds (default 2)")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    if args.ticks < 1 or args.rounds < 1:
        parser.error("--ticks and --rounds must be >= 1")
    result = measure(args.ticks, args.rounds)
    return output.report(format_report(result), result, args.json)


if __name__ == "__main__":
    sys.exit(main())
