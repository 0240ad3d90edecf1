"""Tool motion as a real robot measures it: encoders, differencing, the controller's filter."""

from __future__ import annotations

import numpy as np

from controller.filters import ButterworthLowPass, LowPassParameters


def measured_motion(logs: dict, dt: float, rotation: bool = False, accel_cutoff_hz: float = 5.0) -> dict:
    """Position, velocity and acceleration of the tool from the logged encoder data.

    Position is forward kinematics of the encoders (``x`` / ``rot`` in the log);
    velocity is its backward difference and acceleration the difference of the
    velocity, low-passed by the same causal 4th-order Butterworth the
    controller uses for x_ddot (5 Hz).  Velocity gets a filter at 4x that
    cut-off to take the quantisation-free but noisy edge off.

    Returns arrays of shape (N, 3): ``pos`` relative to the start, ``vel``, ``acc``.
    """
    pos = (logs["rot"] if rotation else logs["x"]).copy()
    pos = pos - pos[0]
    raw_vel = np.vstack([np.zeros((1, 3)), np.diff(pos, axis=0) / dt])
    vel_filter = ButterworthLowPass(LowPassParameters(cutoff_hz=4 * accel_cutoff_hz), 3)
    vel = np.array([vel_filter.update(v) for v in raw_vel])
    raw_acc = np.vstack([np.zeros((1, 3)), np.diff(vel, axis=0) / dt])
    acc_filter = ButterworthLowPass(LowPassParameters(cutoff_hz=accel_cutoff_hz), 3)
    acc = np.array([acc_filter.update(a) for a in raw_acc])
    return {"pos": pos, "vel": vel, "acc": acc}
