"""Recorded runs (an experiment's ``log.npz`` or a dashboard recording) and
the arm's pose at logged joint angles: what replay and export read.

Contract.  :func:`load_log` accepts an ``.npz`` path or its bytes holding at
least ``t`` (N,) [s], strictly increasing, and ``q`` (N, 7) [rad]; every
other array must have N rows.  Anything else is refused with
:class:`~controller.errors.InvalidParameter` naming the field and what was
expected.  Field names are those of the loop's record and the experiments'
``LOG_FIELDS`` (README, "log.npz fields").

:class:`ArmKinematics` places the links with the control loop's own code
(``app.runtime.snapshot.LinkPoses``, which fills ``Snapshot.link_poses``)
on the plant's MuJoCo model posed at link angles ``q``; {E} is the model's
``tool_point`` site.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Mapping

import numpy as np

from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT, load_robot

#: Fields a log must have.
REQUIRED_FIELDS = ("t", "q")
#: Wrenches at {E}, world axes [N, N m] (N x 6), drawn as arrows and exported.
WRENCH_FIELDS = ("f_est", "f_true", "f_sensor", "f_human")


class ArmKinematics:
    """World poses [m] of the base link, the n links and {E} of ``robot`` (a
    name of ``controller.robot.ROBOTS`` or its description) at link angles ``q``.

    Raises:
        InvalidParameter: an unknown robot (the message lists the robots).
    """

    def __init__(self, robot=DEFAULT_ROBOT) -> None:
        import mujoco

        from app.plant import PlantParameters, build_plant_model, load_default_plant_parameters
        from app.runtime.snapshot import LinkPoses
        from controller.model import nominal_arm_model

        self.robot = robot = load_robot(robot)
        self._mj = mujoco
        params = (load_default_plant_parameters() if robot.name == DEFAULT_ROBOT
                  else PlantParameters.for_robot(robot))
        self.model = build_plant_model(params, {}, robot=robot)
        self.data = mujoco.MjData(self.model)
        self._qadr = np.array([self.model.joint(name).qposadr[0] for name in robot.joint_names])
        self._tool_site = self.model.site("tool_point").id
        # LinkPoses reads ``sim.plant.model``/``.data`` and ``sim.arm``: here the
        # plant is only its model, posed by mj_kinematics instead of a step.
        posed = SimpleNamespace(model=self.model, data=self.data)
        self._link_poses = LinkPoses(SimpleNamespace(plant=posed, arm=nominal_arm_model(robot=robot)))

    def poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n + 1, 4, 4) link poses (``Snapshot.link_poses`` order) and the 4x4 pose of {E}."""
        d = self.data
        d.qpos[self._qadr] = np.asarray(q, float)
        self._mj.mj_kinematics(self.model, d)
        tool = np.eye(4)
        tool[:3, :3] = d.site_xmat[self._tool_site].reshape(3, 3)
        tool[:3, 3] = d.site_xpos[self._tool_site]
        return np.array(self._link_poses()), tool


@dataclass(frozen=True)
class ReplayFrame:
    """One logged tick, with the attributes of a ``Snapshot`` that the scene draws."""

    t: float
    q: np.ndarray
    link_poses: np.ndarray
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    x_d: np.ndarray
    f_est: np.ndarray
    f_true: np.ndarray
    f_sensor: np.ndarray
    f_human: np.ndarray
    in_contact: bool
    obstacle_enabled: bool
    obstacle_height: float
    trajectory_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


@dataclass(frozen=True)
class RunLog:
    """A validated log: ``fields`` by name, N rows each (module docstring)."""

    name: str
    fields: Mapping[str, np.ndarray]
    #: The arm the log was made on (``controller.robot.ROBOTS``; "gen3" if the file names none).
    robot: str = "gen3"

    @property
    def t(self) -> np.ndarray:
        return self.fields["t"]

    def __len__(self) -> int:
        return len(self.fields["t"])

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def get(self, name: str, width: int) -> np.ndarray:
        """Field ``name`` as (N, width); zeros when the log lacks it."""
        value = self.fields.get(name)
        if value is None:
            return np.zeros((len(self), width))
        return np.asarray(value, float).reshape(len(self), -1)[:, :width]

    def index_at(self, time: float) -> int:
        """The last tick at or before ``time`` [s] (to 1 ns; clamped to the log)."""
        i = int(np.searchsorted(self.t, float(time) + 1e-9, side="right")) - 1  # 1 ns: typed times
        return min(max(i, 0), len(self) - 1)

    def controller_at(self, i: int) -> str | None:
        """The control law that ran at tick ``i`` (the ``controller`` field), or
        None if the log does not say (logs made before it was recorded)."""
        c = self.fields.get("controller")
        if c is None:
            return None
        from app.choices import CONTROLLER_NAMES

        k = int(np.asarray(c, float).reshape(-1)[i])
        if not 0 <= k < len(CONTROLLER_NAMES):
            raise InvalidParameter(f"log {self.name}: controller index {k} at tick {i} is not one "
                                   f"of 0..{len(CONTROLLER_NAMES) - 1} ({', '.join(CONTROLLER_NAMES)})")
        return CONTROLLER_NAMES[k]

    @property
    def controller_names(self) -> tuple[str, ...]:
        """Every control law in the log, in the order they ran (() if not recorded)."""
        c = self.fields.get("controller")
        if c is None:
            return ()
        codes = np.asarray(c, float).reshape(-1)
        starts = np.flatnonzero(np.r_[True, codes[1:] != codes[:-1]])
        return tuple(dict.fromkeys(self.controller_at(int(i)) for i in starts))

    @property
    def contact(self) -> np.ndarray:
        c = self.fields.get("contact")
        return np.zeros(len(self), bool) if c is None else np.asarray(c).reshape(-1).astype(bool)

    @property
    def obstacle_height(self) -> float | None:
        """The obstacle's top [m]: logged as ``obstacle_height``, else where the
        tool touched it (the highest tool z while in contact: the penalty
        contact lets a pressing tool sink a few mm), else None."""
        h = self.fields.get("obstacle_height")
        if h is not None:
            return float(np.asarray(h, float).reshape(-1)[-1])
        contact = self.contact
        if contact.any() and "x" in self.fields:
            return float(np.max(self.get("x", 3)[contact, 2]))
        return None

    def frame(self, i: int, kinematics: ArmKinematics) -> ReplayFrame:
        """Tick ``i`` as the scene draws it (links from ``q`` by ``kinematics``)."""
        q = self.get("q", kinematics.robot.n_joints)[i]
        links, tool = kinematics.poses(q)
        x = self.fields.get("x")
        height = self.obstacle_height
        return ReplayFrame(
            t=float(self.t[i]), q=q, link_poses=links,
            tool_position=tool[:3, 3] if x is None else np.asarray(x[i], float),
            tool_rotation=tool[:3, :3],
            x_d=self.get("x_d", 3)[i] if "x_d" in self.fields else np.full(3, np.nan),
            **{name: self.get(name, 6)[i] for name in WRENCH_FIELDS},
            in_contact=bool(self.contact[i]),
            obstacle_enabled=height is not None,
            obstacle_height=float("nan") if height is None else height,
        )

    def history(self, i: int, seconds: float, every: int = 10) -> dict[str, np.ndarray]:
        """The ``seconds`` before tick ``i``, every ``every``-th tick, with the
        fields of ``ControlLoop.history`` (``plots.Plots.show``).  Without a
        logged ``contact_force`` it is the external force less the human's
        during contact; without ``kf_hat`` the plot is empty (NaN)."""
        first = self.index_at(self.t[i] - seconds)
        rows = np.arange(first, i + 1)[::-1][::every][::-1]
        h = {"t": self.t[rows]}
        for name in ("f_est", "f_true"):
            h[name] = self.get(name, 6)[rows]
        for name in ("x", "x_d"):
            h[name] = self.get(name, 3)[rows]
        if "contact_force" in self.fields:
            h["contact_force"] = self.get("contact_force", 3)[rows]
        else:
            external = self.get("f_true", 3) - self.get("f_human", 3)
            h["contact_force"] = external[rows] * self.contact[rows, None]
        n = np.asarray(self.fields["q"]).shape[1]
        h["kf_hat"] = (self.get("kf_hat", n)[rows] if "kf_hat" in self.fields
                       else np.full((len(rows), n), np.nan))
        return h


def load_log(source: str | os.PathLike | bytes, name: str | None = None) -> RunLog:
    """Read and check a log (module docstring).

    Args:
        source: a path to an ``.npz`` file, or its content.
        name: what to call it (default: the file name).
    """
    label = name or (os.path.basename(str(source)) if not isinstance(source, bytes) else "upload")
    try:
        with np.load(io.BytesIO(source) if isinstance(source, bytes) else source,
                     allow_pickle=False) as npz:
            fields = {k: np.asarray(npz[k]) for k in npz.files}
    except FileNotFoundError:
        raise InvalidParameter(f"log {label}: no such file") from None
    except Exception as exc:  # not a zip, not npz, pickled objects, ...
        raise InvalidParameter(f"log {label} is not a readable .npz file ({exc})") from None
    missing = [k for k in REQUIRED_FIELDS if k not in fields]
    if missing:
        raise InvalidParameter(f"log {label} lacks {missing}; a log needs {list(REQUIRED_FIELDS)} "
                               f"(it has {sorted(fields)})")
    t = fields["t"]
    if t.ndim != 1 or len(t) < 1 or t.dtype.kind not in "iuf" or not np.all(np.isfinite(t)):
        raise InvalidParameter(f"log {label}: t must be a finite 1-D array of times [s], "
                               f"got shape {t.shape}")
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise InvalidParameter(f"log {label}: t must be strictly increasing")
    n = len(t)
    # The arm the log was made on (logs written before robots were named: the Gen3).
    robot = fields.pop("robot", np.asarray("gen3"))
    from controller.robot import load_robot

    if robot.ndim != 0 or robot.dtype.kind != "U":
        raise InvalidParameter(f"log {label}: robot must be a robot's name, got {robot!r}")
    n_joints = load_robot(str(robot)).n_joints
    q = fields["q"]
    if q.shape != (n, n_joints) or not np.all(np.isfinite(q)):
        raise InvalidParameter(f"log {label}: q must be finite with shape ({n}, {n_joints}), "
                               f"got {q.shape}")
    for key, value in fields.items():
        if key != "obstacle_height" and (value.ndim == 0 or len(value) != n):
            raise InvalidParameter(f"log {label}: field {key!r} has shape {value.shape}; "
                                   f"every field needs {n} rows, one per tick")
    return RunLog(name=label, fields=fields, robot=str(robot))


__all__ = ["ArmKinematics", "REQUIRED_FIELDS", "ReplayFrame", "RunLog", "WRENCH_FIELDS", "load_log"]
