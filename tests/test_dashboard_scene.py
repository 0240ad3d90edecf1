"""The scene of any arm: its link frames, its meshes, and a default camera
that frames the whole arm as drawn with the tool near the picture's centre.

Each robot is posed at its home by the loop's own kinematics
(``ArmKinematics``); the camera is the one a real viser server hands to
browsers (``initial_camera``), and what it shows is measured on every mesh
vertex, not on the points the framing was computed from.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from app.dashboard.meshes import anchor_links, load_visuals
from app.dashboard.scene import SceneView, view_angles
from app.runtime.recording import ArmKinematics
from controller.robot import load_robot

#: viser's (three.js's) vertical field of view [rad].
FOV = np.deg2rad(75.0)


def home_view(robot):
    """A view of ``robot`` at its home (what a snapshot gives the scene)."""
    links, tool = ArmKinematics(robot).poses(load_robot(robot).home)
    return SimpleNamespace(link_poses=links, tool_position=tool[:3, 3], tool_rotation=tool[:3, :3])


def world_vertices(robot, links) -> np.ndarray:
    anchors = anchor_links(robot)
    parts = []
    for mesh in load_visuals(robot):
        T = links[anchors.index(mesh.anchor)]
        parts.append(mesh.vertices.astype(float) @ T[:3, :3].T + T[:3, 3])
    return np.vstack(parts)


@pytest.fixture(scope="module")
def server():
    import viser

    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


@pytest.mark.parametrize("robot", ["fr3", "ur5", "gen3"])
def test_the_default_camera_shows_every_vertex_of_the_arm_with_the_tool_near_the_centre(server, robot):
    view = home_view(robot)
    scene = SceneView(server, view, robot=robot)
    camera = server.initial_camera
    assert camera.fov == pytest.approx(FOV, rel=1e-3)
    position, look_at = np.asarray(camera.position), np.asarray(camera.look_at)
    vertices = world_vertices(robot, view.link_poses)
    angles = view_angles(position, look_at, vertices)
    assert np.abs(angles).max() < FOV / 2, "every mesh vertex is in the picture"
    h, v = angles.T
    # Not lost in the distance: the farthest vertex from the view axis is
    # out beyond 60 % of the half field of view, and the arm spans almost
    # half the picture (the tool is kept central, so the arm sits off-centre).
    assert np.abs(angles).max() > 0.6 * FOV / 2
    assert max(np.ptp(v), np.ptp(h)) > 0.4 * FOV, (np.ptp(h), np.ptp(v))
    tool = view_angles(position, look_at, view.tool_position)[0]
    assert np.abs(tool).max() < 0.25 * FOV, "the tool (and its gizmo) near the centre"
    assert tuple(scene.frames) == anchor_links(robot)


def test_each_arm_is_framed_on_its_own_reach(server):
    # The UR5's home reaches other points than the FR3's: the framing follows
    # each arm's drawn extent, not one robot's fixed view.
    cameras = {}
    for robot in ("fr3", "ur5"):
        SceneView(server, home_view(robot), robot=robot, meshes=True)
        cameras[robot] = (np.asarray(server.initial_camera.position),
                          np.asarray(server.initial_camera.look_at))
    assert np.linalg.norm(cameras["fr3"][0] - cameras["ur5"][0]) > 0.01


def test_draw_moves_one_frame_per_published_link_of_a_six_joint_arm(server):
    view = home_view("ur5")
    scene = SceneView(server, view, robot="ur5", meshes=False)
    q = load_robot("ur5").home + 0.3
    links, tool = ArmKinematics("ur5").poses(q)
    frame = SimpleNamespace(
        link_poses=links, tool_position=tool[:3, 3], tool_rotation=tool[:3, :3],
        x_d=tool[:3, 3], trajectory_points=np.zeros((0, 3)),
        **{k: np.zeros(6) for k in ("f_est", "f_true", "f_sensor", "f_human")},
        in_contact=False, obstacle_enabled=False, obstacle_height=float("nan"))
    scene.draw(frame)
    assert len(scene.frames) == 7
    for name, T in zip(anchor_links("ur5"), links):
        np.testing.assert_allclose(scene.frames[name].position, T[:3, 3], atol=1e-9)
    np.testing.assert_allclose(scene.tool_frame.position, tool[:3, 3], atol=1e-9)
