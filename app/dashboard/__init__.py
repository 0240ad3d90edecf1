"""The viser dashboard: the arm live, wrench arrows, drag, admittance controls, plots.

Modules, one concern each: ``server`` (lifecycle, publisher thread,
``serve()``), ``hosting`` (address, URL, network exposure), ``access`` (the
token beyond loopback, the replay folder, the upload limit), ``scene``
(meshes on link frames, tool, x_d, obstacle, arrows), ``meshes`` (any
arm's visual meshes, from its URDF), ``drag`` (the gizmo), ``controls`` and ``admittance_panel``
(the folders and their setters), ``widgets`` (accepted values, refusal),
``parameters`` and ``presets`` (what the admittance widgets set), ``plots``,
``status``, ``styles`` (colours, arrows, legend), ``replay`` (timeline
playback, ``vdc-lab replay``; ``overlay``, a second log on the same axes),
``push_panel`` (scripted pushes), ``plot_export`` (CSV, PNG) and ``_viser_guard``, the only module that
touches viser's internals. The recorded runs' format is
``app.runtime.recording``.
"""

from ._viser_guard import SUPPORTED_VISER, UnsupportedViser, check_viser_version
from .parameters import (ORIENTATION_LABELS, PARAMETER_SPECS, ParameterSpec, lambda_markdown,
                         parameter_value, with_parameter)
from .presets import PRESETS_PATH, Preset, load_presets
from .hosting import is_public_host, warn_if_public
from .access import AccessPolicy, access_policy, is_loopback_host
from .server import Dashboard, dashboard_loop_config, serve
from .styles import ARROW_OFFSET, ARROW_STYLE, DEFAULT_ARROW_SCALE, legend_markdown

__all__ = [
    "AccessPolicy", "access_policy", "is_loopback_host",
    "ARROW_OFFSET", "ARROW_STYLE", "DEFAULT_ARROW_SCALE", "Dashboard", "ORIENTATION_LABELS",
    "PARAMETER_SPECS", "PRESETS_PATH", "ParameterSpec", "Preset", "SUPPORTED_VISER",
    "UnsupportedViser", "check_viser_version", "dashboard_loop_config",
    "is_public_host", "lambda_markdown", "legend_markdown", "load_presets", "parameter_value",
    "serve", "warn_if_public", "with_parameter",
]
