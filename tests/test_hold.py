"""The safe hold's way out (``app.runtime.hold``): what the adapted joint stiffness keeps."""

from __future__ import annotations

import numpy as np
import pytest

from app.runtime import ControlLoop
from app.runtime.hold import KF_RESTART_KINDS, reanchor


@pytest.fixture(scope="module")
def loop():
    lp = ControlLoop()
    yield lp
    lp.stop()


def _adapted(loop: ControlLoop) -> np.ndarray:
    """Put k_f_hat where an adaptation could have taken it (inside its bounds, off nominal)."""
    joints = loop.sim.controller.joints
    kf = joints.kf0 * np.linspace(0.92, 1.08, joints.n)
    joints.kf_hat[:] = kf
    return kf


def _resume(loop: ControlLoop, max_ticks: int = 5000) -> None:
    loop.resume()
    for _ in range(max_ticks):
        loop.run_ticks(1)
        if loop.snapshot().fault is None:
            return
    raise AssertionError("the loop did not leave the hold")


def test_a_torque_saturation_hold_keeps_the_adapted_joint_stiffness_through_the_resume(loop):
    loop.reset()
    loop.run_ticks(300)
    _adapted(loop)
    theta_a0 = loop.sim.controller.joints.theta_a0.copy()
    loop.sim.controller.joints.theta_a_hat[:] = theta_a0 * 1.5  # a wound-up friction estimate
    loop.inject_fault("motor_torque", joint=2, value=300.0)  # a runaway motor: saturation hold
    for _ in range(500):
        loop.run_ticks(1)
        if loop.snapshot().fault:
            break
    assert "torque saturation" in loop.snapshot().fault
    kf = loop.sim.controller.joints.kf_hat.copy()  # where the hold began
    assert np.abs(kf / loop.sim.controller.joints.kf0 - 1.0).max() > 0.05  # off nominal
    loop.clear_faults()
    _resume(loop)
    joints = loop.sim.controller.joints
    # The hold's ticks do not adapt: the estimate is the one the hold began with
    # (up to the few ticks of control after the resume; nominal is >5 % away).
    np.testing.assert_allclose(joints.kf_hat, kf, rtol=1e-3)
    # The friction estimates, wound up by the saturation, still restart (they were 50 % off).
    np.testing.assert_allclose(joints.theta_a_hat,
                               np.clip(theta_a0, joints.theta_a_bounds.lower,
                                       joints.theta_a_bounds.upper), rtol=1e-3, atol=0.05)


@pytest.mark.parametrize("kind", KF_RESTART_KINDS)
def test_after_a_non_finite_state_or_a_failed_law_the_joint_stiffness_restarts_from_nominal(loop, kind):
    loop.reset()
    loop.run_ticks(50)
    _adapted(loop)
    sim = loop.sim
    reanchor(sim, sim.meas, kind)
    joints = sim.controller.joints
    np.testing.assert_allclose(joints.kf_hat, np.clip(joints.kf0, joints.kf_bounds.lower,
                                                      joints.kf_bounds.upper))


def test_a_non_finite_or_wound_up_joint_stiffness_estimate_is_not_kept(loop):
    loop.reset()
    loop.run_ticks(50)
    sim = loop.sim
    joints = sim.controller.joints
    nominal = np.clip(joints.kf0, joints.kf_bounds.lower, joints.kf_bounds.upper)
    for bad in (np.nan, joints.kf_bounds.upper[3]):
        _adapted(loop)
        joints.kf_hat[3] = bad
        reanchor(sim, sim.meas, "stability")
        np.testing.assert_allclose(joints.kf_hat, nominal)
    kf = _adapted(loop)
    reanchor(sim, sim.meas, "stability")  # the watch's hold: the estimate is sound
    np.testing.assert_allclose(joints.kf_hat, kf)
