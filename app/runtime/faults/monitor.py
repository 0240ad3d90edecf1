"""Fault detection for the 1 kHz loop (pure logic, no threads): :class:`FaultMonitor`.

Contract: ``check(meas, tau_command, force_source)`` once per tick, before
the observer and the controller see ``meas`` (the place in the tick: the
package docstring); it returns None or the reason for a fault, and sets
``kind``. ``rearm(meas)`` after a fault is cleared and after a reset.

What the monitor detects (``FaultMonitor.check``), in this order:

simulation divergence (kind ``"divergence"``)
    a non-finite link or motor state, or a link or motor speed above
    ``max_joint_speed`` (the Gen3's actuators top out near 1.4-1.7 rad/s,
    so 8 rad/s is a broken simulation, not a fast user). The plant raising
    ``SimulationDiverged`` is handled by the loop (it never returns a
    measurement to check).
torque-sensor dropout or spike (kind ``"torque_sensor"``)
    a non-finite ``tau_t``; or ``tau_t`` disagreeing with the encoders:
    the flexible joint is a spring, so ``k_f (phi - q)`` is an independent
    measurement of the same torque (eq. 6). The tolerance is
    ``torque_sensor_tolerance + torque_sensor_relative_tolerance |k_f (phi - q)|``:
    the absolute part covers noise (0.05 N m std), the relative part an
    uncertain stiffness (the controller adapts ``k_f`` for that reason);
    or a reading that is bit-for-bit identical for ``torque_frozen_ticks``
    ticks: a live sensor always carries noise.
F/T sensor disconnect (kind ``"ft_sensor"``)
    a non-finite reading, or one frozen for ``ft_frozen_ticks`` ticks (its
    squared norm repeats bit for bit; with noise on six axes a live sensor's
    never does). This is a fault (the robot holds) only while the admittance
    reads the F/T sensor (``force_source == "sensor"``); with the observer or
    ground truth as the source the sensor is not in the control path, so it
    is reported as a warning (``FaultMonitor.warning``) and the robot keeps
    working. Switching the source to a disconnected sensor faults at the
    next tick.
joint-limit hit (kind ``"joint_limit"``)
    the joints with finite URDF limits (2, 4, 6) within ``joint_limit_margin``
    of them. After ``rearm`` (resume), a joint already inside the margin
    may stay there or move out, but faults again if it moves more than
    ``joint_limit_hysteresis`` further in, so that the user can resume and
    drag the arm away from the limit.
torque saturation (kind ``"saturation"``)
    ``|tau_command| >= saturation_fraction * torque_limit`` on one joint for
    longer than ``saturation_time`` while that joint moves faster than
    ``saturation_speed``: a runaway, not a human pushing harder than the
    actuators can hold.

``check`` runs in every tick: its per-tick work uses Python floats where a
numpy call would cost more (a numpy call ~0.5-1 us, a float comparison ~30 ns).
"""

from __future__ import annotations

import math

import numpy as np

from controller.errors import InvalidParameter

from .limits import FaultLimits

class FaultMonitor:
    """Checks one measurement per tick; see the module docstring.

    Call ``rearm(meas)`` after a fault is cleared (resume) and after a reset.

    Attributes:
        limits: the thresholds.
        kind: category of the last fault returned by ``check`` (one of
            ``FAULT_KINDS``), None when the last check passed.
        warning: a non-fatal condition seen by the last ``check`` (F/T
            sensor lost while it is not the force source), else None.
    """

    def __init__(self, params: FaultLimits | None = None) -> None:
        if params is None:
            params = FaultLimits()
        if not isinstance(params, FaultLimits):
            raise InvalidParameter(f"params must be FaultLimits, got {type(params).__name__}")
        self.limits = p = params
        self._kf = np.array(p.kf_nominal)
        self._n = n = len(self._kf)
        self._tol = p.torque_sensor_tolerance
        self._rel = p.torque_sensor_relative_tolerance
        self._vmax = p.max_joint_speed
        self._vmax2 = p.max_joint_speed ** 2
        self._tol2 = p.torque_sensor_tolerance ** 2
        self._same = np.zeros(n, dtype=bool)
        idx = np.array([j - 1 for j in p.limited_joints])
        self._lo_margin = p.joint_lower[idx] + p.joint_limit_margin
        self._hi_margin = p.joint_upper[idx] - p.joint_limit_margin
        # The per-tick checks of few numbers run on Python floats: a numpy
        # call costs ~0.5-1 us, a float comparison ~30 ns.
        self._limited_list = [int(j) for j in idx]
        self._lo_margin_list = self._lo_margin.tolist()
        self._hi_margin_list = self._hi_margin.tolist()
        self._lo_allowed_list = list(self._lo_margin_list)
        self._hi_allowed_list = list(self._hi_margin_list)
        self._relaxed = False
        self._sat_level_list = (p.saturation_fraction * np.array(p.torque_limit)).tolist()
        self._sat_ticks = p.saturation_ticks
        self._sat_speed = float(p.saturation_speed)
        self._sat_count = [0] * n
        self._tau_frozen_ticks = p.torque_frozen_ticks
        self._ft_frozen_ticks = p.ft_frozen_ticks
        self._tau_prev_list = [math.nan] * n
        self._tau_same = np.zeros(n, dtype=np.int64)
        self._tau_same_any = False
        self._ft_prev_norm2 = math.nan
        self._ft_same = 0
        self._a = np.zeros(n)
        self._b = np.zeros(n)
        self.kind: str | None = None
        self.warning: str | None = None

    def rearm(self, meas=None) -> None:
        """Forget counters; with ``meas``, accept joints already inside a
        limit margin as long as they go no deeper (see the module docstring)."""
        self._sat_count = [0] * self._n
        self._tau_prev_list = [math.nan] * self._n
        self._tau_same[:] = 0
        self._tau_same_any = False
        self._ft_prev_norm2 = math.nan
        self._ft_same = 0
        self.kind = None
        self.warning = None
        self._lo_allowed_list = list(self._lo_margin_list)
        self._hi_allowed_list = list(self._hi_margin_list)
        self._relaxed = False
        if meas is not None:
            q = np.asarray(meas.q, dtype=float).tolist()
            if all(map(math.isfinite, q)):
                h = self.limits.joint_limit_hysteresis
                for i, j in enumerate(self._limited_list):
                    self._lo_allowed_list[i] = min(self._lo_margin_list[i], q[j] - h)
                    self._hi_allowed_list[i] = max(self._hi_margin_list[i], q[j] + h)
                self._relaxed = (self._lo_allowed_list != self._lo_margin_list
                                 or self._hi_allowed_list != self._hi_margin_list)

    def check(self, meas, tau_command: np.ndarray, force_source: str) -> str | None:
        """The reason for a fault in this tick's measurement, or None.

        Args:
            meas: the (possibly corrupted) measurement of this tick.
            tau_command: the motor torque commanded for this tick [N m] (7,).
            force_source: the admittance's force source ("observer",
                "sensor" or "truth").
        """
        self.kind = None
        reason = self._divergence(meas)
        if reason is None:
            reason = self._torque_sensor(meas)
        ft = self._ft_sensor(meas)
        if ft is not None and reason is None:
            if force_source == "sensor":
                reason, self.kind = ft, "ft_sensor"
            else:
                self.warning = f"{ft} (not the force source: still running)"
        elif ft is None:
            self.warning = None
        if reason is None:
            reason = self._joint_limits(meas)
        if reason is None:
            reason = self._saturation(tau_command, meas.dq)
        return reason

    # ------------------------------------------------------------- the checks
    def _divergence(self, meas) -> str | None:
        dq, dphi = meas.dq, meas.dphi
        # Fast path: the speed vector's norm bounds every joint's speed, and
        # the dot products are non-finite iff some entry is (3 numpy calls).
        if dq @ dq + dphi @ dphi <= self._vmax2 and math.isfinite(meas.q @ meas.phi):
            return None
        a, b = self._a, self._b
        np.abs(dq, out=a)
        np.abs(dphi, out=b)
        np.maximum(a, b, out=a)
        speed = a.max()
        finite = math.isfinite(speed) and math.isfinite(meas.q @ meas.phi)
        if finite and speed <= self._vmax:
            return None
        self.kind = "divergence"
        if not finite:
            return "simulation divergence: non-finite joint state"
        j = int(np.argmax(a))
        return (f"simulation divergence: joint {j + 1} moves at {speed:.3g} rad/s "
                f"(> {self._vmax:g} rad/s)")

    def _torque_sensor(self, meas) -> str | None:
        tau = meas.tau_t
        a, b = self._a, self._b
        np.subtract(meas.phi, meas.q, out=a)
        a *= self._kf  # the spring's torque from the encoders [N m]
        np.subtract(tau, a, out=b)
        # Fast path: |b| <= tol on every joint (false for NaN).
        if not b @ b <= self._tol2:
            np.abs(b, out=b)
            np.abs(a, out=a)
            a *= self._rel
            b -= a  # error beyond the relative tolerance
            worst = b.max()
            if not worst <= self._tol:  # also true for NaN
                self.kind = "torque_sensor"
                if not np.isfinite(tau).all():
                    j = int(np.flatnonzero(~np.isfinite(tau))[0])
                    return f"torque sensor dropout: joint {j + 1} reads {tau[j]}"
                j = int(np.argmax(b))
                spring = self._kf[j] * (meas.phi[j] - meas.q[j])
                return (f"torque sensor spike or dropout: joint {j + 1} reads {tau[j]:.1f} N m, "
                        f"the encoders say {spring:.1f} N m")
        if self._tau_frozen_ticks:
            # Python floats: cheaper than numpy calls on 7 numbers.
            now = tau.tolist()
            prev, self._tau_prev_list = self._tau_prev_list, now
            if any(map(float.__eq__, now, prev)):
                same = self._same
                same[:] = [a == b for a, b in zip(now, prev)]
                counts = self._tau_same
                counts += 1
                counts *= same
                self._tau_same_any = True
                if counts.max() >= self._tau_frozen_ticks:
                    self.kind = "torque_sensor"
                    j = int(np.argmax(counts))
                    return (f"torque sensor dropout: joint {j + 1} frozen at {tau[j]:.2f} N m "
                            f"for {counts[j]} ticks")
            elif self._tau_same_any:
                self._tau_same[:] = 0
                self._tau_same_any = False
        return None

    def _ft_sensor(self, meas) -> str | None:
        ft = meas.ft_wrench
        norm2 = float(ft @ ft)
        if not math.isfinite(norm2):
            self._ft_same = 0
            return "F/T sensor disconnected: non-finite reading"
        if self._ft_frozen_ticks:
            # A frozen reading repeats its norm bit for bit; a live one, with
            # noise on six axes, never does.
            if norm2 == self._ft_prev_norm2:
                self._ft_same += 1
                if self._ft_same >= self._ft_frozen_ticks:
                    return f"F/T sensor disconnected: reading frozen for {self._ft_same} ticks"
            else:
                self._ft_same = 0
                self._ft_prev_norm2 = norm2
        return None

    def _joint_limits(self, meas) -> str | None:
        q = meas.q.tolist()
        lo, hi = self._lo_allowed_list, self._hi_allowed_list
        for i, j in enumerate(self._limited_list):
            if not lo[i] <= q[j] <= hi[i]:
                break
        else:
            if self._relaxed:
                self._tighten(q)
            return None
        self.kind = "joint_limit"
        p = self.limits
        joint = j + 1
        low = q[j] < lo[i]
        limit = p.joint_lower[j] if low else p.joint_upper[j]
        return (f"joint-limit hit: joint {joint} at {q[j]:.3f} rad, "
                f"within {p.joint_limit_margin:g} rad of its "
                f"{'lower' if low else 'upper'} limit {limit:.3f} rad")

    def _tighten(self, q: list) -> None:
        """Move the allowance back toward the margin as joints move out."""
        h = self.limits.joint_limit_hysteresis
        lo, hi = self._lo_allowed_list, self._hi_allowed_list
        for i, j in enumerate(self._limited_list):
            lo[i] = max(lo[i], min(self._lo_margin_list[i], q[j] - h))
            hi[i] = min(hi[i], max(self._hi_margin_list[i], q[j] + h))
        self._relaxed = lo != self._lo_margin_list or hi != self._hi_margin_list

    def _saturation(self, tau_command, dq) -> str | None:
        levels = self._sat_level_list
        tau = tau_command.tolist() if isinstance(tau_command, np.ndarray) else list(tau_command)
        speed = self._sat_speed
        counts = self._sat_count
        saturated = False
        for i, (t, level) in enumerate(zip(tau, levels)):
            # The joint speed is read only for a saturated joint (rare).
            if (t >= level or t <= -level) and (speed <= 0.0 or abs(float(dq[i])) > speed):
                counts[i] += 1
                saturated = True
            elif counts[i]:
                counts[i] = 0
        if not saturated:
            return None
        j = max(range(self._n), key=counts.__getitem__)
        if counts[j] <= self._sat_ticks:
            return None
        self.kind = "saturation"
        return (f"torque saturation: joint {j + 1} at {tau[j]:.1f} N m "
                f"(limit {self.limits.torque_limit[j]:g} N m) for "
                f"{counts[j] * self.limits.dt * 1e3:.0f} ms")


__all__ = ["FaultMonitor"]
