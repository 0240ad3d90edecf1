"""Instructions per closed-loop tick, by stage (plant, observer, controller), counted by callgrind.

The sibling of ``benchmarks.plant_instructions`` for the whole tick of
``Simulation.step`` on the default plant, pushed as ``vdc-lab bench`` pushes
it (``app.bench.human_push``). Instruction counts do not depend on how busy
the machine is, so two versions of the code compare where wall-clock medians
cannot. Needs valgrind (``apt-get install valgrind``)::

    uv run python -m benchmarks.tick_instructions [--ticks 200] [--json PATH]

One run under ``valgrind --tool=callgrind`` (``benchmarks.callgrind``) counts
all stages: instrumentation is switched on once the warm-up ticks have loaded
the numba kernels, and collection is toggled on around one
``functools.reduce`` over the counted ticks. Each stage is called through
its own C-level caller, so ``callgrind_annotate``'s inclusive count of that
caller is the stage's cost: ``itertools.starmap`` for ``plant.step``,
``map`` for ``observer.update`` + ``observer.wrench`` and
``functools.partial`` for ``controller.update`` (none of them is used on the
tick's path otherwise; the stages' sum stays below the whole tick). The
callers add a few hundred instructions each.
"""

from __future__ import annotations

import argparse
import sys

from benchmarks import callgrind, output

WARM_UP = 200
#: Stage -> the C function whose inclusive count is that stage's cost.
CALLERS = {"plant_step": "starmap_next", "observer": "map_next",
           "vdc_admittance": "partial_vectorcall", "mj_step": "mj_step"}


def _counted_ticks(ticks: int, go: str) -> None:
    """The counted work: ``ticks`` of ``Simulation.step``, each stage behind its caller.

    After the warm-up it prints ``warm`` and waits for the file ``go`` (the
    parent switches instrumentation on in between).
    """
    import functools
    import itertools

    from app.bench import human_push
    from app.simulation import Simulation, SimulationConfig

    sim = Simulation(SimulationConfig())
    plant_step, update, wrench = sim.plant.step, sim.observer.update, sim.observer.wrench
    controller_update = sim.controller.update
    # Instance attributes shadow the methods for this simulation only (as app.bench does).
    sim.plant.step = lambda *a: next(itertools.starmap(plant_step, (a,)))
    sim.observer.update = lambda *a: next(map(update, *[(x,) for x in a]))
    sim.observer.wrench = lambda *a: next(map(wrench, *[(x,) for x in a]))
    sim.controller.update = lambda *a, **k: functools.partial(controller_update, *a, **k)()
    pushes = [human_push(k) for k in range(WARM_UP + ticks)]
    for push in pushes[:WARM_UP]:
        sim.step(push)
    callgrind.wait_for_go(go)
    functools.reduce(lambda _, push: sim.step(push), pushes[WARM_UP:], None)


def count(ticks: int, keep: str | None = None) -> dict:
    """Run the counted ticks under callgrind; instructions per tick by stage.

    ``keep``: also copy callgrind's profile there (for ``callgrind_annotate``).
    """
    annotated = callgrind.annotate("benchmarks.tick_instructions", ["--ticks", str(ticks)], keep)
    per_tick = {"whole_tick": callgrind.program_total(annotated) / ticks}
    for stage, symbol in CALLERS.items():
        value = callgrind.inclusive(annotated, symbol)
        per_tick[stage] = None if value is None else value / ticks
    stages = [per_tick[s] or 0.0 for s in ("plant_step", "observer", "vdc_admittance")]
    per_tick["rest"] = per_tick["whole_tick"] - sum(stages)
    return {"ticks": ticks, "instructions_per_tick": per_tick}


def format_report(result: dict) -> str:
    labels = {"plant_step": "plant step", "mj_step": "  of it mj_step", "observer": "observer",
              "vdc_admittance": "VDC + admittance", "rest": "rest (Simulation.step)",
              "whole_tick": "whole tick"}
    lines = [f"instructions per tick over {result['ticks']} ticks:"]
    for key, label in labels.items():
        value = result["instructions_per_tick"][key]
        lines.append(f"  {label:<24}{'n/a' if value is None else f'{value / 1e3:8.0f}k'}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=200, help="counted ticks (default 200)")
    parser.add_argument("--json", metavar="PATH", help="also write the counts as JSON")
    parser.add_argument("--keep", metavar="PATH", help="also keep callgrind's profile there")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--go", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.ticks < 1:
        parser.error(f"--ticks must be >= 1, got {args.ticks}")
    if args.child:
        _counted_ticks(args.ticks, args.go)
        return 0
    if callgrind.missing_tools():
        print(callgrind.missing_tools(), file=sys.stderr)
        return 2
    result = count(args.ticks, args.keep)
    return output.report(format_report(result), result, args.json)


if __name__ == "__main__":
    sys.exit(main())
