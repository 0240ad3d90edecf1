"""``vdc-lab``'s entry point: parse, then run the command (the only place that exits)."""

from __future__ import annotations

import argparse
import logging
import sys

from app.cli_options import parse_command_line
from app.robot_option import check_robot
from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING
from controller.errors import VdcError

from ._parser import build_parser
from ._sweeps import _run_compare, _run_sweep
from ._types import _BENCH_TICKS, _BROWSER_SECONDS


def main(argv: list[str] | None = None) -> int:
    """Run one command; a refused or invalid request (``VdcError``) prints
    its message and exits with status 2."""
    from controller.errors import VdcError

    parser, args = parse_command_line(build_parser, list(sys.argv[1:] if argv is None else argv))
    logging.basicConfig(level=args.log_level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return _run(parser, args)
    except VdcError as exc:
        print(f"vdc-lab {args.command or 'serve'}: {exc}", file=sys.stderr)
        return 2


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    command = args.command or "serve"
    if hasattr(args, "robot"):
        check_robot(command, args.robot, args.name if command == "experiment" else None,
                    sweep=getattr(args, "sweep", None))
    if command == "serve":
        from app.dashboard import serve

        if args.foxglove_public and args.foxglove is None:
            parser.error("--foxglove-public applies with --foxglove only")

        serve(host=args.host, port=args.port, realtime=not args.no_realtime,
              rendering=args.rendering, force_source=args.force_source, token=args.token,
              recordings=args.recordings, foxglove_port=args.foxglove, controller=args.controller,
              foxglove_public=args.foxglove_public, robot=args.robot)
        return 0
    if command == "experiment":
        from app.experiments import run_experiment

        if args.duration is not None and args.name != "contact":
            parser.error("--duration applies to 'experiment contact' only")
        subsets = {k: getattr(args, k).split(",") for k in ("sets", "conditions", "sources")
                   if getattr(args, k) is not None}
        frf_only = (args.periods, args.period, args.from_logs or None, subsets or None)
        if any(v is not None for v in frf_only) and args.name != "frf":
            parser.error("--periods, --period, --sets, --conditions, --sources and --from-logs "
                         "apply to 'experiment frf' only")
        if (subsets or args.period is not None) and args.from_logs:
            parser.error("--sets, --conditions, --sources and --period pick the runs to make; "
                         "--from-logs analyses the logs there are")
        if args.rendering != DEFAULT_RENDERING and args.name not in ("contact", "frf"):
            parser.error("--rendering applies to 'experiment contact' and 'experiment frf' only "
                         "('all' runs both renderings)")
        if args.controller != DEFAULT_CONTROLLER and args.name not in ("drag", "contact", "frf"):
            parser.error("--controller applies to 'experiment drag', 'contact' and 'frf' only")
        from controller.errors import InvalidParameter

        try:
            run_experiment(args.name, out=args.out, seed=args.seed, time_scale=args.time_scale,
                           duration=args.duration, periods=args.periods, from_logs=args.from_logs,
                           rendering=args.rendering, controller=args.controller,
                           robot=args.robot, frf_runs=subsets, frf_period=args.period,
                           observer_recipe=args.observer_recipe)
        except InvalidParameter as exc:
            parser.error(str(exc))
        return 0
    if command == "identify":
        from app.identification import main as identify_main

        extra = (["--seed", str(args.seed), "--robot", args.robot, "--duration", str(args.duration)]
                 + (["--out", args.out] if args.out else []))
        return int(identify_main(extra) or 0)
    windowed = command == "bench" and (args.browser or args.foxglove_bench)
    if command == "bench" and not windowed and (
            args.seconds != _BROWSER_SECONDS or args.cyclictest or args.no_realtime):
        parser.error("--seconds, --cyclictest and --no-realtime apply to 'bench --browser' "
                     "or 'bench --foxglove' only")
    if command == "bench" and windowed and args.ticks != _BENCH_TICKS:
        parser.error("--ticks applies to 'bench' without --browser or --foxglove only")
    if command == "bench" and args.foxglove_bench:
        run_foxglove_bench = _from_source_checkout("benchmarks.foxglove_bench",
                                                   "run_foxglove_bench", "bench --foxglove")
        run_foxglove_bench(seconds=args.seconds, json_path=args.json, realtime=not args.no_realtime)
        return 0
    if command == "bench" and args.browser:
        run_browser_bench = _from_source_checkout("benchmarks.browser_bench", "run_browser_bench",
                                                  "bench --browser")
        run_browser_bench(seconds=args.seconds, json_path=args.json, realtime=not args.no_realtime,
                          machine_noise=args.cyclictest)
        return 0
    if command == "bench":
        from app.bench import run_bench

        run_bench(json_path=args.json, ticks=args.ticks, robot=args.robot)
        return 0
    if command == "soak":
        from app.soak import kf_law_gains, run_soak

        from app.runtime import LoopConfig
        from app.simulation import SimulationConfig

        config = LoopConfig(simulation=SimulationConfig(
            rendering=args.rendering, gains=kf_law_gains(args.kf_law, args.robot),
            robot=args.robot, observer_recipe=args.observer_recipe))
        report = run_soak(minutes=args.minutes, seed=args.seed, json_path=args.json, config=config)
        return 0 if report.ok else 1
    if command in ("replay", "export"):
        return _log_command(args)
    if command == "push":
        from app.push.headless import run_push_command

        return run_push_command(args)
    if command == "sweep":
        try:
            return _run_sweep(args)
        except VdcError as exc:
            parser.error(str(exc))
    if command == "compare":
        try:
            return _run_compare(args)
        except VdcError as exc:
            parser.error(str(exc))
    if command == "study":
        run_kind = _from_source_checkout("studies", "run_kind", f"study {args.kind}")
        only = None if args.only is None else tuple(s.strip() for s in args.only.split(","))
        try:
            run_kind(args.kind, args.out, only, seed=args.seed)
        except VdcError as exc:
            parser.error(str(exc))
        return 0
    if command == "info":
        from app.plant import describe_plant

        print(describe_plant(robot=args.robot))
        return 0
    parser.error(f"unknown command {command!r}")
    return 2


def _from_source_checkout(module: str, name: str, command: str):
    """``module.name`` from the folders beside ``app/`` in a source checkout
    (``benchmarks/``, ``studies/``: not in the wheel); an installed wheel gets
    a ``RefusedCommand`` saying how to run ``command`` instead."""
    import importlib

    from controller.errors import RefusedCommand

    try:
        return getattr(importlib.import_module(module), name)
    except ModuleNotFoundError as exc:
        if exc.name != module.split(".")[0]:
            raise
        folder = module.split(".")[0]
        raise RefusedCommand(f"{command} needs {folder}/, which the installed package does not "
                             "hold: run it from a source checkout of vdc-lab with its dev "
                             f"dependencies (uv sync), as: uv run vdc-lab {command}") from None


def _log_command(args) -> int:
    """``replay`` and ``export``: a bad log or output is an error message, not a traceback."""
    from controller.errors import VdcError

    try:
        if args.command == "replay":
            from app.dashboard.replay import replay

            return replay(args.log, host=args.host, port=args.port, token=args.token,
                          recordings=args.recordings)
        from app.export_mcap import export

        export(args.log, args.mcap, every=args.every, overwrite=args.force)
        return 0
    except VdcError as exc:
        print(f"vdc-lab {args.command}: error: {exc}", file=sys.stderr)
        return 2
