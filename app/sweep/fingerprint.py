"""What a sweep's results depend on, as one hash: resume only what this code made.

A results file (``runs.jsonl``) starts with a header line holding the
fingerprint of the code and data its runs came from, and of the versions of
the packages that compute them (another MuJoCo steps the plant differently).
Resuming a file made by other code (a changed gain default, plant file,
controller or physics engine) would mix two controllers in one map, so
``runner.run_tasks`` refuses it instead. The fingerprint is of one arm: its
name and its description (``assets/robots/NAME.json``) are hashed too, so the
results of another arm are refused as well.
"""

from __future__ import annotations

import hashlib
import platform
from importlib import metadata
from pathlib import Path

from controller.robot import DEFAULT_ROBOT, ROBOTS
from controller.validation import choice

from app.paths import ASSETS_DIR

_ROOT = Path(__file__).resolve().parents[2]  # the folder holding app/ and controller/
#: Sources whose change changes a run (the controller, the plant, the
#: simulation that wires them, the experiments, the sweep's own code and the
#: comparison's tasks).
_SOURCES = ("controller", "app/plant", "app/simulation.py", "app/rendering.py",
            "app/observer_model.py", "app/trajectory.py", "app/experiments", "app/sweep",
            "app/bench.py", "app/compare/_tasks.py")
#: Data the runs read. Not the envelope files: the sweep writes them.
_ASSETS = ("plant.json", "plant_ideal.json", "observer_model.json", "observer_model_ideal.json",
           "presets.json")

#: Distributions whose version changes a run's numbers (physics, dynamics, kernels, filters).
_PACKAGES = ("mujoco", "pin", "numpy", "scipy", "numba")


def package_versions() -> dict[str, str]:
    """Python's and each of ``_PACKAGES``' version ("absent" if not installed)."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def _files() -> list[Path]:
    out = []
    for name in _SOURCES:
        path = _ROOT / name
        out += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    return out + [ASSETS_DIR / name for name in _ASSETS]


def code_fingerprint(robot: str = DEFAULT_ROBOT) -> str:
    """SHA-256 (hex, first 16 digits) over the sources and data of ``_SOURCES``,
    ``_ASSETS``, the ``package_versions`` and ``robot``'s name and description."""
    robot = choice(robot, "robot", ROBOTS)
    digest = hashlib.sha256()
    digest.update(f"robot={robot}\n".encode())
    for name, version in sorted(package_versions().items()):
        digest.update(f"{name}=={version}\n".encode())
    for path in _files() + [ASSETS_DIR / "robots" / f"{robot}.json"]:
        if path.is_file():
            digest.update(str(path.relative_to(_ROOT) if path.is_relative_to(_ROOT) else path.name).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


__all__ = ["code_fingerprint", "package_versions"]
