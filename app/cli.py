"""The ``vdc-lab`` command.

    vdc-lab                       start the dashboard (same as ``vdc-lab serve``)
    vdc-lab serve [--host H] [--port P]
    vdc-lab experiment {estimation,drag,contact,estimation6,all} --out DIR [--seed N]
    vdc-lab identify [--out FILE] [--seed N]
    vdc-lab bench [--json FILE]
    vdc-lab bench --browser [--seconds S] [--json FILE]
    vdc-lab soak --minutes N
    vdc-lab info                  print the simulated robot's parameters
"""

from __future__ import annotations

import argparse
import logging
import sys


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer port: {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"port must be in 0..65535, got {value}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"seed must be >= 0, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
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
    exp.add_argument("name", choices=["estimation", "drag", "contact", "estimation6", "all"])
    exp.add_argument("--out", required=True, help="output folder")
    exp.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    exp.add_argument("--time-scale", type=_positive_float, default=1.0,
                     help="shorten (<1) or stretch the scripted protocols (default 1)")

    ident = sub.add_parser("identify", help="identify the observer's friction and inertial model")
    ident.add_argument("--out", default=None, help="JSON file (default assets/observer_model.json)")
    ident.add_argument("--seed", type=_seed, default=0)

    bench = sub.add_parser("bench", help="benchmark the 1 kHz tick (prints medians and p99s)")
    bench.add_argument("--json", default=None, help="also write the figures to this JSON file")
    bench.add_argument("--ticks", type=int, default=3000, help="ticks per measurement")
    bench.add_argument("--browser", action="store_true",
                       help="instead: the live loop without and with a real browser "
                       "(headless chromium) dragging a slider")
    bench.add_argument("--seconds", type=_positive_float, default=20.0,
                       help="with --browser: seconds per window (default 20)")
    _add_realtime_arg(bench, "with --browser: ")
    bench.add_argument("--cyclictest", action="store_true",
                       help="with --browser: also run cyclictest (apt-get install rt-tests) beside "
                       "the loop, to show what the machine itself delays a real-time thread")

    soak = sub.add_parser("soak", help="run the control loop headless under random use")
    soak.add_argument("--minutes", type=_positive_float, required=True,
                      help="simulated minutes to run")
    soak.add_argument("--seed", type=_seed, default=0)
    soak.add_argument("--json", default=None, help="also write the report to this JSON file")

    sub.add_parser("info", help="print the simulated robot's parameters")
    _add_serve_args(parser)
    return parser


def _add_serve_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=_port, default=8080, help="port (default 8080)")
    _add_realtime_arg(p)


def _add_realtime_arg(p: argparse.ArgumentParser, prefix: str = "") -> None:
    p.add_argument("--no-realtime", action="store_true",
                   help=prefix + "run the 1 kHz thread at normal priority (by default it asks "
                   "for SCHED_FIFO and a 0 us CPU latency, when permitted)")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(levelname)s %(name)s: %(message)s")
    command = args.command or "serve"
    if command == "serve":
        from app.dashboard import serve

        serve(host=args.host, port=args.port, realtime=not args.no_realtime)
        return 0
    if command == "experiment":
        from app.experiments import run_experiment

        run_experiment(args.name, out=args.out, seed=args.seed, time_scale=args.time_scale)
        return 0
    if command == "identify":
        from app.tools.identify import main as identify_main

        extra = ["--seed", str(args.seed)] + (["--out", args.out] if args.out else [])
        return int(identify_main(extra) or 0)
    if command == "bench" and args.browser:
        from app.tools.bench_browser import run_browser_bench

        run_browser_bench(seconds=args.seconds, json_path=args.json, realtime=not args.no_realtime,
                          machine_noise=args.cyclictest)
        return 0
    if command == "bench":
        from app.tools.bench import run_bench

        run_bench(json_path=args.json, ticks=args.ticks)
        return 0
    if command == "soak":
        from app.tools.soak import run_soak

        report = run_soak(minutes=args.minutes, seed=args.seed, json_path=args.json)
        return 0 if report.ok else 1
    if command == "info":
        from app.plant import describe_plant

        print(describe_plant())
        return 0
    parser.error(f"unknown command {command!r}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
