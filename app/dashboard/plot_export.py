"""Plots out: what a uPlot panel shows, as CSV and as a PNG drawn with matplotlib (Agg).

Contract.  Both read only the handle's public properties (``data``,
``series``, ``title``, ``axes``): the CSV has one column per series, headed by
its label (the first is the x axis, e.g. ``t [s]``), and one row per point,
the values exactly as sent to the browser; the PNG draws the same series with
their colours and dashes.  :func:`build_export_folder` builds the "Export a
plot" folder: pick a panel by title, download it as CSV or PNG.
"""

from __future__ import annotations

import csv
import io
import re
import time
from typing import Callable

import numpy as np

from controller.errors import InvalidParameter, VdcError
from controller.validation import choice


def plot_columns(handle) -> tuple[list[str], list[np.ndarray]]:
    """(labels, columns) of a uPlot handle: x first, then each series."""
    data = [np.asarray(d, dtype=float) for d in handle.data]
    series = list(handle.series)
    if len(series) != len(data):
        raise InvalidParameter(f"plot {handle.title!r} has {len(series)} series for {len(data)} arrays")
    labels = [str(s.get("label", f"series {i}")) for i, s in enumerate(series)]
    return labels, data


def plot_csv(handle) -> str:
    """The plot's data as CSV text (module docstring); floats in ``repr`` precision."""
    labels, data = plot_columns(handle)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(labels)
    writer.writerows(zip(*(col.tolist() for col in data)))
    return out.getvalue()


_RGB = re.compile(r"rgba?\(\s*([\d.]+)\s*,\s*([\d.]+)\s*,\s*([\d.]+)")


def _colour(stroke):
    """A CSS ``rgb(r, g, b)`` or ``#rrggbb`` as matplotlib takes it (None: its own)."""
    if not isinstance(stroke, str):
        return None
    m = _RGB.match(stroke.strip())
    if m:
        return tuple(float(v) / 255.0 for v in m.groups())
    return stroke if stroke.startswith("#") else None


def plot_png(handle, dpi: int = 120) -> bytes:
    """The plot drawn by matplotlib (Agg, no display) as PNG bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    labels, data = plot_columns(handle)
    fig = Figure(figsize=(7.0, 3.5), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for spec, label, y in zip(list(handle.series)[1:], labels[1:], data[1:]):
        dash = spec.get("dash")
        ax.plot(data[0], y, label=label, color=_colour(spec.get("stroke")),
                linewidth=float(spec.get("width", 1.5)),
                dashes=tuple(dash) if dash else (None, None))
    axes = list(handle.axes or ())
    ax.set_xlabel(str(axes[0].get("label", labels[0])) if axes else labels[0])
    if len(axes) > 1 and axes[1].get("label"):
        ax.set_ylabel(str(axes[1]["label"]))
    ax.set_title(str(handle.title or ""))
    ax.grid(True, alpha=0.3)
    if len(labels) > 1:
        ax.legend(fontsize="small")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def export_file(handle, fmt: str) -> tuple[str, bytes]:
    """A file name and the bytes of the plot as ``fmt`` ("csv" or "png")."""
    fmt = choice(fmt, "export format", ("csv", "png"))
    slug = re.sub(r"[^A-Za-z0-9]+", "-", str(handle.title or "plot")).strip("-").lower()
    name = f"vdc-lab-{slug}-{time.strftime('%Y%m%d-%H%M%S')}.{fmt}"
    return name, plot_csv(handle).encode() if fmt == "csv" else plot_png(handle)


def build_export_folder(gui, plots: Callable[[], dict[str, object]], widgets) -> None:
    """The "Export a plot" folder in the current GUI container.

    Args:
        plots: returns the exportable uPlot handles by title (called on each
            click: panels added later, such as the replay overlay, are listed).
        widgets: ``Widgets`` (refusals are reported through it).
    """
    titles = tuple(plots()) or ("(none)",)
    with gui.add_folder("Export a plot", expand_by_default=False):
        pick = gui.add_dropdown("Plot", titles, initial_value=titles[0])

        def download(event, fmt: str) -> None:
            # Plain def: matplotlib runs in viser's thread pool, not its event loop.
            handles = plots()
            pick.options = tuple(handles) or ("(none)",)
            try:
                handle = handles.get(pick.value)
                if handle is None:
                    raise InvalidParameter(f"no plot called {pick.value!r}; valid: {', '.join(handles)}")
                name, data = export_file(handle, fmt)
            except VdcError as exc:
                widgets.refuse(event.client, "Export refused", str(exc))
                return
            if event.client is not None:
                event.client.send_file_download(name, data, save_immediately=True)

        gui.add_button("Download CSV").on_click(lambda event: download(event, "csv"))
        gui.add_button("Download PNG").on_click(lambda event: download(event, "png"))


__all__ = ["build_export_folder", "export_file", "plot_columns", "plot_csv", "plot_png"]
