"""Frequency response

Measure a rendered admittance's frequency response X / F and plot it against the desired one.

This is ``vdc-lab experiment frf`` for one admittance and one axis, from the
experiment's own pieces: a periodic multisine force on chosen lines
(:class:`~app.frf_analysis.Multisine`), a logged closed-loop run
(:func:`~app.experiments.common.run_protocol`), the H1 estimate at the excited
lines with the first period dropped (:func:`~app.frf_analysis.estimate_frf`)
and the line-by-line comparison with ``1 / (K_d - M_d w^2 + j D_d w)``
(:func:`~app.frf_analysis.compare`). The admittance is one of the
experiment's sets (``ADMITTANCE_SETS``), driven with its force RMS, and it is
measured in each rendering (``app.rendering``): the paper's eqs. 19 and 28, and
the compensated one that tracks a virtual model ahead of the force's delay::

    uv run python examples/03_frequency_response.py --set stiff --axis x --period 10 --periods 3
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt
import numpy as np

from app.experiments.common import run_protocol
from app.experiments.frf import ADMITTANCE_SETS, applied_force
from app.frf_analysis import Multisine, admittance_response, compare, estimate_frf, fit_mdk
from app.plant import CONTROL_PERIOD
from app.rendering import RENDERINGS
from app.simulation import FORCE_SOURCES, Simulation, SimulationConfig
from controller.errors import VdcError

AXES = "xyz"
MAX_HZ = 5.0  # the highest line, as in the experiment [Hz]


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description="Frequency response of a rendered admittance.")
    parser.add_argument("--set", choices=tuple(ADMITTANCE_SETS), default="stiff",
                        help="the experiment's admittance set (default stiff)")
    parser.add_argument("--axis", choices=AXES, default="x", help="world axis (default x)")
    parser.add_argument("--source", choices=FORCE_SOURCES, default="observer",
                        help="what the admittance reads (default observer)")
    parser.add_argument("--rendering", choices=tuple(RENDERINGS), nargs="+", default=list(RENDERINGS),
                        help="the renderings to measure (default all)")
    parser.add_argument("--period", type=float, default=5.0,
                        help="multisine period T_p [s], 1-20, whole ms; lines every 1 / T_p "
                             "(default 5; the experiment's is 10)")
    parser.add_argument("--periods", type=int, default=3,
                        help="periods to run, 3-10; the first is dropped (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="the multisine's phases (default 0)")
    parser.add_argument("--quick", action="store_true", help="T_p = 2 s, 3 periods (the tests)")
    parser.add_argument("--out", type=Path, default=Path("out/examples/03_frequency_response.png"),
                        help="the PNG to write (default out/examples/03_frequency_response.png)")
    args = parser.parse_args(argv)
    if args.quick:
        args.period, args.periods = 2.0, 3
    ticks = args.period / CONTROL_PERIOD
    if not (1.0 <= args.period <= 20.0 and abs(ticks - round(ticks)) < 1e-6):
        parser.error(f"--period must be 1-20 s and a whole number of ms, got {args.period:g}")
    if not 3 <= args.periods <= 10:
        parser.error(f"--periods must be 3-10 (one is dropped, two or more averaged), got {args.periods}")
    return args


def measure(args, rendering: str, sine: Multisine):
    """One closed-loop run of the chosen set in ``rendering``: its FRF at the lines."""
    chosen = ADMITTANCE_SETS[args.set]
    axis = AXES.index(args.axis)
    try:
        sim = Simulation(SimulationConfig(admittance=chosen.admittance(), force_source=args.source,
                                          rendering=rendering))
    except VdcError as exc:
        raise SystemExit(f"refused: {exc}") from None

    def wrench(t: float) -> np.ndarray:
        w = np.zeros(6)
        w[axis] = sine.value(t)
        return w

    logs = run_protocol(sim, args.periods * args.period, wrench, f"frf {rendering} {args.set}")
    # H = X / F at the lines, F the force that acted over each tick (aligned with x).
    force = applied_force(logs)[:, axis]
    return estimate_frf(force, logs["x"][:, axis], CONTROL_PERIOD, args.period, sine.lines)


def main(argv=None) -> None:
    args = parse_args(argv)
    axis = AXES.index(args.axis)
    chosen = ADMITTANCE_SETS[args.set]
    m, d, k = chosen.M_d[axis], chosen.D_d[axis], chosen.K_d[axis]
    print(f"{chosen.note}; {args.axis}: M_d = {m:g} kg, D_d = {d:g} N s/m, K_d = {k:g} N/m, "
          f"{args.source}-fed")

    # Equal sines on every line k / T_p up to 5 Hz, random phases, the set's force RMS.
    lines = np.arange(1, int(MAX_HZ * args.period) + 1)
    sine = Multisine.random_phases(args.period, lines, chosen.force_rms[axis],
                                   np.random.default_rng(args.seed))

    f_line = np.logspace(np.log10(lines[0] / args.period), np.log10(MAX_HZ), 200)
    h_line = admittance_response(f_line, m, d, k)
    fig, (mag, phase) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    mag.semilogx(f_line, 20 * np.log10(np.abs(h_line)), color="0.4", lw=2, label="desired")
    phase.semilogx(f_line, np.degrees(np.angle(h_line)), color="0.4", lw=2)

    for rendering in args.rendering:
        frf = measure(args, rendering, sine)
        errors = compare(frf, m, d, k)  # H / H_d per line: [dB], [deg]
        fit = fit_mdk(frf)
        print(f"\n{rendering} rendering, {frf.periods} periods averaged")
        print(f"{'f [Hz]':>7} {'|H| [dB]':>9} {'desired':>8} {'err [dB]':>9} {'err [deg]':>10} {'coh':>6}")
        desired = admittance_response(frf.frequency, m, d, k)
        for i, f in enumerate(frf.frequency):
            print(f"{f:7.2f} {20 * np.log10(abs(frf.response[i])):9.2f} "
                  f"{20 * np.log10(abs(desired[i])):8.2f} {errors.magnitude_error_db[i]:9.2f} "
                  f"{errors.phase_error_deg[i]:10.2f} {frf.coherence[i]:6.3f}")
        print(f"{rendering}: lowest line [Hz]: {frf.frequency[0]:.3f}")
        print(f"{rendering}: error at the lowest line [dB, deg]: "
              f"{errors.magnitude_error_db[0]:.3f} {errors.phase_error_deg[0]:.3f}")
        print(f"{rendering}: within 1 dB and 5 deg up to [Hz]: {errors.valid_up_to_hz:.2f}")
        print(f"{rendering}: fitted M, D, K: {fit.M:.3g} kg, {fit.D:.3g} N s/m, {fit.K:.3g} N/m")
        # The measured lines as markers; the phase drawn as the desired one plus
        # the wrapped error, so that no point jumps by 360 deg.
        label = f"{rendering} (1 dB, 5 deg to {errors.valid_up_to_hz:.1f} Hz)"
        mag.semilogx(frf.frequency, 20 * np.log10(np.abs(frf.response)), "o", mfc="none", label=label)
        phase.semilogx(frf.frequency, np.degrees(np.angle(desired)) + errors.phase_error_deg, "o",
                       mfc="none")

    mag.set(ylabel="|X / F| [dB re 1 m/N]", title=f"{args.set}, {args.axis}, {args.source}-fed")
    phase.set(xlabel="frequency [Hz]", ylabel="phase [deg]")
    mag.legend()
    for ax in (mag, phase):
        ax.grid(alpha=0.3, which="both")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110, bbox_inches="tight")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
