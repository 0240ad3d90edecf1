"""Replay a log

Record a short run to a ``log.npz``, read it back, and replay it in the browser dashboard.

Every experiment writes its ticks to ``log.npz`` with the fields of the
tick-record schema (``app.runtime.record``; ``run_protocol`` and
``write_outputs`` of ``app.experiments.common``). Here a short loop is
recorded: the tool is pushed along an axis and pulled back. The log is then
loaded and checked as the replay loads it (``load_log``), the arm is posed from
its logged joint angles as the replay's scene poses it (``ArmKinematics``), and
with ``--serve`` the log opens in the replay dashboard (``vdc-lab replay LOG``)
until Ctrl-C::

    uv run python examples/04_replay_log.py --seconds 3 --serve
    uv run vdc-lab experiment estimation --out out/estimation   # an experiment's log replays too
    uv run python examples/04_replay_log.py --log out/estimation/log.npz --serve
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt
import numpy as np

from app.runtime.recording import ArmKinematics, load_log
from app.dashboard.replay import replay
from app.experiments.common import human_wrench, push_and_return, run_protocol, write_outputs
from app.simulation import Simulation
from controller.errors import VdcError
from controller.gen3 import N_JOINTS

AXES = "xyz"


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description="Record a run, read it back, replay it.")
    parser.add_argument("--log", type=Path, default=None,
                        help="replay this log.npz instead of recording one")
    parser.add_argument("--seconds", type=float, default=3.0, help="recorded run [s], 1-20 (default 3)")
    parser.add_argument("--force", type=float, default=15.0, help="peak push [N], 0 < |F| <= 30 (default 15)")
    parser.add_argument("--axis", choices=AXES, default="x", help="world axis of the push (default x)")
    parser.add_argument("--quick", action="store_true", help="record 1 s (the tests)")
    parser.add_argument("--out", type=Path, default=Path("out/examples/04_replay_log"),
                        help="folder for log.npz, summary.json and log.png (default out/examples/04_replay_log)")
    parser.add_argument("--serve", action="store_true", help="open the log in the replay dashboard")
    parser.add_argument("--host", default="127.0.0.1", help="--serve: interface (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=8080, help="--serve: TCP port, 0 = any free (default 8080)")
    parser.add_argument("--open-seconds", type=float, default=None,
                        help="--serve: stop after this long [s] (default: until Ctrl-C)")
    args = parser.parse_args(argv)
    if args.quick:
        args.seconds = 1.0
    if not 1.0 <= args.seconds <= 20.0:
        parser.error(f"--seconds must be within 1-20 s, got {args.seconds:g}")
    if not 0.0 < abs(args.force) <= 30.0:
        parser.error(f"--force must satisfy 0 < |F| <= 30 N, got {args.force:g}")
    if not 0 <= args.port <= 65535:
        parser.error(f"--port must be 0-65535, got {args.port}")
    if args.open_seconds is not None and not args.open_seconds > 0.0:
        parser.error(f"--open-seconds must be > 0 s, got {args.open_seconds:g}")
    return args


def record(args) -> Path:
    """A short run written as an experiment writes its log; returns the log's path."""
    sim = Simulation()
    # A raised-cosine push along +axis, a pause, then the same pull back: the
    # tool goes out and returns (Table 1's free drag has no spring to return it).
    width = 0.34 * args.seconds
    bumps = push_and_return(AXES.index(args.axis), args.force, 0.05 * args.seconds, width)
    logs = run_protocol(sim, args.seconds, lambda t: human_wrench(bumps, t), "record")
    summary = {"example": "04_replay_log", "seconds": args.seconds, "force": args.force, "axis": args.axis}
    write_outputs(str(args.out), summary, logs)
    return args.out / "log.npz"


def main(argv=None) -> None:
    args = parse_args(argv)
    path = args.log if args.log is not None else record(args)

    # Read it back as the replay does: a bad file is refused with the reason.
    try:
        run = load_log(str(path))
    except VdcError as exc:
        raise SystemExit(f"refused: {exc}") from None
    print(f"log: {path}")
    print(f"samples: {len(run)}")
    print(f"time [s]: {run.start:.3f} to {run.end:.3f}")
    print(f"fields: {' '.join(sorted(run.fields))}")

    # The replay poses the arm from the logged q alone; its {E} lands on the logged x.
    kinematics = ArmKinematics()
    _, tool = kinematics.poses(run.get("q", N_JOINTS)[-1])
    if "x" in run.fields:
        gap = np.linalg.norm(tool[:3, 3] - run.get("x", 3)[-1])
        print(f"tool posed from q vs logged x at the end [mm]: {1e3 * gap:.4f}")
        moved = run.get("x", 3) - run.get("x", 3)[0]
        peak = 1e3 * np.abs(moved).max(axis=0)
        print("largest tool displacement [mm]:", " ".join(f"{v:.3f}" for v in peak))

    # What it holds, plotted: the pushes and estimates, and the tool's path.
    fig, (forces, position) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    axis = AXES.index(args.axis)
    for name in ("f_human", "f_true", "f_est"):
        if name in run.fields:
            forces.plot(run.t, run.get(name, 3)[:, axis], label=name)
    for a, name in enumerate(AXES):
        position.plot(run.t, 1e3 * (run.get("x", 3)[:, a] - run.get("x", 3)[0, a]), label=name)
    forces.set(ylabel=f"force along {args.axis} [N]", title=run.name)
    position.set(xlabel="t [s]", ylabel="tool displacement [mm]")
    for ax in (forces, position):
        if ax.lines:  # a log may hold no wrench at all
            ax.legend()
        ax.grid(alpha=0.3)
    png = args.out / "log.png"
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110, bbox_inches="tight")
    print(f"wrote {png}")

    if args.serve:
        # ``vdc-lab replay LOG``: a timeline, play/pause and speed; prints its address
        # and serves until Ctrl-C (a Ctrl-C at any moment ends it without a traceback).
        try:
            replay(str(path), host=args.host, port=args.port, open_seconds=args.open_seconds)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
