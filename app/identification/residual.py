"""What an observer model leaves unexplained on processed excitation data.

``rigid_body_torque`` is the model's ``M ddq + C dq + G`` sample by sample
(pinocchio's ``rnea``); ``held_out_torque_left`` and ``held_out_residual``
grade a model (its rigid body and its friction) on data it was not fitted on;
``autocorrelation_time`` counts the samples such a residual stays correlated
over. The fit (``fit``) and the prior weight's cross-validation
(``prior_weight``) both grade with them.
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


def held_out_torque_left(arm: ArmModel, friction: JointFriction, q, dq, ddq, tau) -> np.ndarray:
    """``tau - rigid_body_torque - friction.torque(dq, tau)`` (N, n) [N m]: what
    the observer's model (``arm``, ``friction``) leaves unexplained at each sample
    of processed data (``fit.process``) it was not fitted on."""
    return tau - rigid_body_torque(arm, q, dq, ddq) - friction.torque(dq, tau)


def held_out_residual(arm: ArmModel, friction: JointFriction, q, dq, ddq, tau) -> list[float]:
    """RMS per joint [N m] of ``held_out_torque_left``."""
    left = held_out_torque_left(arm, friction, q, dq, ddq, tau)
    return np.sqrt(np.mean(left ** 2, axis=0)).tolist()


def autocorrelation_time(x: np.ndarray) -> np.ndarray:
    """Integrated autocorrelation time [samples] of each column of ``x`` (N, n):
    ``1 + 2 sum_k rho_k`` over the lags before the first ``rho_k <= 0``."""
    x = np.asarray(x, dtype=float)
    x = x - x.mean(axis=0)
    out = []
    for col in x.T:
        spectrum = np.fft.rfft(col, 2 * col.size)
        acf = np.fft.irfft(spectrum * np.conj(spectrum))[:col.size]
        rho = acf / acf[0]
        stop = int(np.argmax(rho <= 0.0)) or rho.size
        out.append(1.0 + 2.0 * float(rho[1:stop].sum()))
    return np.array(out)


__all__ = ["autocorrelation_time", "held_out_residual", "held_out_torque_left", "rigid_body_torque"]
