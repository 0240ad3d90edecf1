"""Instructions per Measurement: made anew (``sensors.measurement_from_buffer``) against
refilled by the plant's pool (``app.plant.snapshots``), counted by callgrind.

The plant's tick differs between the two only there (the readings are bit-identical,
``benchmarks.tick_readings``), and the child imports no compiled kernel, so the count
takes a minute where ``benchmarks.tick_instructions`` takes tens on a loaded machine::

    uv run python -m benchmarks.snapshot_instructions [--calls 2000] [--json PATH]

Each way runs ``--calls`` times in one ``functools.reduce`` whose accumulator keeps the
previous Measurement, as ``Simulation.meas`` does between two ticks.
"""

from __future__ import annotations

import argparse
import sys

from benchmarks import callgrind, output

WAYS = ("made anew", "refilled by the pool")


def _counted(calls: int, go: str) -> None:
    import functools

    import numpy as np

    from app.plant.sensors import BUFFER_SIZE, measurement_from_buffer, vector_fields
    from app.plant.snapshots import MeasurementPool

    buf = np.random.default_rng(0).standard_normal(BUFFER_SIZE)
    fields = vector_fields(7)
    pool = MeasurementPool(fields)
    ways = (lambda _, k: measurement_from_buffer(k * 1e-3, buf, False, fields),
            lambda _, k: pool.snapshot(k * 1e-3, buf, False))
    for k, way in enumerate(ways):
        functools.reduce(way, range(50), None)  # warm-up (and the pool's first three)
        callgrind.wait_for_go(f"{go}.{k}")
        functools.reduce(way, range(calls), None)
        callgrind.wait_for_go(f"{go}.{k}.dumped", say="done")


def count(calls: int) -> dict:
    listings = callgrind.annotate_each("benchmarks.snapshot_instructions",
                                       ["--calls", str(calls)], len(WAYS))
    return {"calls": calls, "instructions_per_call": {
        way: callgrind.inclusive(listing, "functools_reduce") / calls
        for way, listing in zip(WAYS, listings)}}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000, help="counted calls (default 2000)")
    parser.add_argument("--json", metavar="PATH", help="also write the counts as JSON")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--go", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.calls < 1:
        parser.error(f"--calls must be >= 1, got {args.calls}")
    if args.child:
        _counted(args.calls, args.go)
        return 0
    if callgrind.missing_tools():
        print(callgrind.missing_tools(), file=sys.stderr)
        return 2
    result = count(args.calls)
    return output.report("\n".join(f"{way:<22}{value:8.0f} instructions per Measurement"
                                    for way, value in result["instructions_per_call"].items()),
                         result, args.json)


if __name__ == "__main__":
    sys.exit(main())
