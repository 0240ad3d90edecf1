"""Fault injection for the 1 kHz loop (pure logic, no threads): :class:`FaultInjector`.

Where it sits in one tick of :class:`app.runtime.loop.ControlLoop`::

    human   = injector.wrench(human_wrench)         scripted pushes are added
    tau_cmd = injector.command(controller torque)   scripted motor torques are added
    meas    = injector.measurement(plant.step(tau_cmd, human))   sensors corrupted

The plant itself stays clean: every injected sensor fault is a
``dataclasses.replace`` of its :class:`~app.plant.Measurement`, and every
injected physical fault goes through the plant's ordinary inputs (motor
torque, external wrench at {E}). An idle injector's hooks return their
argument (one attribute test each).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from controller.errors import InvalidParameter
from controller.validation import choice, finite_number, finite_vector, whole_number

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
        choice(self.kind, "fault kind", INJECTION_KINDS)
        needs_joint = self.kind in ("torque_dropout", "torque_spike", "motor_torque")
        if needs_joint:
            # 1..7: any shipped arm's joint; one past the arm's last is refused by the hook.
            put("joint", whole_number(self.joint, "joint", 1, 7))
        elif self.joint is not None:
            raise InvalidParameter(f"{self.kind} takes no joint")
        if self.kind in ("torque_dropout", "ft_disconnect"):
            choice(self.mode, "mode", DROPOUT_MODES)
        if self.kind == "torque_spike":
            put("value", finite_number(50.0 if self.value is None else self.value, "value", -1e4, 1e4))
        elif self.kind == "motor_torque":
            if self.value is None:
                raise InvalidParameter("motor_torque needs a value [N m]")
            put("value", finite_number(self.value, "value", -1e4, 1e4))
        elif self.value is not None:
            raise InvalidParameter(f"{self.kind} takes no value")
        if self.kind == "wrench":
            w = finite_vector(self.wrench, "wrench [N, N m]", 6, low=-1e5, high=1e5)
            w.setflags(write=False)
            put("wrench", w)
        elif self.wrench is not None:
            raise InvalidParameter(f"{self.kind} takes no wrench")
        ticks = _DEFAULT_TICKS[self.kind] if self.ticks == -1 else self.ticks
        if ticks is not None:
            ticks = whole_number(ticks, "ticks", 1)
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


__all__ = ["DIVERGENCE_FORCE", "DROPOUT_MODES", "FaultInjector", "INJECTION_KINDS", "InjectedFault"]
