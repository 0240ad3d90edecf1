"""The ``vdc-lab`` command line: every command's parser and options."""

from __future__ import annotations

import argparse

from app.cli_options import CommandParser
from app.robot_option import add_robot_arg
from app.choices import (CONTROLLER_NAMES, DASHBOARD_CONTROLLER,
                         DEFAULT_CONTROLLER, DEFAULT_FORCE_SOURCE, DEFAULT_KF_LAW,
                         DEFAULT_OBSERVER_RECIPE, DEFAULT_RENDERING, FORCE_SOURCES, KF_LAWS,
                         OBSERVER_RECIPES, RENDERING_NAMES)

from ._sweeps import _add_compare_args, _add_sweep_args
from ._types import (_BENCH_TICKS, _BROWSER_SECONDS, _periods, _port, _positive_float,
                     _seed)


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
    exp.add_argument("--period", type=_positive_float, default=None,
                     help="frf only: the multisine's period [s], 2-100 in whole ms (default 10: "
                     "lines every 0.1 Hz from 0.1 to 5 Hz; T: every 1/T Hz from 1/T)")
    exp.add_argument("--rendering", choices=RENDERING_NAMES, default=DEFAULT_RENDERING,
                     help="contact and frf: the paper's rendering (eqs. 19, 28; default) or the "
                     "compensated one (app/rendering.py)")
    exp.add_argument("--controller", choices=CONTROLLER_NAMES, default=DEFAULT_CONTROLLER,
                     help="drag, contact and frf: the control law (app/controllers.py, "
                     "docs/controllers.md; default: the paper's VDC)")
    exp.add_argument("--observer-recipe", choices=OBSERVER_RECIPES,
                     default=DEFAULT_OBSERVER_RECIPE,
                     help="estimation, drag and contact: the observer's model (app/observer_model.py:"
                     f" inertia and friction identified together, or the nominal inertia with "
                     f"the friction identified on it; default {DEFAULT_OBSERVER_RECIPE}; the "
                     "summaries record it)")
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
    soak.add_argument("--observer-recipe", choices=OBSERVER_RECIPES,
                      default=DEFAULT_OBSERVER_RECIPE,
                      help=f"the observer's model (app/observer_model.py; default "
                      f"{DEFAULT_OBSERVER_RECIPE}; the report records it)")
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
