"""Instructions per plant step, and MuJoCo's share of them, counted by callgrind.

Instruction counts do not depend on how busy the machine is, so they compare two
versions of the plant where wall-clock medians cannot. Needs valgrind
(``apt-get install valgrind``)::

    uv run python -m benchmarks.plant_instructions [--ticks 300]

It runs itself under ``valgrind --tool=callgrind`` (``benchmarks.callgrind``),
counting only the pushed ticks (collection is toggled on around one
``functools.reduce`` over them, after 100 warm-up ticks that compile the numba
kernels), then reads ``mj_step``'s inclusive count with ``callgrind_annotate``.
"""

from __future__ import annotations

import argparse
import functools
import sys

from benchmarks import callgrind

WARM_UP = 100


def _pushed_ticks(ticks: int, go: str) -> None:
    """The counted work: ``ticks`` plant steps under a smooth 15 N push on x (after the
    warm-up it waits for the file ``go``: ``callgrind.wait_for_go``)."""
    import numpy as np

    from app.plant import Gen3Plant, load_default_plant_parameters

    plant = Gen3Plant(load_default_plant_parameters())
    tau = plant.gravity_torque()
    pushes = [np.array([15.0 * np.sin(k / 100.0), 0, 0, 0, 0, 0]) for k in range(WARM_UP + ticks)]
    for push in pushes[:WARM_UP]:
        plant.step(tau, push)
    callgrind.wait_for_go(go)
    functools.reduce(lambda _, push: plant.step(tau, push), pushes[WARM_UP:], None)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=300, help="counted plant steps (default 300)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--go", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.ticks < 1:
        parser.error(f"--ticks must be >= 1, got {args.ticks}")
    if args.child:
        _pushed_ticks(args.ticks, args.go)
        return 0
    if callgrind.missing_tools():
        print(callgrind.missing_tools(), file=sys.stderr)
        return 2
    annotated = callgrind.annotate("benchmarks.plant_instructions", ["--ticks", str(args.ticks)])
    total = callgrind.program_total(annotated)
    mj_step = callgrind.inclusive(annotated, "mj_step")
    per_tick = total / args.ticks
    print(f"instructions per plant step: {per_tick / 1e3:.0f}k over {args.ticks} ticks")
    if mj_step is not None:
        mj = mj_step / args.ticks
        print(f"mj_step (10 sub-steps), inclusive: {mj / 1e3:.0f}k ({100 * mj / per_tick:.0f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
