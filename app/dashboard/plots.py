"""The Plots tab: forces estimated vs true, tool position vs desired, contact
force, adaptation k_f_hat / k_f and the virtual power flows.

Contract: :meth:`Plots.show` takes a history dict with the fields of
``ControlLoop.history`` (``t``, ``f_est``, ``f_true``, ``x``, ``x_d``,
``contact_force``, ``kf_hat``; optional ``power_flows`` as (N, n) with
:attr:`Plots.power_names`) — the live loop's, or a window of a replayed log.
"""

from __future__ import annotations

import collections
from typing import Callable

import numpy as np

from controller.robot import DEFAULT_ROBOT, load_robot

from .parameters import AXES
from .styles import ARROW_STYLE, AXIS_COLORS, PALETTE, css_rgb


def _no_wait() -> None:
    return None


class Plots:
    """uPlot panels in the current GUI container.

    Args:
        gui: ``server.gui``.
        power_names: names of the power flows at start (``Snapshot.power_flows``).
        ring: snapshots of power flows kept for when the history has none.
        between_ticks: called between pieces of work (see ``app.runtime.loop``).
        robot: the arm whose nominal ``k_f`` normalises the ``kf_hat`` plot.
    """

    def __init__(self, gui, power_names=(), ring: int = 400,
                 between_ticks: Callable[[], None] = _no_wait, robot=DEFAULT_ROBOT) -> None:
        self.gui = gui
        self.kf_nominal = np.array(load_robot(robot).joint_stiffness)
        self.between_ticks = between_ticks
        self.handles: dict[str, object] = {}
        self.power_names: tuple[str, ...] = tuple(power_names)
        self._power_ring: collections.deque = collections.deque(maxlen=ring)
        est, true = (css_rgb(ARROW_STYLE[k][0]) for k in ("est", "true"))
        for axis in AXES:
            self._plot(f"f{axis}", f"Force {axis}: estimated vs true", [
                {"label": f"f{axis} est", "stroke": est, "width": 1.5},
                {"label": f"f{axis} true", "stroke": true, "width": 1.5, "dash": (6, 4)},
            ], "[N]")
        self._plot("position", "Tool position vs desired", [
            s for i, axis in enumerate(AXES) for s in (
                {"label": axis, "stroke": AXIS_COLORS[i], "width": 1.5},
                {"label": f"{axis}_d", "stroke": AXIS_COLORS[i], "width": 1, "dash": (6, 4)},
            )
        ], "[m]")
        self._plot("contact", "Contact force z",
                   [{"label": "f_c z", "stroke": "rgb(200,40,40)", "width": 1.5}], "[N]")
        self._plot("kf", "Adaptation: k_f_hat / k_f (paper)", [
            {"label": f"j{i + 1}", "stroke": PALETTE[i % len(PALETTE)], "width": 1.2}
            for i in range(len(self.kf_nominal))
        ], "[-]")
        self._plot("power", "Virtual power flows at the cutting points", self._power_series(), "[W]")

    def __getitem__(self, key: str):
        return self.handles[key]

    def _plot(self, key: str, title: str, series: list[dict], unit: str) -> None:
        self.handles[key] = self.gui.add_uplot(
            data=(np.zeros(2), *[np.zeros(2) for _ in series]),
            series=({"label": "t [s]"}, *series),
            title=title, scales={"x": {"time": False, "auto": True}}, legend={"show": True},
            aspect=2.0, axes=({"label": "t [s]"}, {"label": unit}),
        )

    def _power_series(self) -> list[dict]:
        names = self.power_names or ("(none)",)
        return [{"label": str(n), "stroke": PALETTE[i % len(PALETTE)], "width": 1.2}
                for i, n in enumerate(names)]

    def sample_power(self, t: float, power_flows: dict) -> None:
        """Keep one sample of the power flows (snapshots; the history has none)."""
        names = tuple(power_flows.keys())
        if names != self.power_names:
            self.power_names = names
            self._power_ring.clear()
            self.handles["power"].series = ({"label": "t [s]"}, *self._power_series())
        self._power_ring.append((float(t), [float(power_flows[n]) for n in names] or [0.0]))

    def show(self, h: dict) -> None:
        """Resend every plot from the history ``h`` (module docstring)."""
        t = np.asarray(h.get("t", ()), dtype=float)
        if len(t) < 2:
            return
        f_est = np.asarray(h["f_est"], float)
        f_true = np.asarray(h["f_true"], float)
        x = np.asarray(h["x"], float)
        x_d = np.asarray(h["x_d"], float)
        for i, axis in enumerate(AXES):
            self.between_ticks()
            self.handles[f"f{axis}"].data = (t, f_est[:, i], f_true[:, i])
        self.between_ticks()
        self.handles["position"].data = (t, *[c for i in range(3) for c in (x[:, i], x_d[:, i])])
        self.between_ticks()
        self.handles["contact"].data = (t, np.asarray(h["contact_force"], float)[:, 2])
        kf = np.asarray(h["kf_hat"], float) / self.kf_nominal
        self.between_ticks()
        self.handles["kf"].data = (t, *kf.T)
        self.between_ticks()
        power = h.get("power_flows")
        if isinstance(power, np.ndarray) and power.ndim == 2 and power.shape[1] == len(self.power_names):
            self.handles["power"].data = (t, *power.T)
        elif len(self._power_ring) >= 2:
            tp = np.array([r[0] for r in self._power_ring])
            pv = np.array([r[1] for r in self._power_ring])
            self.handles["power"].data = (tp, *pv.T)


__all__ = ["Plots"]
