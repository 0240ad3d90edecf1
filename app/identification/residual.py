"""What an observer model leaves unexplained on processed excitation data.

``rigid_body_torque`` is the model's ``M ddq + C dq + G`` sample by sample
(pinocchio's ``rnea``); ``held_out_residual`` grades a model (its rigid body
and its friction) on data it was not fitted on. The fit (``fit``) and the
prior weight's cross-validation (``prior_weight``) both grade with them.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.model import ArmModel
from controller.observer import JointFriction


def rigid_body_torque(arm: ArmModel, q, dq, ddq) -> np.ndarray:
    """``M ddq + C dq + G`` of ``arm`` at each sample (N, n) [N m]."""
    data = arm.model.createData()
    return np.array([pin.rnea(arm.model, data, q[k], dq[k], ddq[k]) for k in range(q.shape[0])])


def held_out_residual(arm: ArmModel, friction: JointFriction, q, dq, ddq, tau) -> list[float]:
    """RMS per joint [N m] of ``tau - rigid_body_torque - friction.torque(dq, tau)``:
    what the observer's model (``arm``, ``friction``) leaves unexplained on
    processed data (``fit.process``) it was not fitted on."""
    left = tau - rigid_body_torque(arm, q, dq, ddq) - friction.torque(dq, tau)
    return np.sqrt(np.mean(left ** 2, axis=0)).tolist()


__all__ = ["held_out_residual", "rigid_body_torque"]
