"""Figures of the contact experiment: Figs. 10/11, and chatter and adaptation per contact."""

from __future__ import annotations

import numpy as np

from .common import savefig

CHATTER_TARGET_N = 0.5  # target: band RMS below this in every contact


def plot(out: str, logs: dict, source: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = logs["t"]
    fig = plt.figure(figsize=(11, 5))
    ax_path = fig.add_subplot(1, 2, 1)
    ax_path.plot(100 * logs["x_d"][:, 1], 100 * logs["x_d"][:, 2], "k--", lw=1, label="desired")
    ax_path.plot(100 * logs["x"][:, 1], 100 * logs["x"][:, 2], "tab:blue", lw=1.2, label="actual")
    ax_path.set_xlabel("y [cm]")
    ax_path.set_ylabel("z [cm]")
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.legend(fontsize=8)
    ax_path.grid(alpha=0.3)
    ax_err = fig.add_subplot(2, 2, 2)
    ax_err.plot(t, 1000 * (logs["x"][:, 1] - logs["x_d"][:, 1]), "tab:blue")
    ax_err.set_ylabel("y error [mm]")
    ax_err.grid(alpha=0.3)
    ax_f = fig.add_subplot(2, 2, 4, sharex=ax_err)
    ax_f.plot(t, logs["f_sensor"][:, 2], color="0.5", lw=0.8, label="F/T sensor")
    ax_f.plot(t, logs["f_est"][:, 2], "tab:red", lw=1.0, label="estimated")
    ax_f.plot(t, logs["f_true"][:, 2], "k", lw=0.8, ls=":", label="ground truth")
    ax_f.set_ylabel("contact force z [N]")
    ax_f.set_xlabel("t [s]")
    ax_f.legend(fontsize=8)
    ax_f.grid(alpha=0.3)
    fig_no = 10 if source == "sensor" else 11
    fig.suptitle(f"Compliant motion/force with the {source}'s force (cf. Fig. {fig_no})")
    savefig(fig, out, f"fig{fig_no}_contact_{source}.png")


def plot_long_contact(out: str, logs: dict, result: dict, source: str) -> None:
    """Chatter band RMS and max y error per contact; adapted parameters' margins over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "chatter_band_rms_per_contact" not in result:
        return
    fig, (a, b, c) = plt.subplots(3, 1, figsize=(9, 9))
    rms = np.asarray(result["chatter_band_rms_per_contact"])
    idx = np.arange(1, rms.size + 1)
    a.bar(idx, rms, color="tab:red")
    a.axhline(CHATTER_TARGET_N, color="k", ls="--", lw=1, label=f"target {CHATTER_TARGET_N} N")
    lo, hi = result["chatter_band_hz"]
    a.set_ylabel(f"{lo:g}-{hi:g} Hz band RMS\nof the contact force [N]")
    a.set_xlabel("contact")
    a.set_xticks(idx)
    a.legend(fontsize=8)
    ax2 = a.twinx()
    ax2.plot(idx, 1000 * np.asarray(result["max_y_error_per_contact"]), "ko-", ms=3)
    ax2.set_ylabel("max |y error| [mm]")
    t = logs["adapt_t"]
    for key in sorted(k for k in logs if k.startswith("adapt_upper_margin_")):
        b.plot(t, logs[key], label=key.removeprefix("adapt_upper_margin_"))
    b.set_ylabel("smallest margin to an upper\nbound [fraction of the box]")
    b.set_ylim(bottom=0)
    b.legend(fontsize=8, ncol=2)
    coulomb = logs["adapt_link_coulomb"]
    upper = result["adaptation"]["link_coulomb_upper"]
    for j in range(coulomb.shape[1]):
        line, = c.plot(t, coulomb[:, j], lw=1, label=f"joint {j + 1}")
        c.axhline(upper[j], color=line.get_color(), ls=":", lw=0.8)
    c.set_ylabel("adapted link Coulomb\nfriction f_cq [N m] (dotted: bound)")
    c.set_xlabel("t [s]")
    c.legend(fontsize=7, ncol=4)
    for ax in (a, b, c):
        ax.grid(alpha=0.3)
    fig.suptitle(f"Long contact, admittance fed by the {source}: chatter and adaptation")
    fig.tight_layout()
    savefig(fig, out, f"contact_chatter_{source}.png")
