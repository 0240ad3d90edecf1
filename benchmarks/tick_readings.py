"""Every reading of the bench's closed loop, saved or compared with a saved run.

Runs ``Simulation.step`` on the default plant under the bench's push
(``app.bench.human_push``) and records, per tick, every field of the
measurement, the commanded torque and the observer's wrench. Run it on two
versions of the code to show that a change of the tick's implementation
moves no reading::

    uv run python -m benchmarks.tick_readings --ticks 3000 --save before.npz   # old code
    uv run python -m benchmarks.tick_readings --ticks 3000 --against before.npz  # new code

``--against`` prints, per field, the largest difference and its ratio to the
plant tests' tolerance (1e-12 relative plus 1e-11 of the field's scale, its
largest |value|, at least 1); exit status 1 if any ratio exceeds 1.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np


def record(ticks: int, sim=None) -> dict[str, np.ndarray]:
    """The readings of ``ticks`` pushed ticks, field -> (ticks, size).

    ``sim``: a fresh (reset) simulation to run; None: the default ``Simulation``.
    """
    from app.bench import human_push
    from app.simulation import Simulation, SimulationConfig

    sim = sim if sim is not None else Simulation(SimulationConfig())
    rows: dict[str, list[np.ndarray]] = {}
    for k in range(ticks):
        meas = sim.step(human_push(k))
        fields = {f.name: getattr(meas, f.name) for f in dataclasses.fields(meas)}
        fields.update(tau_command=sim.tau, f_est=sim.f_est)
        for name, value in fields.items():
            # Copies: a kept view would hold the Measurement (the plant then makes a new
            # one each tick instead of refilling the free one, as it does in the bench).
            rows.setdefault(name, []).append(np.array(value, dtype=float).ravel())
    return {name: np.array(v) for name, v in rows.items()}


def compare(now: dict[str, np.ndarray], before: dict[str, np.ndarray]) -> dict[str, tuple]:
    """Field -> (largest |difference|, its ratio to the tolerance)."""
    out = {}
    for name, old in before.items():
        new = now[name]
        if new.shape != old.shape:
            out[name] = (np.inf, np.inf)
            continue
        scale = max(1.0, float(np.abs(old).max()))
        diff = np.abs(new - old)
        out[name] = (float(diff.max()),
                     float((diff / (1e-12 * np.abs(old) + 1e-11 * scale)).max()))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000, help="ticks (default 3000)")
    parser.add_argument("--save", metavar="NPZ", help="save the readings there")
    parser.add_argument("--against", metavar="NPZ", help="compare with readings saved there")
    args = parser.parse_args(argv)
    if args.ticks < 1:
        parser.error(f"--ticks must be >= 1, got {args.ticks}")
    if not (args.save or args.against):
        parser.error("give --save NPZ, --against NPZ or both")
    now = record(args.ticks)
    if args.save:
        np.savez(args.save, **now)
    if not args.against:
        return 0
    with np.load(args.against) as saved:
        result = compare(now, {k: saved[k] for k in saved.files})
    for name, (diff, ratio) in result.items():
        print(f"{name:<16} largest difference {diff:.3e}  / tolerance {ratio:.3g}")
    worst = max(ratio for _, ratio in result.values())
    print(f"worst ratio to the tolerance: {worst:.3g} ({'within' if worst <= 1 else 'BEYOND'})")
    return 0 if worst <= 1 else 1


if __name__ == "__main__":
    sys.exit(main())
