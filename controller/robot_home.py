"""The home pose of an arm: the tool straight down over the work surface.

``solve_home`` is how the FR3's and the UR5's ``home`` entries in
``assets/robots/`` were made (``python -m controller.robot_home fr3``): a
damped least-squares closed-loop IK (pinocchio) from a seed, inside the
joint limits, with a null-space pull toward the seed (elbow up).
"""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin

from .errors import InvalidParameter
from .model import nominal_arm_model
from .robot import load_robot

#: The Gen3's home tool pose: {E} at (0.45, 0, 0.25) m, z down, x along world y [m, -].
HOME_ROTATION = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
HOME_POSITION = np.array([0.45, 0.0, 0.25])


def solve_home(robot, seed_deg, position=HOME_POSITION, rotation=HOME_ROTATION,
               iterations: int = 2000, tolerance: float = 1e-10) -> np.ndarray:
    """Joint angles [rad] putting {E} at ``position`` [m] with ``rotation`` [-].

    Raises:
        InvalidParameter: no solution within ``iterations`` inside the limits.
    """
    r = load_robot(robot)
    arm = nominal_arm_model(r)
    data = arm.model.createData()
    target = pin.SE3(np.asarray(rotation, float), np.asarray(position, float))
    seed = np.deg2rad(np.asarray(seed_deg, dtype=float))
    lo = np.where(np.isfinite(r.joint_lower), r.joint_lower + 0.05, -4 * np.pi)
    hi = np.where(np.isfinite(r.joint_upper), r.joint_upper - 0.05, 4 * np.pi)
    q = np.clip(seed, lo, hi)
    for _ in range(iterations):
        pin.framesForwardKinematics(arm.model, data, q)
        err = pin.log6(data.oMf[arm.tool_frame_id].actInv(target)).vector
        if np.linalg.norm(err) < tolerance:
            return q
        jac = pin.computeFrameJacobian(arm.model, data, q, arm.tool_frame_id, pin.LOCAL)
        step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(6), err)
        null = np.eye(arm.nv) - np.linalg.pinv(jac) @ jac
        q = np.clip(q + 0.5 * (step + null @ (0.1 * (seed - q))), lo, hi)
    raise InvalidParameter(f"no home for {r.name!r} from seed {list(seed_deg)}: "
                           f"residual {np.linalg.norm(err):.3g}")


#: Seeds [deg]: the FR3's "ready" pose; the UR5 elbow up, wrist down.
SEEDS = {"fr3": (0, -45, 0, -135, 0, 90, 45), "ur5": (0, -90, 90, -90, -90, 0)}


if __name__ == "__main__":  # pragma: no cover - how the JSON's homes were made
    name = sys.argv[1]
    rot = HOME_ROTATION
    if name == "ur5":  # half a turn about the tool z: wrist 3 away from its stop
        rot = HOME_ROTATION @ np.diag([-1.0, -1.0, 1.0])
    print([round(float(v), 2) for v in np.rad2deg(solve_home(name, SEEDS[name], rotation=rot))])
