"""The 3-D scene: the arm's meshes on its link frames, the tool frame, x_d,
the trajectory, the obstacle and the wrench arrows at {E}.

Contract: :class:`SceneView` draws *views*, objects with the attributes of
:class:`app.runtime.loop.Snapshot` that a scene needs (``link_poses``,
``tool_position``, ``tool_rotation``, ``x_d``, ``trajectory_points``,
``f_est``, ``f_true``, ``f_sensor``, ``f_human``, ``in_contact``,
``obstacle_enabled``, ``obstacle_height``): a live snapshot or a frame of a
replayed log, drawn by the same code.  Link rotations become quaternions
with ``viser.transforms.SO3``.  The arm is any robot of ``controller.robot``
(its meshes and link frames from ``app.dashboard.meshes``); the default
camera frames the whole arm as drawn (:func:`reach_points`).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from viser.transforms import SO3

from app.plant import OBSTACLE_CENTER_XY, OBSTACLE_HALF_SIZE

from controller.robot import DEFAULT_ROBOT, load_robot

from .meshes import anchor_links, load_visuals
from .styles import (ARROW_FIELDS, ARROW_STYLE, DEFAULT_ARROW_SCALE, OBSTACLE_COLOR,
                     OBSTACLE_CONTACT_COLOR, XD_COLOR, arrow_points)

#: The default view looks from the front right and above, along this direction.
CAMERA_DIRECTION = (1.0, -0.85, 0.6)


def view_angles(position: np.ndarray, look_at: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N, 2) horizontal and vertical angles [rad] of ``points`` off the view
    axis of a camera at ``position`` looking at ``look_at`` (z up)."""
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    v = np.asarray(points, float).reshape(-1, 3) - position
    depth = v @ forward
    return np.stack([np.arctan2(v @ right, depth), np.arctan2(v @ up, depth)], axis=1)


def framing_camera(points: np.ndarray, tool: np.ndarray, fov: float,
                   direction=CAMERA_DIRECTION, fill: float = 0.8) -> tuple[np.ndarray, np.ndarray]:
    """Camera (position, look_at) [m] that frames ``points`` (the arm as drawn,
    :func:`reach_points`) and the tool point ``tool``, with the tool near the picture's centre.

    The look-at point is midway between the arm's bounding-box centre and the
    tool; the camera stands back along ``direction`` until every point is
    within ``fill`` of the half field of view ``fov`` / 2 [rad] (vertical and,
    as the control panel covers part of the width, horizontal alike), which
    leaves room around the points.
    """
    pts = np.vstack([np.asarray(points, float).reshape(-1, 3), np.asarray(tool, float)])
    center = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    look_at = 0.5 * (center + np.asarray(tool, float))
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    limit = fill * fov / 2.0
    near, far = 1e-3, 100.0
    for _ in range(60):  # bisection on the distance: the widest angle falls with it
        mid = 0.5 * (near + far)
        if np.abs(view_angles(look_at + mid * d, look_at, pts)).max() > limit:
            near = mid
        else:
            far = mid
    return look_at + far * d, look_at


def reach_points(link_poses, meshes=()) -> np.ndarray:
    """(K, 3) world points [m] the camera must show: the link origins of
    ``link_poses`` ((n + 1) 4x4, ``Snapshot.link_poses`` order) and the
    corners of each anchor's mesh bounding box there (``meshes``: pairs of
    an index into ``link_poses`` and a :class:`~app.dashboard.meshes.VisualMesh`
    in that frame), so a long link or a large tool stays in view."""
    poses = np.asarray(link_poses, float)
    points = [poses[:, :3, 3]]
    for index, (low, high) in _anchor_boxes(meshes).items():
        corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                            for z in (low[2], high[2])])
        T = poses[index]
        points.append(corners @ T[:3, :3].T + T[:3, 3])
    return np.vstack(points)


def _anchor_boxes(meshes) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Anchor index -> (lower, upper) corner [m] of its meshes, in its frame."""
    boxes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for index, mesh in meshes:
        low, high = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        if index in boxes:
            low, high = np.minimum(low, boxes[index][0]), np.maximum(high, boxes[index][1])
        boxes[index] = (low, high)
    return boxes


def _no_wait() -> None:
    return None


class SceneView:
    """The scene nodes of one viser server and the code that moves them.

    Args:
        server: a started ``viser.ViserServer``.
        home: a view (module docstring) the default camera frames (None: the
            loop's start pose).
        robot: the arm drawn (a name of ``controller.robot.ROBOTS`` or its
            description); the views' ``link_poses`` are its (n + 1) frames.
        meshes: load the arm's meshes (False: frames only, for quick tests).
        between_ticks: called between pieces of work (the control loop's
            ``wait_between_ticks``; see ``app.runtime.loop``).
    """

    def __init__(self, server, home=None, *, robot=DEFAULT_ROBOT, meshes: bool = True,
                 between_ticks: Callable[[], None] = _no_wait) -> None:
        self.server = server
        self.robot = load_robot(robot)
        #: The frames of the views' ``link_poses``, in that order.
        self.anchors = anchor_links(self.robot)
        #: (anchor index, mesh) of every mesh drawn.
        self.meshes: tuple = ()
        self.between_ticks = between_ticks
        self.arrow_scale = DEFAULT_ARROW_SCALE
        self.show = {"sensor": False, "human": True}
        self.frames: dict[str, object] = {}
        self.arrows: dict[str, object] = {}
        self._base_stale = True  # viser replays the last pose to later clients
        self._trajectory_key = None
        self._build(meshes)
        if home is not None:
            self.frame_camera(home)

    def frame_camera(self, view) -> None:
        """Make the default camera frame the arm and the tool of ``view``
        (browsers that connect later start there; "Reset view" returns there)."""
        camera = self.server.initial_camera
        points = reach_points(view.link_poses, self.meshes)
        position, look_at = framing_camera(points, view.tool_position, camera.fov)
        camera.position = tuple(position)
        camera.look_at = tuple(look_at)
        camera.up = (0.0, 0.0, 1.0)

    def _build(self, meshes: bool) -> None:
        server = self.server
        scene = server.scene
        scene.set_up_direction("+z")
        # Shadow maps render the scene again per light: on a software-WebGL
        # browser (no GPU) that competes with the 1 kHz thread for the CPU.
        scene.configure_default_lights(cast_shadow=False)
        scene.add_grid("/floor", width=2.0, height=2.0, cell_size=0.1, section_size=0.5,
                       plane_color=(235, 235, 235), plane_opacity=0.6)
        for name in self.anchors:
            self.frames[name] = scene.add_frame(f"/robot/{name}", show_axes=False)
        if meshes:
            self.meshes = tuple((self.anchors.index(m.anchor), m) for m in load_visuals(self.robot))
            for _, mesh in self.meshes:
                scene.add_mesh_simple(
                    f"/robot/{mesh.anchor}/{mesh.name}", mesh.vertices, mesh.faces,
                    color=tuple(int(round(255 * c)) for c in mesh.color), flat_shading=False)
        self.tool_frame = scene.add_frame("/tool", axes_length=0.04, axes_radius=0.002,
                                          origin_radius=0.005)
        self.xd_marker = scene.add_icosphere("/x_d", radius=0.012, color=XD_COLOR)
        self.trajectory = scene.add_line_segments(
            "/trajectory", np.zeros((1, 2, 3)), colors=XD_COLOR, thickness=0.004, visible=False)
        # The obstacle is the plane z = obstacle_height touched by {E}; drawn as
        # the plant's visual slab (app.plant), top face at that height.
        self._obstacle_center = np.asarray(OBSTACLE_CENTER_XY, float)
        self._obstacle_size = 2.0 * np.asarray(OBSTACLE_HALF_SIZE, float)
        self.obstacle = scene.add_box(
            "/obstacle", color=OBSTACLE_COLOR, dimensions=tuple(self._obstacle_size),
            opacity=0.4, position=(*self._obstacle_center, 0.0), visible=False)
        for key, (rgb, _) in ARROW_STYLE.items():
            self.arrows[key] = scene.add_arrows(
                f"/arrows/{key}", points=np.zeros((1, 2, 3)), colors=rgb,
                shaft_radius=0.005, head_radius=0.013, head_length=0.03, visible=False)

    def draw(self, view, inside_atomic: Callable[[np.ndarray], None] | None = None) -> None:
        """Move every node to ``view`` (module docstring).

        ``inside_atomic(tool_position)`` runs within the same atomic group
        (the drag gizmo follows the tool there).
        """
        poses = np.asarray(view.link_poses, dtype=float)
        wxyz = SO3.from_matrix(poses[:, :3, :3]).wxyz
        p = np.asarray(view.tool_position, dtype=float)
        x_d = np.asarray(view.x_d, dtype=float)
        arrows = {}
        for key, attr in ARROW_FIELDS.items():
            points, ok = arrow_points(key, np.asarray(getattr(view, attr), float)[:3], p,
                                      self.arrow_scale)
            arrows[key] = (points, ok and self.show.get(key, True))
        # One atomic group (the browser applies it at once), built in pieces
        # of ~0.1-0.2 ms between control ticks: waiting inside only delays
        # the send.  The base never moves: its pose is sent on redraws only.
        redraw, self._base_stale = self._base_stale, False
        with self.server.atomic():
            for i, name in enumerate(self.anchors):
                if i == 0 and not redraw:
                    continue
                if i % 2 == 1:
                    self.between_ticks()
                frame = self.frames[name]
                frame.wxyz = wxyz[i]
                frame.position = poses[i, :3, 3]
            self.between_ticks()
            self.tool_frame.wxyz = SO3.from_matrix(np.asarray(view.tool_rotation, float)).wxyz
            self.tool_frame.position = p
            if np.all(np.isfinite(x_d)):
                self.xd_marker.position = x_d
            self.between_ticks()
            for key, (points, visible) in arrows.items():
                handle = self.arrows[key]
                if visible:
                    handle.points = points
                if handle.visible != visible:
                    handle.visible = visible
            if inside_atomic is not None:
                inside_atomic(p)
        self.between_ticks()
        self._draw_trajectory(view)
        self._draw_obstacle(view)

    @property
    def stale(self) -> bool:
        """Something changed that the next :meth:`draw` must send even for the same view."""
        return self._base_stale

    def redraw_all(self) -> None:
        """Send every node again on the next :meth:`draw` (the base included)."""
        self._base_stale = True
        self._trajectory_key = None

    def _draw_trajectory(self, view) -> None:
        pts = np.asarray(view.trajectory_points, dtype=float).reshape(-1, 3)
        key = (pts.shape, float(pts.sum()) if pts.size else 0.0)
        if key == self._trajectory_key:
            return
        self._trajectory_key = key
        if len(pts) >= 2 and np.all(np.isfinite(pts)):
            self.trajectory.points = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)
            self.trajectory.visible = True
        else:
            self.trajectory.visible = False

    def _draw_obstacle(self, view) -> None:
        h = float(view.obstacle_height)
        visible = bool(view.obstacle_enabled) and math.isfinite(h)
        if visible:
            position = (*self._obstacle_center, h - self._obstacle_size[2] / 2.0)
            if not np.allclose(self.obstacle.position, position):
                self.obstacle.position = position
            color = OBSTACLE_CONTACT_COLOR if view.in_contact else OBSTACLE_COLOR
            if tuple(self.obstacle.color) != color:
                self.obstacle.color = color
        if self.obstacle.visible != visible:
            self.obstacle.visible = visible


__all__ = ["CAMERA_DIRECTION", "SceneView", "framing_camera", "reach_points", "view_angles"]
