"""The comparison's figures: Bode overlays of every controller, the envelopes side by side."""

from __future__ import annotations

import os

import numpy as np

from controller.envelope import VERDICT_COLOURS, VERDICTS

from app.experiments.common import savefig
from app.experiments.frf import ADMITTANCE_SETS, AXES
from app.frf_analysis import admittance_response

SOURCE_STYLE = {"observer": ("-", "o"), "sensor": (":", "s"), "truth": ("--", "^")}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_bode_overlays(out: str, curves: dict, controllers, settings: dict) -> list[str]:
    """``bode_<set>_<axis>.png``: magnitude and phase, one column per condition, every
    controller in its colour, each force source in its line style; the desired in grey."""
    plt = _pyplot()
    colours = {c: f"C{i}" for i, c in enumerate(controllers)}
    names = []
    f_line = np.logspace(-1, np.log10(5.0), 200)
    for st in settings["frf_sets"]:
        adm = ADMITTANCE_SETS[st]
        for a, ax_name in enumerate(AXES):
            conds = settings["frf_conditions"]
            fig, axes = plt.subplots(2, len(conds), figsize=(5.5 * len(conds), 6), sharex=True,
                                     squeeze=False)
            h_d = admittance_response(f_line, adm.M_d[a], adm.D_d[a], adm.K_d[a])
            for j, cond in enumerate(conds):
                mag, ph = axes[0, j], axes[1, j]
                mag.semilogx(f_line, 20 * np.log10(np.abs(h_d)), color="0.6", lw=3, label="desired")
                ph.semilogx(f_line, np.rad2deg(np.angle(h_d)), color="0.6", lw=3)
                for c in controllers:
                    for src in settings["frf_sources"]:
                        r = curves.get((st, cond, src, c))
                        if r is None:
                            continue
                        f = np.asarray(r[ax_name]["frequency_hz"])
                        h = np.asarray(r[ax_name]["response_re"]) + 1j * np.asarray(r[ax_name]["response_im"])
                        desired = admittance_response(f, adm.M_d[a], adm.D_d[a], adm.K_d[a])
                        style, marker = SOURCE_STYLE[src]
                        kw = dict(color=colours[c], ls=style, marker=marker, ms=3, lw=1, mfc="none")
                        mag.semilogx(f, 20 * np.log10(np.abs(h)), label=f"{c}, {src}", **kw)
                        # desired phase plus the wrapped error: no jump at +-180 deg
                        ph.semilogx(f, np.rad2deg(np.angle(desired) + np.angle(h / desired)), **kw)
                mag.set_title(f"{cond}", fontsize=10)
                ph.set_xlabel("frequency [Hz]")
                for axis in (mag, ph):
                    axis.grid(alpha=0.3, which="both")
            axes[0, 0].set_ylabel("|X / F| [dB re 1 m/N]")
            axes[1, 0].set_ylabel("phase [deg]")
            axes[0, -1].legend(fontsize=7, loc="lower left")
            fig.suptitle(f"{adm.note}, axis {ax_name} (M {adm.M_d[a]:g}, D {adm.D_d[a]:g}, "
                         f"K {adm.K_d[a]:g}): rendered X/F of every controller")
            fig.tight_layout()
            names.append(os.path.basename(savefig(fig, out, f"bode_{st}_{ax_name}.png")))
    return names


def plot_envelopes(out: str, envelopes: dict, grid: dict) -> str | None:
    """``envelopes.png``: one row per controller, one panel per D_d; each node coloured by its
    worst verdict over every environment, a dot where it is admissible."""
    rows = [(c, e) for c, e in envelopes.items() if "verdict" in e]
    if not rows:
        return None
    plt = _pyplot()
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    cmap = ListedColormap([VERDICT_COLOURS[v] for v in VERDICTS])
    n_d = len(grid["D_d"])
    fig, axes = plt.subplots(len(rows), n_d, figsize=(2.6 * n_d + 1, 2.2 * len(rows) + 0.8),
                             squeeze=False, sharex=True, sharey=True)
    for i, (c, e) in enumerate(rows):
        codes = np.vectorize(VERDICTS.index)(np.array(e["verdict"], dtype=object)).max(axis=0)
        admissible = np.array(e["admissible"], dtype=bool)
        for j, d in enumerate(grid["D_d"]):
            ax = axes[i, j]
            ax.imshow(codes[j], origin="lower", cmap=cmap, vmin=-0.5, vmax=len(VERDICTS) - 0.5,
                      aspect="auto")
            ib, ia = np.nonzero(admissible[j])
            ax.plot(ia, ib, "k.", ms=6)
            ax.set_xticks(range(len(grid["Lambda_a"])), [f"{v:g}" for v in grid["Lambda_a"]], fontsize=7)
            ax.set_yticks(range(len(grid["Lambda_b"])), [f"{v:g}" for v in grid["Lambda_b"]], fontsize=7)
            if i == 0:
                ax.set_title(f"D_d = {d:g} N s/m", fontsize=9)
            if i == len(rows) - 1:
                ax.set_xlabel("K_d/D_d [1/s]", fontsize=8)
        axes[i, 0].set_ylabel(f"{c}\n{e['admissible_nodes']} of {e['points']}\nM_d/D_d [s]", fontsize=8)
    handles = [Patch(color=VERDICT_COLOURS[v], label=v.replace("_", " ")) for v in VERDICTS]
    fig.legend(handles=handles, loc="lower center", ncol=len(VERDICTS), fontsize=8)
    fig.suptitle("Stability envelope on z: worst verdict over free space and "
                 f"{', '.join(f'{k / 1e3:g}' for k in grid['stiffness'] if k > 0)} kN/m "
                 "(dot: admissible)", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    return os.path.basename(savefig(fig, out, "envelopes.png"))
