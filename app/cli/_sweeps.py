"""``vdc-lab sweep`` and ``vdc-lab compare``: the many-run commands on Ray, their
options and how each runs."""

from __future__ import annotations

import argparse

from app.robot_option import add_robot_arg
from app.choices import DEFAULT_FORCE_SOURCE, DEFAULT_RENDERING, ENVELOPE_FORCE_SOURCES, RENDERING_NAMES

from ._types import _float_list, _int_list, _positive_float


def _add_sweep_args(sweep: argparse.ArgumentParser) -> None:
    kinds = sweep.add_subparsers(dest="sweep", required=True)
    env = kinds.add_parser("envelope", help="map which admittances stay stable (z axis; "
                           "free space and 1-50 kN/m surfaces); writes assets/envelope.json "
                           "(assets/envelope_NAME.json with --robot NAME)")
    env.add_argument("--out", required=True, help="output folder (resumes what is there)")
    env.add_argument("--no-assets", action="store_true",
                     help="do not replace assets/envelope.json (or envelope_<rendering>.json)")
    env.add_argument("--rendering", choices=RENDERING_NAMES, default=DEFAULT_RENDERING,
                     help="sweep this rendering (app/rendering.py); 'compensated' writes "
                     "assets/envelope_compensated.json")
    env.add_argument("--force-source", choices=ENVELOPE_FORCE_SOURCES, default=DEFAULT_FORCE_SOURCE,
                     help="what feeds the admittance (default: the observer); 'sensor' writes "
                     "assets/envelope[_<rendering>]_sensor.json, which a loop built sensor-fed "
                     "with a rendering that keeps its source uses")
    for flag, what in (("--D-d", "D_d [N s/m]"), ("--Lambda-b", "M_d/D_d [s]"),
                       ("--Lambda-a", "K_d/D_d [1/s]"), ("--stiffness", "environments [N/m], 0 = free")):
        env.add_argument(flag, type=_float_list, default=None,
                         help=f"grid of {what}, comma-separated (default: app/sweep/grid.py's); "
                         "a coarser grid is recorded in the map")
    env.add_argument("--seeds", type=_int_list, default=None,
                     help="model-error seeds, comma-separated (default: 0,1)")
    env.add_argument("--no-ray", action="store_true",
                     help="run in a local pool of --workers instead of Ray (also the fallback "
                     "where a local Ray does not start)")
    mc = kinds.add_parser("montecarlo", help="an experiment over N model-error seeds")
    mc.add_argument("experiment", choices=["estimation", "drag", "contact"])
    mc.add_argument("--seeds", type=int, required=True, help="number of seeds (>= 2)")
    mc.add_argument("--out", default=None, help="output folder (default static/report/montecarlo/"
                    "EXPERIMENT)")
    mc.add_argument("--time-scale", type=_positive_float, default=1.0)
    mc.add_argument("--rendering", choices=RENDERING_NAMES, default=DEFAULT_RENDERING,
                    help="contact only: the rendering every robot runs (app/rendering.py); "
                    "the default folder gets a _<rendering> suffix for 'compensated'")
    tp = kinds.add_parser("throughput", help="simulated s per wall s with 1 and 2 Ray workers")
    tp.add_argument("--runs", type=int, default=4, help="runs per worker (default 4)")
    tp.add_argument("--json", default=None, help="also write the figures to this JSON file")
    for p in (env, mc, tp):
        add_robot_arg(p)
    for p in (env, mc):
        p.add_argument("--address", default=None, help="join this Ray cluster (default: a local "
                       "Ray with one worker per core)")
        p.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")


def _add_compare_args(p: argparse.ArgumentParser) -> None:
    from app.choices import COMPARE_GRIDS, CONTROLLER_NAMES, DEFAULT_COMPARE_GRID

    p.add_argument("--out", required=True, help="output folder (resumes what is there)")
    add_robot_arg(p)
    p.add_argument("--controllers", default=",".join(CONTROLLER_NAMES),
                   help="comma-separated control laws (default: all; those not built on this "
                   "code are left out and listed)")
    p.add_argument("--grid", choices=COMPARE_GRIDS, default=DEFAULT_COMPARE_GRID,
                   help="size: tiny (seconds, for tests), docs (the docs page), full")
    p.add_argument("--address", default=None, help="join this Ray cluster (default: a local "
                   "Ray with one worker per core)")
    p.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
    p.add_argument("--no-ray", action="store_true",
                   help="run in a local process pool of --workers instead of Ray (where a local "
                   "Ray cannot start: it is tried first and this is the fallback anyway)")
    p.add_argument("--report-only", action="store_true",
                   help="write the table and figures from the runs already in --out; run nothing")


def _run_compare(args) -> int:
    from app.compare import run_compare

    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    doc = run_compare(args.out, controllers, args.grid, address=args.address, workers=args.workers,
                      report_only=args.report_only, ray=not args.no_ray, robot=args.robot,
                      command=f"vdc-lab compare --out {args.out} --grid {args.grid} "
                      f"--controllers {','.join(controllers)}"
                      + ("" if args.robot == "gen3" else f" --robot {args.robot}"))
    print(f"{doc['runs']['done']} of {doc['runs']['total']} runs; {doc['new_runs']} new; "
          f"written to {args.out}/comparison.md")
    return 0


def _run_sweep(args) -> int:
    if args.sweep == "envelope":
        from app.paths import asset_path
        from app.sweep import run_envelope_sweep

        from app.envelope_assets import envelope_asset_name

        from app.sweep.grid import envelope_grid

        name = envelope_asset_name(args.rendering, args.force_source, args.robot)
        from controller.robot import DEFAULT_ROBOT

        flag = "" if args.robot == DEFAULT_ROBOT else f" --robot {args.robot}"
        flag += "" if args.rendering == DEFAULT_RENDERING else f" --rendering {args.rendering}"
        flag += "" if args.force_source == DEFAULT_FORCE_SOURCE else f" --force-source {args.force_source}"
        values = {"D_d": args.D_d, "Lambda_b": args.Lambda_b, "Lambda_a": args.Lambda_a,
                  "stiffness": args.stiffness, "seeds": args.seeds}
        flag += "".join(f" --{k.replace('_', '-')} {','.join(f'{x:g}' for x in v)}"
                        for k, v in values.items() if v is not None)
        run_envelope_sweep(args.out, envelope_grid(**values), ray=not args.no_ray,
                           address=args.address, workers=args.workers,
                           assets_path=None if args.no_assets else str(asset_path(name)),
                           command=f"vdc-lab sweep envelope --out {args.out}{flag}",
                           rendering=args.rendering, force_source=args.force_source,
                           robot=args.robot)
    elif args.sweep == "montecarlo":
        from app.sweep import run_montecarlo

        suffix = "" if args.rendering == DEFAULT_RENDERING else f"_{args.rendering}"
        out = args.out or f"static/report/montecarlo/{args.experiment}{suffix}"
        run_montecarlo(args.experiment, args.seeds, out, address=args.address,
                       workers=args.workers, time_scale=args.time_scale, rendering=args.rendering)
    else:
        from app.sweep import measure_throughput

        measure_throughput(runs_per_worker=args.runs, json_path=args.json)
    return 0
