"""``vdc-lab push``: one scripted push on a headless loop, and its comparison printed and written.

The push goes through the dashboard's own path: ``ControlLoop.start_push``
(the command the "Start push" button posts), the loop advanced tick by tick
with ``run_ticks``.  ``--csv`` and ``--png`` write what the dashboard's push
plots show (``app.dashboard.plot_export``).
"""

from __future__ import annotations

import argparse
import json
from types import SimpleNamespace

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter

from ._profile import PUSH_AXES, PUSH_SHAPES, PushProfile
from ._response import PushComparison, compare_push

SETTLE_S = 0.3  # [s] at rest after the torque zeroing, before the push


def with_axis_mdk(admittance: AdmittanceParameters, axis: int, mdk) -> AdmittanceParameters:
    """``admittance`` with (M, D, K) on wrench axis ``axis`` (a moment axis becomes compliant)."""
    import dataclasses

    m, d, k = mdk
    if axis < 3:
        names, i, extra = ("M_d", "D_d", "K_d"), axis, {}
    else:
        i = axis - 3
        names = ("M_rot", "D_rot", "K_rot")
        axes = list(admittance.compliant_axes) if admittance.orientation == "compliant" else [False] * 3
        axes[i] = True
        extra = {"orientation": "compliant", "compliant_axes": tuple(axes)}
    values = {}
    for name, v in zip(names, (m, d, k)):
        arr = np.array(getattr(admittance, name), dtype=float)
        arr[i] = v
        values[name] = arr
    return dataclasses.replace(admittance, **values, **extra)


def run_push(profile: PushProfile, config=None, settle_s: float = SETTLE_S) -> PushComparison:
    """Run ``profile`` on a new ``ControlLoop(config)`` after ``settle_s`` at rest; its comparison."""
    from app.runtime.loop import ControlLoop

    if not isinstance(profile, PushProfile):
        raise InvalidParameter(f"expected a PushProfile, got {type(profile).__name__}")
    loop = ControlLoop(config)
    loop.run_ticks(int(round(settle_s * 1000)))
    loop.start_push(profile)
    loop.run_ticks(int(round(profile.duration * 1000)))
    return compare_push(loop.push_trace())


def add_push_parser(sub) -> None:
    """The ``push`` subcommand's arguments."""
    from app.choices import DEFAULT_FORCE_SOURCE, DEFAULT_RENDERING, FORCE_SOURCES, RENDERING_NAMES

    p = sub.add_parser("push", help="apply a scripted push on a headless loop and compare the "
                       "tool's motion with the desired admittance's response")
    p.add_argument("--axis", choices=PUSH_AXES, default="fz", help="force fx..fz or moment nx..nz (default fz)")
    p.add_argument("--shape", choices=PUSH_SHAPES, default="step", help="default step")
    p.add_argument("--amplitude", type=float, default=10.0, help="[N] or [N m] (default 10)")
    p.add_argument("--duration", type=float, default=2.0, help="[s] (default 2)")
    p.add_argument("--pulse-width", type=float, default=0.1, help="pulse: [s] on (default 0.1)")
    p.add_argument("--f-min", type=float, default=0.5, help="chirp, multisine: [Hz] (default 0.5)")
    p.add_argument("--f-max", type=float, default=5.0, help="chirp, multisine: [Hz] (default 5)")
    p.add_argument("--periods", type=int, default=4, help="chirp, multisine: repetitions (default 4)")
    p.add_argument("--mdk", default=None, help="M,D,K of the pushed axis (default: Table 1's)")
    p.add_argument("--rendering", choices=RENDERING_NAMES, default=DEFAULT_RENDERING)
    p.add_argument("--force-source", choices=FORCE_SOURCES, default=DEFAULT_FORCE_SOURCE,
                   help="what feeds the admittance (default: the observer)")
    p.add_argument("--settle", type=float, default=SETTLE_S,
                   help=f"seconds at rest before the push (default {SETTLE_S:g})")
    p.add_argument("--csv", default=None, help="write the motion plot's data (t, measured, desired)")
    p.add_argument("--png", default=None, help="draw the motion plot (and the frequency response)")
    p.add_argument("--json", default=None, help="write the figures (error, settings) as JSON")


def run_push_command(args: argparse.Namespace) -> int:
    """``vdc-lab push``: run, print the comparison, write the files asked for."""
    from app.runtime.config import LoopConfig
    from app.simulation import SimulationConfig, table1_admittance

    profile = PushProfile(axis=args.axis, shape=args.shape, amplitude=args.amplitude,
                          duration=args.duration, pulse_width=args.pulse_width, f_min=args.f_min,
                          f_max=args.f_max, periods=args.periods)
    admittance = table1_admittance()
    if args.mdk is not None:
        try:
            mdk = [float(v) for v in args.mdk.split(",")]
        except ValueError:
            mdk = []
        if len(mdk) != 3:
            raise InvalidParameter(f"--mdk takes three numbers M,D,K, got {args.mdk!r}")
        admittance = with_axis_mdk(admittance, profile.axis_index, mdk)
    config = LoopConfig(simulation=SimulationConfig(admittance=admittance, rendering=args.rendering,
                                                    force_source=args.force_source))
    from controller.validation import finite_number

    c = run_push(profile, config, finite_number(args.settle, "--settle [s]", 0.0, 600.0))
    print(c.summary())
    if c.frf_comparison is not None:
        f = c.frf_comparison
        print("  f [Hz]  magnitude [dB]  phase [deg]  coherence")
        for row in zip(f.frequency, f.magnitude_error_db, f.phase_error_deg, f.coherence):
            print("  {:6.2f}  {:14.2f}  {:11.1f}  {:9.3f}".format(*row))
    plots = _plots(c)
    if args.csv:
        from app.dashboard.plot_export import plot_csv

        with open(args.csv, "w") as fh:
            fh.write(plot_csv(plots[0]))
    if args.png:
        from app.dashboard.plot_export import plot_png

        with open(args.png, "wb") as fh:
            fh.write(plot_png(plots[0]))
        for extra in plots[1:]:
            with open(args.png.removesuffix(".png") + "_frf.png", "wb") as fh:
                fh.write(plot_png(extra))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"push": profile.describe(), "force_source": args.force_source,
                       "observer_recipe": config.simulation.observer_recipe,
                       "rendering": args.rendering, "settle_s": args.settle, "mdk": c.trace.mdk,
                       "error_percent": c.error_percent, "rms_error": c.rms_error}, fh, indent=1)
    return 0


def _plots(c: PushComparison) -> list:
    """The dashboard's push plots for ``c`` as plain objects ``plot_export`` reads."""
    from app.dashboard.push_panel import frf_curves, motion_curves

    def plot(title, curves, axes):
        series, data = curves
        return SimpleNamespace(title=title, series=series, data=data, axes=axes)

    out = [plot("Push: measured vs desired motion", motion_curves(c),
                ({"label": "t [s]"}, {"label": "[m] or [rad]"}))]
    if c.frf is not None:
        out.append(plot("Push: frequency response, measured vs desired", frf_curves(c),
                        ({"label": "f [Hz]"}, {"label": "[dB]"})))
    return out


__all__ = ["add_push_parser", "run_push", "run_push_command", "with_axis_mdk"]
