"""Plots out: a dashboard plot panel exported as CSV holds exactly the plotted data; the PNG is drawn."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from app.dashboard import Dashboard
from app.dashboard.plot_export import export_file, plot_csv, plot_png
from app.runtime.loop import ControlLoop
from controller.errors import InvalidParameter


@pytest.fixture(scope="module")
def dash():
    loop = ControlLoop()
    dash = Dashboard(loop, port=0, meshes=False)
    dash.start()
    loop.run_ticks(300)
    loop.set_drag_target(loop.snapshot().tool_position + [0.0, 0.04, 0.0])
    loop.run_ticks(500)
    dash.update_plots()
    yield dash
    dash.stop()


@pytest.mark.parametrize("title, column", [("Tool position vs desired", 3),  # y
                                           ("Force y: estimated vs true", 2)])  # f_y true
def test_a_plot_exported_as_csv_has_its_series_labels_as_columns_and_its_plotted_values(dash, title,
                                                                                         column):
    handle = dash.exportable_plots()[title]
    name, data = export_file(handle, "csv")
    assert name.endswith(".csv") and "vdc-lab-" in name
    rows = list(csv.reader(io.StringIO(data.decode())))
    assert rows[0] == [s["label"] for s in handle.series]
    values = np.array(rows[1:], dtype=float)
    assert values.shape == (len(handle.data[0]), len(handle.data)) and len(values) > 50
    for exported, plotted in zip(values.T, handle.data):
        np.testing.assert_array_equal(exported, plotted)  # repr precision: exact
    assert np.ptp(values[:, column]) > 0.005  # the pull shows: real data, not the start zeros


def test_a_plot_exported_as_png_is_an_image_with_its_curves(dash, tmp_path):
    from PIL import Image

    handle = dash.exportable_plots()["Tool position vs desired"]
    name, data = export_file(handle, "png")
    path = tmp_path / name
    path.write_bytes(data)
    image = np.asarray(Image.open(path).convert("RGB"))
    assert image.shape[0] > 300 and image.shape[1] > 600
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # drawn, not blank
    assert plot_png(handle)[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_plot_panel_of_the_dashboard_is_exportable_and_a_bad_format_is_refused(dash):
    titles = set(dash.exportable_plots())
    assert {h.title for h in dash.plots.handles.values()} <= titles
    assert {"Push: measured vs desired motion", "Replay overlay: A vs B"} <= titles
    for handle in dash.exportable_plots().values():
        assert plot_csv(handle).count("\n") == len(handle.data[0]) + 1
    with pytest.raises(InvalidParameter, match="export format must be one of 'csv', 'png'"):
        export_file(handle, "pdf")
