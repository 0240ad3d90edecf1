"""Spatial-vector helpers in the paper's conventions (eq. 1).

A spatial velocity is ``V = [v; w]`` (linear first) and a wrench is
``F = [f; n]`` (moment about the frame origin), both expressed in the frame
they belong to.  For two frames {A}, {B} on one rigid body, with
``R = A_R_B`` and ``r = A_r_AB`` (origin of {B} seen from {A}, in A's axes):

    A_U_B = [[R, 0], [skew(r) R, R]]            (6x6 force transform)
    B_V   = A_U_B^T A_V ,    A_F = A_U_B B_F     (eq. 1)

In pinocchio terms ``A_U_B == pin.SE3(R, r).toDualActionMatrix()``.
"""

from __future__ import annotations

import numpy as np


def skew(r: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(a) @ b == cross(a, b)``."""
    return np.array(
        [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]
    )


def force_transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """``A_U_B`` of eq. (1) from ``A_R_B`` and ``A_r_AB`` [m]."""
    u = np.zeros((6, 6))
    u[:3, :3] = rotation
    u[3:, 3:] = rotation
    u[3:, :3] = skew(translation) @ rotation
    return u


def rot_z(angle: float) -> np.ndarray:
    """Rotation about z by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def orientation_error(r_desired: np.ndarray, r_actual: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] (world axes) that takes ``r_actual`` to ``r_desired``."""
    r_err = r_desired @ r_actual.T
    angle_axis = np.array(
        [r_err[2, 1] - r_err[1, 2], r_err[0, 2] - r_err[2, 0], r_err[1, 0] - r_err[0, 1]]
    )
    cos_angle = np.clip((np.trace(r_err) - 1.0) * 0.5, -1.0, 1.0)
    angle = np.arccos(cos_angle)
    sin_angle = np.sin(angle)
    if sin_angle < 1e-9:
        # Near identity the vee of the skew part is already the rotation vector.
        return 0.5 * angle_axis
    return angle_axis * (angle / (2.0 * sin_angle))
