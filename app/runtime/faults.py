"""Fault injection and fault detection for the 1 kHz loop (pure logic, no threads).

Where they sit in one tick of :class:`app.runtime.loop.ControlLoop`::

    human   = injector.wrench(human_wrench)         scripted pushes are added
    tau_cmd = injector.command(controller torque)   scripted motor torques are added
    meas    = injector.measurement(plant.step(tau_cmd, human))   sensors corrupted
    reason  = monitor.check(meas, tau_cmd, force_source)   -> None or a fault
    observer, admittance and VDC only see ``meas`` when ``reason`` is None

The plant itself stays clean: every injected sensor fault is a
``dataclasses.replace`` of its :class:`~app.plant.Measurement`, and every
injected physical fault goes through the plant's ordinary inputs (motor
torque, external wrench at {E}).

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
    joints 2, 4, 6 (the limited ones) within ``joint_limit_margin`` of their
    URDF limits. After ``rearm`` (resume), a joint already inside the margin
    may stay there or move out, but faults again if it moves more than
    ``joint_limit_hysteresis`` further in, so that the user can resume and
    drag the arm away from the limit.
torque saturation (kind ``"saturation"``)
    ``|tau_command| >= saturation_fraction * torque_limit`` on one joint for
    longer than ``saturation_time``.

Cost: ``check`` takes ~7 us per tick on the shared 2-core development
machine (numpy calls only where they beat Python floats; ~0.2 us for an idle
injector's hooks), against a ~600-900 us tick.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from controller.errors import InvalidParameter
from controller.model import GEN3_JOINT_STIFFNESS, GEN3_TORQUE_LIMIT

N_JOINTS = 7
#: Joints with position limits on the Gen3 (1-based numbers, as ``joint_2``).
LIMITED_JOINTS = (2, 4, 6)
#: URDF limits of joints 2, 4, 6 [rad] (symmetric); 1, 3, 5, 7 are continuous.
GEN3_JOINT_LIMITS = {2: 2.24, 4: 2.57, 6: 2.09}

FAULT_KINDS = ("divergence", "torque_sensor", "ft_sensor", "joint_limit", "saturation")


def _limits(sign: float) -> np.ndarray:
    out = np.full(N_JOINTS, sign * np.inf)
    for joint, limit in GEN3_JOINT_LIMITS.items():
        out[joint - 1] = sign * limit
    return out


def _vector(name: str, value, positive: bool = False) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(f"{name} must be {N_JOINTS} numbers, got {value!r}") from exc
    if arr.shape != (N_JOINTS,):
        raise InvalidParameter(f"{name} must have shape ({N_JOINTS},), got {arr.shape}")
    if np.isnan(arr).any():
        raise InvalidParameter(f"{name} must not contain NaN, got {arr.tolist()}")
    if positive and not (np.isfinite(arr).all() and (arr > 0).all()):
        raise InvalidParameter(f"{name} must be finite and > 0 on every joint, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _number(name: str, value, low: float, high: float = math.inf,
            low_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidParameter(f"{name} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InvalidParameter(f"{name} must be finite, got {value!r}")
    if x < low or (low_open and x == low) or x > high:
        bound = f"{'>' if low_open else '>='} {low:g}" + (f" and <= {high:g}" if high < math.inf else "")
        raise InvalidParameter(f"{name} must be {bound}, got {x:g}")
    return x


def _count(name: str, value, low: int = 0, high: int = 10**9) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidParameter(f"{name} must be an integer, got {value!r}")
    if not low <= int(value) <= high:
        raise InvalidParameter(f"{name} must be in [{low}, {high}], got {value}")
    return int(value)


@dataclass(frozen=True, eq=False)
class FaultLimits:
    """Thresholds of the fault monitor (see the module docstring).

    Attributes:
        kf_nominal: nominal joint stiffness ``k_f`` (7,) [N m/rad], > 0, for
            the encoder cross-check of the torque sensors.
        torque_limit: motor torque limit (7,) [N m], > 0.
        joint_lower, joint_upper: position limits (7,) [rad]; +-inf for the
            continuous joints. Defaults: the Gen3 URDF (``GEN3_JOINT_LIMITS``).
        limited_joints: joints (1-based) whose limits are watched.
        joint_limit_margin: distance to a limit that counts as a hit [rad], >= 0.
        joint_limit_hysteresis: how much deeper than at ``rearm`` a joint
            inside the margin may go [rad], >= 0.
        torque_sensor_tolerance: absolute part of the cross-check tolerance
            [N m], > 0 (60 noise standard deviations by default).
        torque_sensor_relative_tolerance: part proportional to
            ``|k_f (phi - q)|`` [-], >= 0 (stiffness uncertainty).
        torque_frozen_ticks: identical torque readings that count as a frozen
            sensor [ticks]; 0 disables (for noiseless simulated sensors).
        ft_frozen_ticks: the same for the F/T sensor [ticks]; 0 disables.
        max_joint_speed: link and motor speed above which the simulation is
            taken as diverged [rad/s], > 0.
        saturation_fraction: ``|tau| >= fraction * limit`` is saturated [-],
            in (0, 1].
        saturation_time: longest tolerated saturation of one joint [s], >= 0.
        dt: control period [s], > 0.
    """

    kf_nominal: np.ndarray = field(default_factory=lambda: GEN3_JOINT_STIFFNESS.copy())
    torque_limit: np.ndarray = field(default_factory=lambda: GEN3_TORQUE_LIMIT.copy())
    joint_lower: np.ndarray = field(default_factory=lambda: _limits(-1.0))
    joint_upper: np.ndarray = field(default_factory=lambda: _limits(1.0))
    limited_joints: tuple[int, ...] = LIMITED_JOINTS
    joint_limit_margin: float = 0.05
    joint_limit_hysteresis: float = 0.005
    torque_sensor_tolerance: float = 3.0
    torque_sensor_relative_tolerance: float = 0.25
    torque_frozen_ticks: int = 20
    ft_frozen_ticks: int = 20
    max_joint_speed: float = 8.0
    saturation_fraction: float = 0.99
    saturation_time: float = 0.05
    dt: float = 1e-3

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("kf_nominal", _vector("kf_nominal", self.kf_nominal, positive=True))
        put("torque_limit", _vector("torque_limit", self.torque_limit, positive=True))
        put("joint_lower", _vector("joint_lower", self.joint_lower))
        put("joint_upper", _vector("joint_upper", self.joint_upper))
        try:
            joints = tuple(int(j) for j in self.limited_joints)
        except (TypeError, ValueError) as exc:
            raise InvalidParameter(f"limited_joints must be joint numbers 1..7, got {self.limited_joints!r}") from exc
        if not joints or any(not 1 <= j <= N_JOINTS for j in joints) or len(set(joints)) != len(joints):
            raise InvalidParameter(f"limited_joints must be distinct joint numbers 1..7, got {self.limited_joints!r}")
        put("limited_joints", joints)
        idx = [j - 1 for j in joints]
        lo, hi = self.joint_lower[idx], self.joint_upper[idx]
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            raise InvalidParameter(f"limited joints {joints} need finite limits, got {lo.tolist()}, {hi.tolist()}")
        put("joint_limit_margin", _number("joint_limit_margin", self.joint_limit_margin, 0.0))
        if np.any(hi - lo <= 2.0 * self.joint_limit_margin):
            raise InvalidParameter("joint_upper - joint_lower must exceed twice joint_limit_margin "
                           f"on the limited joints, got ranges {(hi - lo).tolist()}")
        put("joint_limit_hysteresis",
            _number("joint_limit_hysteresis", self.joint_limit_hysteresis, 0.0))
        put("torque_sensor_tolerance",
            _number("torque_sensor_tolerance", self.torque_sensor_tolerance, 0.0, low_open=True))
        put("torque_sensor_relative_tolerance",
            _number("torque_sensor_relative_tolerance", self.torque_sensor_relative_tolerance, 0.0))
        put("torque_frozen_ticks", _count("torque_frozen_ticks", self.torque_frozen_ticks))
        put("ft_frozen_ticks", _count("ft_frozen_ticks", self.ft_frozen_ticks))
        put("max_joint_speed", _number("max_joint_speed", self.max_joint_speed, 0.0, low_open=True))
        put("saturation_fraction",
            _number("saturation_fraction", self.saturation_fraction, 0.0, 1.0, low_open=True))
        put("saturation_time", _number("saturation_time", self.saturation_time, 0.0))
        put("dt", _number("dt", self.dt, 0.0, 1.0, low_open=True))

    @property
    def saturation_ticks(self) -> int:
        """Saturated ticks in a row that are still tolerated [ticks]."""
        return int(round(self.saturation_time / self.dt))

    def replace(self, **changes) -> "FaultLimits":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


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
        self._tol = p.torque_sensor_tolerance
        self._rel = p.torque_sensor_relative_tolerance
        self._vmax = p.max_joint_speed
        self._vmax2 = p.max_joint_speed ** 2
        self._tol2 = p.torque_sensor_tolerance ** 2
        self._same = np.zeros(N_JOINTS, dtype=bool)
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
        self._sat_count = [0] * N_JOINTS
        self._tau_frozen_ticks = p.torque_frozen_ticks
        self._ft_frozen_ticks = p.ft_frozen_ticks
        self._tau_prev_list = [math.nan] * N_JOINTS
        self._tau_same = np.zeros(N_JOINTS, dtype=np.int64)
        self._tau_same_any = False
        self._ft_prev_norm2 = math.nan
        self._ft_same = 0
        self._a = np.zeros(N_JOINTS)
        self._b = np.zeros(N_JOINTS)
        self.kind: str | None = None
        self.warning: str | None = None

    def rearm(self, meas=None) -> None:
        """Forget counters; with ``meas``, accept joints already inside a
        limit margin as long as they go no deeper (see the module docstring)."""
        self._sat_count = [0] * N_JOINTS
        self._tau_prev_list = [math.nan] * N_JOINTS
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
            reason = self._saturation(tau_command)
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

    def _saturation(self, tau_command) -> str | None:
        levels = self._sat_level_list
        tau = tau_command.tolist() if isinstance(tau_command, np.ndarray) else list(tau_command)
        counts = self._sat_count
        saturated = False
        for i, (t, level) in enumerate(zip(tau, levels)):
            if t >= level or t <= -level:
                counts[i] += 1
                saturated = True
            elif counts[i]:
                counts[i] = 0
        if not saturated:
            return None
        j = max(range(N_JOINTS), key=counts.__getitem__)
        if counts[j] <= self._sat_ticks:
            return None
        self.kind = "saturation"
        return (f"torque saturation: joint {j + 1} at {tau[j]:.1f} N m "
                f"(limit {self.limits.torque_limit[j]:g} N m) for "
                f"{counts[j] * self.limits.dt * 1e3:.0f} ms")


# ---------------------------------------------------------------------------
# Injection
# ---------------------------------------------------------------------------

INJECTION_KINDS = (
    "torque_dropout", "torque_spike", "ft_disconnect", "wrench", "motor_torque", "divergence",
)
DROPOUT_MODES = ("nan", "frozen")
#: Force [N] of the ``divergence`` injection: absurd on purpose, so that
#: MuJoCo's state becomes non-finite within the tick.
DIVERGENCE_FORCE = 1e200
_DEFAULT_TICKS = {
    "torque_dropout": None, "ft_disconnect": None, "torque_spike": 1,
    "wrench": 500, "motor_torque": 500, "divergence": 1,
}


@dataclass(frozen=True, eq=False)
class InjectedFault:
    """One fault to inject; validated here, so that a caller thread learns of
    a bad request at once (``FaultInjector.inject`` builds one).

    Attributes:
        kind: one of ``INJECTION_KINDS``:
            ``torque_dropout`` (``joint``, ``mode`` "nan" or "frozen"),
            ``torque_spike`` (``joint``, ``value`` [N m] added to the reading),
            ``ft_disconnect`` (``mode`` "nan" or "frozen"),
            ``wrench`` (``wrench`` (6,) [N, N m] at {E}, world axes, added to
            the human wrench: a scripted push),
            ``motor_torque`` (``joint``, ``value`` [N m] added to the motor
            command: a scripted runaway motor),
            ``divergence`` (a ``DIVERGENCE_FORCE`` push that makes MuJoCo's
            state non-finite, i.e. a real ``SimulationDiverged``).
        joint: joint number 1..7 (torque_dropout, torque_spike, motor_torque).
        mode: "nan" or "frozen" (torque_dropout, ft_disconnect).
        value: torque [N m] (torque_spike: default 50; motor_torque: required).
        wrench: (6,) [N, N m] (wrench only).
        ticks: duration [ticks]; None lasts until cleared. Defaults: sensor
            dropouts until cleared, spike 1, wrench and motor_torque 500,
            divergence 1.
    """

    kind: str
    joint: int | None = None
    mode: str = "nan"
    value: float | None = None
    wrench: np.ndarray | None = None
    ticks: int | None = -1  # -1: the kind's default

    def __post_init__(self) -> None:
        put = lambda name, v: object.__setattr__(self, name, v)  # noqa: E731
        if self.kind not in INJECTION_KINDS:
            raise InvalidParameter(f"fault kind must be one of {INJECTION_KINDS}, got {self.kind!r}")
        needs_joint = self.kind in ("torque_dropout", "torque_spike", "motor_torque")
        if needs_joint:
            put("joint", _count("joint", self.joint, 1, N_JOINTS))
        elif self.joint is not None:
            raise InvalidParameter(f"{self.kind} takes no joint")
        if self.kind in ("torque_dropout", "ft_disconnect"):
            if self.mode not in DROPOUT_MODES:
                raise InvalidParameter(f"mode must be one of {DROPOUT_MODES}, got {self.mode!r}")
        if self.kind == "torque_spike":
            put("value", _number("value", 50.0 if self.value is None else self.value, -1e4, 1e4))
        elif self.kind == "motor_torque":
            if self.value is None:
                raise InvalidParameter("motor_torque needs a value [N m]")
            put("value", _number("value", self.value, -1e4, 1e4))
        elif self.value is not None:
            raise InvalidParameter(f"{self.kind} takes no value")
        if self.kind == "wrench":
            try:
                w = np.array(self.wrench, dtype=float)
            except (TypeError, ValueError) as exc:
                raise InvalidParameter(f"wrench must be 6 numbers, got {self.wrench!r}") from exc
            if w.shape != (6,) or not np.isfinite(w).all() or np.abs(w).max() > 1e5:
                raise InvalidParameter(f"wrench must be 6 finite numbers within 1e5, got {self.wrench!r}")
            w.setflags(write=False)
            put("wrench", w)
        elif self.wrench is not None:
            raise InvalidParameter(f"{self.kind} takes no wrench")
        ticks = _DEFAULT_TICKS[self.kind] if self.ticks == -1 else self.ticks
        if ticks is not None:
            ticks = _count("ticks", ticks, 1, 10**9)
        put("ticks", ticks)


class _Active:
    """An injected fault and its running state."""

    __slots__ = ("spec", "left", "frozen")

    def __init__(self, spec: InjectedFault) -> None:
        self.spec = spec
        self.left = spec.ticks
        self.frozen: np.ndarray | None = None


class FaultInjector:
    """Corrupts measurements and adds scripted inputs (see the module docstring).

    Each hook returns its argument unchanged (the same object) when nothing
    is injected, so the normal tick pays one attribute test per hook.
    Call ``tick()`` once per control tick, after the hooks.
    """

    def __init__(self) -> None:
        self._active: list[_Active] = []
        self._tau_scratch = np.zeros(N_JOINTS)

    @property
    def active(self) -> tuple[InjectedFault, ...]:
        return tuple(a.spec for a in self._active)

    def inject(self, kind: str | InjectedFault, **kw) -> InjectedFault:
        """Start injecting ``kind`` (see ``InjectedFault``); returns the spec."""
        spec = kind if isinstance(kind, InjectedFault) and not kw else InjectedFault(kind, **kw)
        self._active.append(_Active(spec))
        return spec

    def clear(self) -> None:
        """Stop every injection."""
        self._active.clear()

    def wrench(self, human: np.ndarray) -> np.ndarray:
        """The human wrench plus scripted pushes [N, N m] (6,)."""
        if not self._active:
            return human
        out = None
        for a in self._active:
            kind = a.spec.kind
            if kind == "wrench" or kind == "divergence":
                if out is None:
                    out = np.array(human, dtype=float)
                if kind == "wrench":
                    out += a.spec.wrench
                else:
                    out[:3] += DIVERGENCE_FORCE
        return human if out is None else out

    def command(self, tau: np.ndarray) -> np.ndarray:
        """The motor command plus scripted motor torques [N m] (7,)."""
        if not self._active:
            return tau
        out = None
        for a in self._active:
            if a.spec.kind == "motor_torque":
                if out is None:
                    out = np.array(tau, dtype=float)
                out[a.spec.joint - 1] += a.spec.value
        return tau if out is None else out

    def measurement(self, meas):
        """``meas`` with the injected sensor faults (a ``dataclasses.replace``)."""
        if not self._active:
            return meas
        tau = ft = None
        for a in self._active:
            s = a.spec
            if s.kind == "torque_dropout" or s.kind == "torque_spike":
                if tau is None:
                    tau = np.array(meas.tau_t)
                j = s.joint - 1
                if s.kind == "torque_spike":
                    tau[j] += s.value
                elif s.mode == "nan":
                    tau[j] = np.nan
                else:
                    if a.frozen is None:
                        a.frozen = np.array([meas.tau_t[j]])
                    tau[j] = a.frozen[0]
            elif s.kind == "ft_disconnect":
                if s.mode == "nan":
                    ft = (np.full(6, np.nan), np.full(6, np.nan))
                else:
                    if a.frozen is None:
                        a.frozen = np.concatenate([meas.ft_wrench, meas.ft_flange])
                    ft = (a.frozen[:6].copy(), a.frozen[6:].copy())
        changes = {}
        if tau is not None:
            tau.setflags(write=False)
            changes["tau_t"] = tau
        if ft is not None:
            for arr in ft:
                arr.setflags(write=False)
            changes["ft_wrench"], changes["ft_flange"] = ft
        return dataclasses.replace(meas, **changes) if changes else meas

    def tick(self) -> None:
        """Count down the timed injections (once per control tick)."""
        if not self._active:
            return
        keep = []
        for a in self._active:
            if a.left is not None:
                a.left -= 1
                if a.left <= 0:
                    continue
            keep.append(a)
        self._active = keep


__all__ = [
    "DIVERGENCE_FORCE", "FAULT_KINDS", "FaultInjector", "FaultLimits", "FaultMonitor",
    "GEN3_JOINT_LIMITS", "INJECTION_KINDS", "InjectedFault", "LIMITED_JOINTS",
]
