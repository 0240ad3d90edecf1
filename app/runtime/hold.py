"""The safe damped hold a fault puts the arm in, and the bumpless way out of it.

Contract
    While a fault is latched (``SafeHold.reason`` not None) every tick is a
    :meth:`SafeHold.step`: the plant's gravity through the springs plus motor
    damping; human and scripted inputs are ignored, injected sensor faults
    stay. After :meth:`SafeHold.request_resume`, the hold ends once every link
    and motor joint is slower than ``REST_SPEED`` (at most ``RESUME_TIMEOUT``
    of simulated time); :func:`reanchor` then restarts observer and controller
    at the measured state, so that the switch is bumpless, keeping the adapted
    joint stiffness unless the hold came from a non-finite state.
"""

from __future__ import annotations

import numpy as np

#: Leave the hold only below this link and motor speed [rad/s]: the controller
#: would otherwise brake the residual motion with a torque jump (measured:
#: 11 N m on joint 1 when resuming with the motor at 0.16 rad/s).
REST_SPEED = 0.01
#: Longest wait for rest after a resume [s].
RESUME_TIMEOUT = 3.0
#: Motor damping of the hold [N m s/rad].
HOLD_DAMPING = 2.0


class SafeHold:
    """The latched fault and the hold's state.

    Attributes:
        reason: the fault shown to the user, None while running.
        kind: its category (``app.runtime.faults.FAULT_KINDS`` or "control").
        resume_at: simulated time of a pending resume [s], or None.
    """

    def __init__(self) -> None:
        self.reason: str | None = None
        self.kind: str | None = None
        self.resume_at: float | None = None

    def enter(self, reason: str, kind: str) -> None:
        self.reason, self.kind, self.resume_at = reason, kind, None

    def clear(self) -> None:
        self.reason, self.resume_at = None, None

    def request_resume(self, t: float) -> None:
        if self.reason is not None and self.resume_at is None:
            self.resume_at = t

    def step(self, sim, injector):
        """One tick of the hold; returns (measurement, the arm is ready to resume)."""
        dphi = sim.meas.dphi
        if not np.isfinite(dphi).all():  # a corrupted encoder must not poison the hold
            dphi = np.nan_to_num(dphi, nan=0.0, posinf=0.0, neginf=0.0)
        sim.tau = sim.plant.gravity_torque() - HOLD_DAMPING * dphi
        sim.human = np.zeros(6)
        meas = injector.measurement(sim.plant.step(sim.tau, sim.human))
        injector.tick()
        ready = self.resume_at is not None and (
            max(np.abs(meas.dq).max(), np.abs(meas.dphi).max()) < REST_SPEED
            or meas.t - self.resume_at >= RESUME_TIMEOUT)
        return meas, ready


#: Holds after which the adapted joint stiffness restarts from its initial
#: estimate: the state was non-finite (a divergence resets the simulation) or
#: the law itself failed (an exception, a non-finite torque).
KF_RESTART_KINDS = ("divergence", "control")


def keeps_kf(controller, kind: str | None) -> bool:
    """Whether the adapted ``k_f_hat`` survives a hold of ``kind``: always, unless
    the hold is of ``KF_RESTART_KINDS`` or the estimate is non-finite or on a
    bound of its projection (wound up, not adapted)."""
    joints = getattr(controller, "joints", None)
    if joints is None or kind in KF_RESTART_KINDS:
        return False
    kf, bounds = np.asarray(joints.kf_hat, dtype=float), joints.kf_bounds
    return bool(np.isfinite(kf).all() and np.all(kf > bounds.lower) and np.all(kf < bounds.upper))


def reanchor(sim, meas, kind: str | None) -> str | None:
    """Restart observer and controller at ``meas`` (the tool's desired pose is
    where it is). Returns a warning for the user, or None.

    The trajectory scenario cannot continue from wherever the hold left the
    tool, so the loop resumes in free drag. A sensor fault is caught before
    the controller sees the reading, so its estimates are sound and kept;
    saturation and joint limits wind the friction adaptation up (estimates at
    their bounds, torque steps on resuming with them), so those restart from
    the initial estimates. The adapted joint stiffness ``k_f_hat`` is kept
    through any hold (``keeps_kf``): a converged estimate is the loop's best
    knowledge of the springs, and the hold's ticks do not adapt it.
    """
    warning = None
    if sim.scenario != "free_drag":
        sim.set_scenario("free_drag")
        warning = "resumed in free drag; select the trajectory again to restart it"
    sim.x_d = meas.tool_position.copy()
    keep = kind in ("torque_sensor", "ft_sensor") and bool(sim.controller.parameters_within_bounds())
    extra = {"keep_kf": keeps_kf(sim.controller, kind)} if hasattr(sim.controller, "joints") else {}
    sim.controller.reset(meas.q, meas.dq, meas.phi, meas.dphi, x_d=sim.x_d, keep_estimates=keep,
                         **extra)
    tau_t = meas.tau_t if np.isfinite(meas.tau_t).all() else None
    sim.observer.reset(meas.q, meas.dq, tau_t)
    sim.f_est = np.zeros(6)
    sim.f_e = np.zeros(6)
    return warning


__all__ = ["HOLD_DAMPING", "KF_RESTART_KINDS", "REST_SPEED", "RESUME_TIMEOUT", "SafeHold", "keeps_kf",
           "reanchor"]
