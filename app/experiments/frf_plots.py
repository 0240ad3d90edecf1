"""Bode plots of a rendered admittance against the desired one (``experiment frf``)."""

from __future__ import annotations

import numpy as np

from app.frf_analysis import admittance_response

SOURCE_STYLE = {"observer": ("tab:red", "o"), "sensor": ("tab:blue", "s"), "truth": ("k", "^")}


def plot_bode(adm_set, condition: str, runs: dict):
    """Magnitude [dB re 1 m/N] and phase [deg] per axis; desired as a line, sources as markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    f_line = np.logspace(-1, np.log10(5.0), 200)
    for a, name in enumerate("xyz"):
        h_d = admittance_response(f_line, adm_set.M_d[a], adm_set.D_d[a], adm_set.K_d[a])
        mag_ax, ph_ax = axes[0, a], axes[1, a]
        mag_ax.semilogx(f_line, 20 * np.log10(np.abs(h_d)), color="0.4", lw=2, label="desired")
        ph_ax.semilogx(f_line, np.rad2deg(np.angle(h_d)), color="0.4", lw=2)
        for source, run in runs.items():
            r = run[name]
            h = np.asarray(r["response_re"]) + 1j * np.asarray(r["response_im"])
            color, marker = SOURCE_STYLE[source]
            label = f"{source} (|err| <= 1 dB, 5 deg to {r['valid_up_to_hz']:.1f} Hz)"
            mag_ax.semilogx(r["frequency_hz"], 20 * np.log10(np.abs(h)), marker, color=color,
                            ms=4, mfc="none", label=label)
            # Drawn as the desired phase plus the (wrapped) error, so a line
            # near -180 deg does not jump to +180.
            f = np.asarray(r["frequency_hz"])
            desired = admittance_response(f, adm_set.M_d[a], adm_set.D_d[a], adm_set.K_d[a])
            phase = np.rad2deg(np.angle(desired) + np.angle(h / desired))
            ph_ax.semilogx(f, phase, marker, color=color, ms=4, mfc="none")
        mag_ax.set_title(f"{name}: M {adm_set.M_d[a]:g}, D {adm_set.D_d[a]:g}, K {adm_set.K_d[a]:g}")
        mag_ax.legend(fontsize=7)
        ph_ax.set_xlabel("frequency [Hz]")
        for ax in (mag_ax, ph_ax):
            ax.grid(alpha=0.3, which="both")
    axes[0, 0].set_ylabel("|X / F| [dB re 1 m/N]")
    axes[1, 0].set_ylabel("phase [deg]")
    fig.suptitle(f"Rendered admittance, {adm_set.note}, {condition}")
    fig.tight_layout()
    return fig
