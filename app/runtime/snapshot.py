"""The read-only picture of the loop that UI threads see (:class:`Snapshot`),
and the link poses it carries, read from the plant (no kinematics in the tick)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter

from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING

from .stability import StabilityState


@dataclass(frozen=True)
class Snapshot:
    """A read-only picture of the loop, published every 10 ticks.

    Wrenches are at {E} in world axes [N, N m]; positions in world [m].
    ``link_poses`` are the simulated arm's link frames (4x4, world), i.e.
    where the robot is, even while a sensor fault corrupts ``q``.
    ``fault`` is the reason of the current fault hold, None while running.
    ``rendering`` names how the admittance is rendered (``app.rendering``),
    ``controller`` the control law running (``app.choices.CONTROLLER_NAMES``).
    ``dq`` [rad/s], ``phi`` [rad], ``tau_t`` and ``tau_motor`` [N m] are the
    tick record's joint fields (``app.runtime.record``; None: not filled).
    ``stability`` is the stability watch (``app.runtime.stability``);
    ``tared_at`` when the F/T and the torque sensors were last zeroed [s]
    (None: not since reset), ``taring`` the kind being zeroed now
    (``app.tare``); ``posture`` the null-space posture stiffness [1/s] and
    damping [-] (``controller.posture``; None: the controller has none).
    """

    t: float
    q: np.ndarray
    link_poses: tuple[np.ndarray, ...]
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    x_d: np.ndarray
    trajectory_points: np.ndarray
    f_est: np.ndarray
    f_true: np.ndarray
    f_sensor: np.ndarray
    f_human: np.ndarray
    contact_force: np.ndarray
    in_contact: bool
    kf_hat: np.ndarray
    power_flows: dict
    admittance: AdmittanceParameters
    force_source: str
    scenario: str
    obstacle_enabled: bool
    obstacle_height: float
    dragging: bool
    paused: bool
    rate_hz: float
    tick_p50_us: float
    tick_p99_us: float
    real_time_factor: float
    missed_deadlines: int
    warnings: tuple[str, ...]
    fault: str | None
    injected_faults: tuple[str, ...] = ()
    longest_miss_burst: int = 0
    dropped_ticks: int = 0
    rendering: str = DEFAULT_RENDERING
    controller: str = DEFAULT_CONTROLLER
    dq: np.ndarray | None = None
    phi: np.ndarray | None = None
    tau_t: np.ndarray | None = None
    tau_motor: np.ndarray | None = None
    stability: StabilityState | None = None
    tared_at: tuple[float | None, float | None] = (None, None)
    taring: str | None = None
    posture: tuple[float, float] | None = None


class LinkPoses:
    """World poses of the base link and the n links [m] of a simulation
    (``sim.arm.robot``'s ``base_link`` and ``links``).

    Calling it reads the plant's body poses, which its last step has just
    computed (the same frames as the URDF's, ``tests/test_loop.py``).
    """

    def __init__(self, sim) -> None:
        import mujoco

        model = sim.plant.model
        robot = sim.arm.robot
        names = robot.links
        ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in names])
        if (ids < 0).any():
            missing = [n for n, i in zip(names, ids) if i < 0]
            raise InvalidParameter(f"the plant has no bodies named {missing}")
        # The base is MuJoCo's world body: pinocchio gives its fixed frame.
        arm = sim.arm
        data = arm.model.createData()
        pin.framesForwardKinematics(arm.model, data, pin.neutral(arm.model))
        self._base = data.oMf[arm.model.getFrameId(robot.base_link)].homogeneous.copy()
        self._ids = ids
        self._plant = sim.plant

    def __call__(self) -> tuple[np.ndarray, ...]:
        d, ids = self._plant.data, self._ids
        poses = np.zeros((len(ids) + 1, 4, 4))
        poses[0] = self._base
        poses[1:, :3, :3] = d.xmat[ids].reshape(-1, 3, 3)
        poses[1:, :3, 3] = d.xpos[ids]
        poses[1:, 3, 3] = 1.0
        return tuple(poses)


__all__ = ["LinkPoses", "Snapshot"]
