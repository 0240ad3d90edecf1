"""Colours, arrow geometry and the legend: how the dashboard draws things.

Contract: pure functions and constants, no viser.  Every colour is RGB
0-255; none of the arrow colours is a frame-axis colour (red, green, blue)
or the x_d yellow, so that nothing on screen can be read two ways.
"""

from __future__ import annotations

import math

import numpy as np

#: Arrow colours (RGB 0-255) and their legend names, keyed like the wrenches at {E}.
ARROW_STYLE = {
    "est": ((245, 130, 0), "estimated force (observer)"),
    "true": ((175, 40, 200), "true force (ground truth)"),
    "sensor": ((0, 170, 170), "F/T sensor"),
    "human": ((70, 70, 70), "human (drag spring)"),
}
#: The snapshot (and log) field each arrow shows.
ARROW_FIELDS = {"est": "f_est", "true": "f_true", "sensor": "f_sensor", "human": "f_human"}
#: Default arrow scale [m/N]: 1 cm per newton.
DEFAULT_ARROW_SCALE = 0.01
#: Shorter arrows [m] are hidden (they have no direction to draw).
MIN_ARROW_LENGTH = 0.002
#: Sideways shift [m] of the arrows at {E} (see :func:`arrow_side`): estimate
#: and truth side by side instead of one hiding the other.
ARROW_OFFSET = {"est": 0.006, "true": -0.006, "sensor": 0.018, "human": 0.0}
XD_COLOR = (240, 200, 0)
OBSTACLE_COLOR = (150, 120, 90)
OBSTACLE_CONTACT_COLOR = (220, 80, 70)
AXIS_COLORS = ("rgb(215,50,40)", "rgb(40,160,60)", "rgb(40,90,220)")
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
           "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")


def css_rgb(rgb: tuple[int, int, int]) -> str:
    """``rgb(r,g,b)`` for uPlot strokes."""
    return "rgb({},{},{})".format(*rgb)


def arrow_side(f: np.ndarray) -> np.ndarray:
    """A unit vector across ``f``: horizontal where possible (world x for vertical forces)."""
    s = np.array([f[1], -f[0], 0.0])  # f x z_world
    n = math.hypot(s[0], s[1])
    if n < 1e-6 * (abs(f[2]) + 1e-12):
        return np.array([1.0, 0.0, 0.0])
    return s / n


def arrow_points(key: str, f: np.ndarray, tool: np.ndarray, scale: float) -> tuple[np.ndarray, bool]:
    """The (1, 2, 3) tail-head points of the arrow ``key`` for force ``f`` [N]
    at the tool point ``tool`` [m], and whether it is long enough to draw.

    The head touches {E}: the force acts on the tool there (a contact from
    below stays visible under the gripper, a pull trails the tool).
    """
    head = tool + ARROW_OFFSET.get(key, 0.0) * arrow_side(f)
    tail = head - scale * f
    ok = bool(np.all(np.isfinite(tail))) and float(np.linalg.norm(tail - head)) > MIN_ARROW_LENGTH
    return np.stack([tail, head])[None].astype(np.float32), ok


def _swatch(rgb: tuple[int, int, int]) -> str:
    return (
        '<span style="display:inline-block;width:0.8em;height:0.8em;border-radius:2px;'
        f'vertical-align:middle;background:rgb{tuple(rgb)}"></span>'
    )


def legend_markdown(scale: float) -> str:
    """Arrow legend with coloured swatches and the stated scale [m/N]."""
    lines = [f"{_swatch(rgb)} {text}  " for rgb, text in ARROW_STYLE.values()]
    lines.append("Forces on the tool; the arrow heads are at the tool point {E} "
                 f"(side by side, 6 mm apart). Scale: **{scale * 100:g} cm per N**.")
    return "\n".join(lines)


__all__ = ["ARROW_FIELDS", "ARROW_OFFSET", "ARROW_STYLE", "DEFAULT_ARROW_SCALE", "MIN_ARROW_LENGTH",
           "arrow_points", "arrow_side", "css_rgb", "legend_markdown"]
