"""The drag of the real-browser switching test, without a browser: how fast it moves the tool.

``tests/e2e/test_controller_switch_browser.py`` drags the tool through the
dashboard's softest drag spring with a heavy D_d z, and a mouse move puts the
gizmo ``LEAD`` ahead of the tool whenever the tool has caught up half of it.
The drag turns back ``TRAVEL`` from where it started. A loaded page handles
one mouse move every few seconds, so here the test's rule is applied every
``gap`` s of simulated time, the loop run headless (``ControlLoop.run_ticks``)
under each law. Reported, per law and gap, every 10 ms from 1 s after the
first move on (the test keys a drag it has seen moving): the tool's speed as the test reads it at
a switch tick (the slope of the straight line that fits its path over the
0.1 s before) and the test's motion figure with no switch at all (the
largest distance, over the 0.1 s after, from that line's continuation,
windows without a mouse move): the floor under the motion the test
attributes to a switch::

    uv run python -m benchmarks.switch_drag --json static/report/switch_drag.json

A measurement, not a test; the browser test's speed threshold is stated
against it.
"""

from __future__ import annotations

import argparse
import io

import numpy as np

from benchmarks.output import report

#: The browser test's drag: the drag spring [N/m] (the slider's minimum),
#: D_d z [N s/m] (4x the dashboard's), the gizmo's lead a mouse move restores
#: [m] and how far from its start [m] the drag turns back.
DRAG_SPRING, DRAG_DAMPING, LEAD, TRAVEL = 50.0, 500.0, 0.2, 0.15
#: The laws the browser test switches between.
LAWS = ("vdc", "vdc_rigid")


def line_fit_figures(t: np.ndarray, x: np.ndarray, k: int) -> tuple[float, float]:
    """(speed [m/s], motion [m]) at tick ``k`` of a full-rate path: the slope
    of the line fit over the 0.1 s before, the largest distance from its
    continuation over the 0.1 s after (``t`` [s], ``x`` (N, 3) [m])."""
    t0 = t[k]
    before, after = (t >= t0 - 0.1) & (t < t0), (t >= t0) & (t <= t0 + 0.1)
    fit = np.polynomial.polynomial.polyfit(t[before] - t0, x[before], 1)
    line = fit[0] + np.outer(t[after] - t0, fit[1])
    return float(np.linalg.norm(fit[1])), float(np.linalg.norm(x[after] - line, axis=1).max())


def topped_up_target(target_z: float, tool_z: float, start_z: float, sign: int) -> tuple[float, int]:
    """The browser test's mouse rule: (the gizmo's z [m], the drag's direction)
    after a look at the tool: turned back beyond ``TRAVEL`` from ``start_z``,
    put ``LEAD`` ahead of the tool once the tool has caught up half of it."""
    if sign * (tool_z - start_z) > TRAVEL:
        sign = -sign
    if sign * (target_z - tool_z) < LEAD / 2:
        target_z = tool_z + sign * LEAD
    return target_z, sign


def measure(law: str, gap: float, damping: float = DRAG_DAMPING, seconds: float = 20.0) -> dict:
    """The figures (module docstring) of ``seconds`` [s] of the test's drag
    under ``law``, the mouse looked at every ``gap`` [s]."""
    from app.choices import DASHBOARD_RENDERING
    from app.dashboard import dashboard_loop_config
    from app.runtime.loop import ControlLoop

    loop = ControlLoop(dashboard_loop_config(realtime=False, rendering=DASHBOARD_RENDERING))
    a = loop.snapshot().admittance
    loop.set_admittance(a.replace(D_d=[*a.D_d[:2], damping]))
    loop.set_drag_stiffness(DRAG_SPRING)
    loop.set_controller(law)
    loop.run_ticks(300)
    ticks = int(round(gap * 1000))
    target = loop.snapshot().tool_position.copy()
    start, sign, moved_at = target[2], 1, []
    for _ in range(int(np.ceil(seconds / gap))):
        z, sign = topped_up_target(target[2], loop.snapshot().tool_position[2], start, sign)
        if z != target[2]:
            target[2] = z
            moved_at.append(loop.snapshot().t)
            loop.set_drag_target(target)
        loop.run_ticks(ticks)
    rec = np.load(io.BytesIO(loop.record(min(loop.snapshot().t, loop.config.record_seconds))))
    t, x = rec["t"], rec["x"]
    speeds, motions = [], []
    first = max(moved_at[0] + 1.0, t[0] + 0.1)
    for k in range(np.searchsorted(t, first), np.searchsorted(t, t[-1] - 0.1), 10):
        speed, motion = line_fit_figures(t, x, k)
        speeds.append(speed)
        if min(abs(t[k] - m) for m in moved_at) > 0.11:
            motions.append(motion)
    speeds, motions = 1e3 * np.array(speeds), 1e3 * np.array(motions)
    return {"law": law, "gap_s": gap, "D_d_z": damping, "fault": loop.snapshot().fault,
            "speed_mm_s": {"min": float(speeds.min()), "p5": float(np.percentile(speeds, 5)),
                           "median": float(np.median(speeds)), "max": float(speeds.max())},
            "motion_without_switch_mm": {"median": float(np.median(motions)),
                                         "max": float(motions.max())},
            "mouse_moves": len(moved_at), "z_range_mm": float(1e3 * np.ptp(x[:, 2]))}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.switch_drag", description=__doc__.split("\n")[0])
    parser.add_argument("--gaps", type=float, nargs="+", default=[6.0, 10.0],
                        help="seconds of simulated time between mouse moves")
    parser.add_argument("--damping", type=float, default=DRAG_DAMPING, help="D_d z [N s/m]")
    parser.add_argument("--json", help="also write the figures here")
    args = parser.parse_args(argv)
    rows = [measure(law, gap, args.damping) for law in LAWS for gap in args.gaps]
    lines = [f"drag spring {DRAG_SPRING:g} N/m, D_d z {args.damping:g} N s/m, lead {100 * LEAD:g} cm"]
    for r in rows:
        s, m = r["speed_mm_s"], r["motion_without_switch_mm"]
        lines.append(f"{r['law']:>10} gap {r['gap_s']:g} s: speed min {s['min']:.1f} p5 {s['p5']:.1f} "
                     f"median {s['median']:.1f} max {s['max']:.1f} mm/s; motion without a switch "
                     f"median {m['median']:.3f} max {m['max']:.3f} mm; {r['mouse_moves']} moves, "
                     f"z range {r['z_range_mm']:.0f} mm; fault {r['fault']}")
    return report("\n".join(lines), {"rows": rows}, args.json)


if __name__ == "__main__":
    raise SystemExit(main())
