"""The ``vdc-lab`` command.

    vdc-lab                       start the dashboard (same as ``vdc-lab serve``)
    vdc-lab serve [--host H] [--port P] [--token T] [--recordings DIR] [--foxglove [PORT]]
    vdc-lab experiment {estimation,drag,contact,frf,estimation6,all,report} --out DIR [--seed N]
                       [--duration S (contact)] [--periods N (frf)]
    vdc-lab identify [--out FILE] [--seed N]
    vdc-lab bench [--json FILE]
    vdc-lab bench --browser [--seconds S] [--json FILE]   (source checkout: benchmarks/)
    vdc-lab bench --foxglove [--seconds S] [--json FILE]  (source checkout: benchmarks/)
    vdc-lab soak --minutes N
    vdc-lab replay LOG [--host H] [--port P] [--token T] [--recordings DIR]
                                  watch a log.npz or a recording in the browser
    vdc-lab export LOG --mcap OUT [--every N]     convert a log to MCAP (Foxglove)
    vdc-lab push --axis fz --shape step --amplitude 10 --duration 2 [--mdk M,D,K] [--csv F] [--png F]
    vdc-lab sweep envelope --out DIR | montecarlo EXPERIMENT --seeds N | throughput
    vdc-lab study KIND --out DIR [--only A,B] [--seed N]  (source checkout: studies/)
    vdc-lab compare --out DIR [--controllers A,B] [--grid tiny|docs|full] [--address ADDR]
    vdc-lab info                  print the simulated robot's parameters

``--robot NAME`` (gen3, fr3, ur5) picks the arm: ``serve``, ``soak``, ``info``,
``compare``, ``sweep envelope`` and ``experiment drag/contact/frf`` run any arm; the other commands that take it
refuse all but the Gen3 (``app.robot_option``).
Serving options given before the command are the command's own, or refused
when it has none of that name (``app.cli_options``).
"""

from __future__ import annotations

import argparse
import logging
import sys

from app.cli_options import CommandParser, parse_command_line
from app.robot_option import add_robot_arg, check_robot
from app.choices import (CONTROLLER_NAMES, DASHBOARD_CONTROLLER,
                         DEFAULT_CONTROLLER, DEFAULT_FORCE_SOURCE, DEFAULT_KF_LAW,
                         DEFAULT_RENDERING, ENVELOPE_FORCE_SOURCES, FORCE_SOURCES, KF_LAWS,
                         RENDERING_NAMES)
from controller.errors import VdcError


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def _float_list(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not comma-separated numbers: {text!r}") from None


def _int_list(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not comma-separated integers: {text!r}") from None


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer port: {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"port must be in 0..65535, got {value}")
    return value


def _integer_at_least(what: str, low: int, why: str = ""):
    """An argparse type: an integer >= ``low``, refused with a message naming ``what``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{what} must be >= {low}{why}, got {value}")
        return value

    return parse


_seed = _integer_at_least("seed", 0)
_BENCH_TICKS = 3000  # bench: ticks per measurement
_BROWSER_SECONDS = 20.0  # bench --browser: seconds per window
_periods = _integer_at_least("periods", 3, " (the first period is dropped)")


def build_parser() -> CommandParser:
    parser = CommandParser(
        prog="vdc-lab",
        description="VDC-based admittance control of a flexible-joint Kinova Gen3 "
        "(MuJoCo plant, VDC controller, momentum observer, browser dashboard).",
    )
    parser.add_argument("--log-level", default="INFO",
                        choices=["DEBUG", "INFO", "WARNING", "ERROR"], help="logging level")
    sub = parser.add_subparsers(dest="command")

    serve = sub.add_parser("serve", help="start the browser dashboard (the default)")
    _add_serve_args(serve)

    exp = sub.add_parser("experiment", help="reproduce the paper's tables and figures")
    exp.add_argument("name", choices=["estimation", "drag", "contact", "frf", "estimation6",
                                      "all", "report"],
                     help="an experiment, all of them (then report.md), or 'report': rebuild "
                     "report.md from the summaries already in --out")
    exp.add_argument("--out", required=True, help="output folder")
    exp.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    exp.add_argument("--time-scale", type=_positive_float, default=1.0,
                     help="shorten (<1) or stretch the scripted protocols (default 1)")
    exp.add_argument("--duration", type=_positive_float, default=None,
                     help="contact only: seconds of the section 5.3 run (default 20: 4 contacts; "
                     "60 gives 12)")
    exp.add_argument("--periods", type=_periods, default=None,
                     help="frf only: multisine periods per run, the first dropped (default 3)")
    exp.add_argument("--rendering", choices=RENDERING_NAMES, default=DEFAULT_RENDERING,
                     help="contact and frf: the paper's rendering (eqs. 19, 28; default) or the "
                     "compensated one (app/rendering.py)")
    exp.add_argument("--controller", choices=CONTROLLER_NAMES, default=DEFAULT_CONTROLLER,
                     help="drag, contact and frf: the control law (app/controllers.py, "
                     "docs/controllers.md; default: the paper's VDC)")
    exp.add_argument("--sets", default=None,
                     help="frf only: the admittance sets to run, comma-separated (default all: "
                     "table1, section53, stiff, light)")
    exp.add_argument("--conditions", default=None,
                     help="frf only: the conditions to run, comma-separated (default all: free, "
                     "contact, held)")
    exp.add_argument("--sources", default=None,
                     help="frf only: the force sources to run, comma-separated (default all: "
                     "observer, sensor, truth)")
    exp.add_argument("--from-logs", action="store_true",
                     help="frf only: analyse the run logs already in DIR/runs, simulate nothing")
    add_robot_arg(exp)

    ident = sub.add_parser("identify", help="identify the observer's friction and inertial model")
    ident.add_argument("--out", default=None, help="JSON file (default assets/observer_model.json; "
                       "another arm: assets/observer_models/NAME.json)")
    ident.add_argument("--seed", type=_seed, default=0)
    ident.add_argument("--duration", type=_positive_float, default=60.0,
                       help="excitation length [s] (default 60, at least 10)")
    add_robot_arg(ident)

    bench = sub.add_parser("bench", help="benchmark the 1 kHz tick (prints medians and p99s)")
    bench.add_argument("--json", default=None, help="also write the figures to this JSON file")
    bench.add_argument("--ticks", type=int, default=_BENCH_TICKS, help="ticks per measurement")
    bench.add_argument("--browser", action="store_true",
                       help="instead: the live loop without and with a real browser "
                       "(headless chromium) dragging a slider")
    bench.add_argument("--foxglove", dest="foxglove_bench", action="store_true",
                       help="instead: the live loop streaming to Foxglove without and with a "
                       "subscribed websocket client")
    bench.add_argument("--seconds", type=_positive_float, default=_BROWSER_SECONDS,
                       help="with --browser or --foxglove: seconds per window (default 20)")
    _add_realtime_arg(bench, "with --browser or --foxglove: ")
    bench.add_argument("--cyclictest", action="store_true",
                       help="with --browser: also run cyclictest (apt-get install rt-tests) beside "
                       "the loop, to show what the machine itself delays a real-time thread")
    add_robot_arg(bench)

    soak = sub.add_parser("soak", help="run the control loop headless under random use")
    soak.add_argument("--minutes", type=_positive_float, required=True,
                      help="simulated minutes to run")
    soak.add_argument("--seed", type=_seed, default=0)
    soak.add_argument("--json", default=None, help="also write the report to this JSON file")
    soak.add_argument("--rendering", choices=RENDERING_NAMES, default=DEFAULT_RENDERING,
                      help="how the admittance is rendered (app/rendering.py; default: the paper's)")
    soak.add_argument("--kf-law", choices=KF_LAWS, default=DEFAULT_KF_LAW,
                      help="the stiffness adaptation (app.soak.KF_LAWS; eq40: the one before "
                      "the dead zone, for comparison)")
    add_robot_arg(soak)

    _add_sweep_args(sub.add_parser("sweep", help="many closed-loop runs on Ray: the stability "
                                   "envelope, Monte Carlo spread, throughput"))

    _add_compare_args(sub.add_parser("compare", help="every protocol on every controller, on "
                                     "Ray: one table, Bode overlays, the envelopes side by side"))

    add_robot_arg(sub.add_parser("info", help="print the simulated robot's parameters"))

    study = sub.add_parser("study", help="measurements behind the docs' explanations (from a "
                           "source checkout: studies/ is not in the installed package)")
    kinds = _study_kinds()
    study.add_argument("kind", choices=kinds or None, metavar="KIND" if not kinds else None,
                       help="; ".join(f"{name}: {kind.summary}" for name, kind in kinds.items())
                       or "a study kind (studies/ is not installed here)")
    study.add_argument("--out", required=True,
                       help="output folder (saturation: the report folder to read)")
    study.add_argument("--only", default=None,
                       help="comma-separated studies of the kind (default all; an unknown name "
                       "is refused with the list; the folder's other studies are kept)")
    study.add_argument("--seed", type=_seed, default=None,
                       help="default 0, or the kind's own default (see the kinds above)")

    rep = sub.add_parser("replay", help="replay an experiment's log.npz or a dashboard "
                         "recording in the browser (no control loop runs)")
    rep.add_argument("log", help="the .npz log")
    rep.add_argument("--host", default="127.0.0.1",
                     help="interface to bind (default 127.0.0.1: this machine only)")
    rep.add_argument("--port", type=_port, default=8080, help="port (default 8080)")
    _add_access_args(rep)

    export = sub.add_parser("export", help="convert a log.npz or a recording to MCAP "
                            "with Foxglove schemas")
    export.add_argument("log", help="the .npz log")
    export.add_argument("--mcap", required=True, help="the .mcap file to write")
    export.add_argument("--every", type=int, default=1,
                        help="export every N-th tick (default 1: all)")
    export.add_argument("--force", action="store_true", help="overwrite the output file")
    from app.push.headless import add_push_parser

    add_push_parser(sub)
    _add_serve_args(parser)
    return parser


def _study_kinds() -> dict:
    """``studies.KINDS`` in a source checkout; empty where only the wheel is installed."""
    try:
        from studies import KINDS
    except ModuleNotFoundError as exc:
        if exc.name != "studies":
            raise
        return {}
    return KINDS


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


def _add_serve_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=_port, default=8080, help="port (default 8080)")
    p.add_argument("--rendering", choices=RENDERING_NAMES, default=None,
                   help="how the admittance is rendered: the compensated one (app/rendering.py; "
                   "the dashboard's default on the Gen3, closest to the sliders, "
                   "docs/dashboard.md) or the paper's (eqs. 19, 28; the default on other arms, "
                   "docs/robots.md)")
    p.add_argument("--force-source", choices=FORCE_SOURCES, default=DEFAULT_FORCE_SOURCE,
                   help="what feeds the admittance at start (default: the observer); the "
                   "compensated rendering keeps the F/T sensor for the loop's life, so start "
                   "with 'sensor' to use it")
    p.add_argument("--controller", choices=CONTROLLER_NAMES, default=DASHBOARD_CONTROLLER,
                   help="the control law at start (app/controllers.py, docs/controllers.md; "
                   "default: the paper's VDC; the Controller menu switches it live)")
    p.add_argument("--foxglove", nargs="?", type=_port, const=8765, default=None, metavar="PORT",
                   help="also stream the loop live to Foxglove (foxglove-sdk's WebSocket server "
                   "on --host, PORT default 8765, 0 = any free port; docs/dashboard.md); "
                   "loopback only unless --foxglove-public")
    p.add_argument("--foxglove-public", action="store_true",
                   help="allow --foxglove on a --host other than loopback: foxglove-sdk's server "
                   "has no token, so anyone on the network can then watch the loop")
    _add_access_args(p)
    _add_realtime_arg(p)
    add_robot_arg(p)


def _add_access_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--token", default=None,
                   help="the token a browser needs (default: a random one, printed in the URL, "
                   "when --host is not loopback; none on loopback)")
    p.add_argument("--recordings", default=None, metavar="DIR",
                   help="beyond loopback, the replay box opens only files under DIR "
                   "(default ./recordings)")


def _add_realtime_arg(p: argparse.ArgumentParser, prefix: str = "") -> None:
    p.add_argument("--no-realtime", action="store_true",
                   help=prefix + "run the 1 kHz thread at normal priority (by default it asks "
                   "for SCHED_FIFO and a 0 us CPU latency, when permitted)")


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
        if (args.periods is not None or args.from_logs or subsets) and args.name != "frf":
            parser.error("--periods, --sets, --conditions, --sources and --from-logs apply to "
                         "'experiment frf' only")
        if subsets and args.from_logs:
            parser.error("--sets, --conditions and --sources pick the runs to make; --from-logs "
                         "analyses the logs there are")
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
                           robot=args.robot, frf_runs=subsets)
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
            robot=args.robot))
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


if __name__ == "__main__":
    sys.exit(main())
