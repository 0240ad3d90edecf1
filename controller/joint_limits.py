"""Joint position limits: read from the URDF, and kept by the controller as soft
constraints on the required joint velocity (eq. 35).

Contract
    :func:`position_limits` returns the lower and upper limit of every joint
    [rad], with -inf/+inf for the URDF's continuous joints (``controller.model``
    turns them into revolute joints with +-4 pi limits, so that pinocchio keeps
    one coordinate per joint; a range wider than a full turn marks them).

    :class:`JointLimitParameters` and the two kernels shape the required
    joint velocity ``dq_r`` of the redundancy resolution (35):

    * **null-space barrier** (:func:`limit_barrier`): within ``activation``
      of a joint's stop position ``q_stop = limit -+ stop_margin``, the
      null-space velocity gets ``barrier_gain (activation - d)`` away from the
      limit (``d`` the distance to ``q_stop``): the redundant arm turns its
      elbow away without moving the tool;
    * **velocity damper** (:func:`clamp_to_limits`): every component of
      ``dq_r`` stays within ``[-rate (q - q_stop_low), rate (q_stop_high - q)]``,
      the continuous-time form of mink's ``ConfigurationLimit``
      (``gain * (q_max - q)`` per step), so a joint slows down exponentially
      (time constant ``1 / rate``) and stops at ``q_stop`` instead of hitting
      the limit; a joint already past its stop is led back at most at
      ``max_return_speed``.

    The fault monitor (``app.runtime.faults``) trips at its own margin, inside
    ``stop_margin``: it stays the last line of defence for what the
    controller does not command (a runaway motor, a collision).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from .errors import InvalidParameter
from .validation import finite_number, positive_number

#: A joint whose range exceeds this is continuous [rad].
CONTINUOUS_RANGE = 2.0 * np.pi


def position_limits(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) position limits (nq,) [rad]; +-inf for continuous joints."""
    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    continuous = upper - lower > CONTINUOUS_RANGE
    lower[continuous] = -np.inf
    upper[continuous] = np.inf
    return lower, upper


def limited_joints(model: pin.Model) -> tuple[int, ...]:
    """1-based numbers of the joints with finite position limits."""
    lower, upper = position_limits(model)
    return tuple(int(i) + 1 for i in np.flatnonzero(np.isfinite(lower) & np.isfinite(upper)))


@dataclass(frozen=True)
class JointLimitParameters:
    """How the controller keeps the joints inside their limits (module docstring).

    Attributes:
        stop_margin: the arm stops this far inside each limit [rad], >= 0
            (the fault monitor's margin, 0.05 rad, must lie beyond it).
        rate: velocity-damper gain [1/s], > 0: the allowed speed toward a
            limit is ``rate`` times the distance to the stop.
        activation: distance to the stop within which the null-space barrier
            acts [rad], > 0.
        barrier_gain: null-space speed per radian inside ``activation`` [1/s], >= 0.
        max_return_speed: fastest required motion back out of the stop zone
            [rad/s], > 0.
        resolve_held: after the damper has held a joint at its bound, solve the
            redundancy resolution (35) again for the other joints, the held one
            kept at its bound (``controller.hierarchical_kernels``); without it
            the other joints keep the share computed as if the held joint moved.
        resolve_blend: how far the damper must cut a held joint's required
            velocity [rad/s], > 0, before that re-solution is taken in full: below
            it the other joints get the plain solution plus ``cut / resolve_blend``
            of the re-solution's change, so that their required velocity does not
            jump as the damper starts or stops holding (the re-solution's damped
            pseudo-inverse over fewer joints can differ from the plain one's even
            at a zero cut).
        resolve_margin: how far short of the damper's bound a joint's required
            velocity may be [rad/s], >= 0, for that re-solution to keep the joint at
            its value already: the weight ``cut / resolve_blend`` becomes
            ``(cut + resolve_margin) / resolve_blend``, so that while the first
            solution swings about the bound the other joints stay on the
            re-solution instead of switching between the two (0: the re-solution
            only where the damper cuts).
        release_band: how much faster than the damper's bound away from a stop a
            joint's required velocity must be [rad/s], >= 0, for the joint to leave
            the bound: within ``release_band / rate`` of the stop the damper keeps
            the joint at its bound toward the stop until its required velocity
            passes that bound by more than the band (``band = release_band - rate
            * distance``, 0 beyond), and then lets it go by the excess only, so the
            velocity stays continuous; the first solution swinging about the bound
            no longer lets the joint go and catches it again on every swing (0:
            the damper alone).
        resolve_damping: the re-solution's pseudo-inverse damped from this smallest
            singular value on and up to this damping [-], >= 0, where it exceeds the
            first solution's (``FeedbackGains.singular_threshold``, ``pinv_damping``):
            without the held joint's column the Jacobian can be singular where the
            full one is not (0: the first solution's).
        speed_limit: the fastest any joint's required velocity may be [rad/s], >= 0:
            where the redundancy resolution (35) asks more of some joint, its whole
            solution (the required twist and the null-space velocity with it) is scaled
            down until that joint's is at the limit, before the velocity damper, so the
            direction of the required motion is kept and only its speed is lost
            (0: no limit).
        hold_admittance: while the damper holds a joint, keep the virtual-model
            admittance from moving on along the tool motion the held joints leave
            undone (``controller.limit_anti_windup``); without it the model winds
            up along it (a force there moves it on without end).
    """

    stop_margin: float = 0.12
    rate: float = 4.0
    activation: float = 0.3
    barrier_gain: float = 2.0
    max_return_speed: float = 0.2
    resolve_held: bool = True
    hold_admittance: bool = True
    resolve_blend: float = 0.2
    resolve_margin: float = 0.0
    release_band: float = 0.0
    resolve_damping: float = 0.0
    speed_limit: float = 0.0

    def __post_init__(self) -> None:
        finite_number(self.stop_margin, "stop_margin [rad]", 0.0)
        positive_number(self.rate, "rate [1/s]")
        positive_number(self.activation, "activation [rad]")
        finite_number(self.barrier_gain, "barrier_gain [1/s]", 0.0)
        positive_number(self.max_return_speed, "max_return_speed [rad/s]")
        positive_number(self.resolve_blend, "resolve_blend [rad/s]")
        finite_number(self.resolve_margin, "resolve_margin [rad/s]", 0.0)
        finite_number(self.release_band, "release_band [rad/s]", 0.0)
        finite_number(self.resolve_damping, "resolve_damping [-]", 0.0)
        finite_number(self.speed_limit, "speed_limit [rad/s]", 0.0)
        for name in ("resolve_held", "hold_admittance"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameter(f"{name} must be True or False, got {getattr(self, name)!r}")

    def stops(self, model: pin.Model) -> np.ndarray:
        """(2, nq) stop positions [rad]: lower + margin, upper - margin (+-inf
        for continuous joints)."""
        lower, upper = position_limits(model)
        if np.any(upper - lower <= 2.0 * self.stop_margin):
            raise InvalidParameter(f"stop_margin {self.stop_margin:g} rad leaves no range on "
                                   f"some joint: ranges {(upper - lower).tolist()}")
        return np.stack([lower + self.stop_margin, upper - self.stop_margin])

    def kernel_parameters(self) -> np.ndarray:
        """[rate, activation, barrier_gain, max_return_speed, resolve_held, hold_admittance,
        resolve_blend, resolve_margin, release_band, resolve_damping, speed_limit] for the
        kernels."""
        return np.array([self.rate, self.activation, self.barrier_gain, self.max_return_speed,
                         float(self.resolve_held), float(self.hold_admittance),
                         self.resolve_blend, self.resolve_margin, self.release_band,
                         self.resolve_damping, self.speed_limit])


@njit(cache=True)
def limit_barrier(q, stops, params, post) -> None:
    """Add the null-space barrier velocity [rad/s] to ``post`` (n,), in place.

    ``stops`` (2, n) from :meth:`JointLimitParameters.stops`, ``params`` from
    :meth:`JointLimitParameters.kernel_parameters`.
    """
    activation, gain = params[1], params[2]
    for c in range(q.shape[0]):
        d_low = q[c] - stops[0, c]
        d_high = stops[1, c] - q[c]
        if d_low < activation:
            post[c] += gain * (activation - d_low)
        if d_high < activation:
            post[c] -= gain * (activation - d_high)


@njit(cache=True)
def limit_speed(params, dq, ev_r, post) -> None:
    """Scale the redundancy resolution's solution ``dq`` (n,) [rad/s], the required twist
    ``ev_r`` (6,) and the null-space velocity ``post`` (n,) it was solved from by one
    factor, in place, so that no ``|dq|`` exceeds ``JointLimitParameters.speed_limit``
    (``params[10]``; 0: unchanged). (35) is linear in ``ev_r`` and ``post``, so the scaled
    ``dq`` is still their solution."""
    limit = params[10]
    if limit <= 0.0:
        return
    peak = 0.0
    for c in range(dq.shape[0]):
        peak = max(peak, abs(dq[c]))
    if peak <= limit:
        return
    scale = limit / peak
    for c in range(dq.shape[0]):
        dq[c] *= scale
        post[c] *= scale
    for r in range(ev_r.shape[0]):
        ev_r[r] *= scale


@njit(cache=True)
def clamp_to_limits(q, stops, params, dq) -> None:
    """Clamp the required joint velocity ``dq`` (n,) [rad/s] to the velocity
    damper's bounds, in place (module docstring), with the release band
    (``JointLimitParameters.release_band``, ``params[8]``): within
    ``release_band / rate`` of a stop, a joint at the bound toward it leaves it only
    for a velocity away from it beyond the band, and then by that excess."""
    rate, back, band = params[0], params[3], params[8]
    for c in range(q.shape[0]):
        high = max(rate * (stops[1, c] - q[c]), -back)
        low = min(-rate * (q[c] - stops[0, c]), back)
        band_high = min(band, max(0.0, band - rate * (stops[1, c] - q[c])))
        band_low = min(band, max(0.0, band - rate * (q[c] - stops[0, c])))
        if dq[c] > high - band_high:
            dq[c] = high
        elif dq[c] < low + band_low:
            dq[c] = low
        else:
            dq[c] += band_high - band_low


__all__ = ["CONTINUOUS_RANGE", "JointLimitParameters", "clamp_to_limits", "limit_barrier",
           "limit_speed", "limited_joints", "position_limits"]
