"""Tare: zero the wrist F/T sensor and the joint torque sensors at the current pose, at rest.

An integrator zeroes a robot's sensors at a known pose with nothing touching
the tool: the F/T sensor's reading there is its bias plus what the static
tool-load compensation gets wrong (the gripper's true mass and centre of mass
against the nominal ones, ``app.plant.sensor_models``); the torque sensors'
reading minus the model's gravity is their bias plus the model's gravity
error. ``TareAverage`` averages the reading over a short window at rest and
``apply_tare`` takes the mean off every later reading:

``"ft"``
    the mean raw reading in the flange frame (``Measurement.ft_flange``) is
    subtracted inside the sensor (``Gen3Plant.zero_ft_sensor``), as an
    Axia80's bias command does, so every consumer of ``ft_wrench`` (the
    sensor force source, the dashboard's arrow, the logs) reads the zeroed
    value. It holds at this pose: the load error is gravity, which turns
    with the flange.
``"torque"``
    ``mean(tau_t) - G_obs(q)`` becomes ``Simulation.torque_offset``, as
    ``SimulationConfig.torque_tare_s`` does at reset.

Refused (``RefusedCommand``, with the reason) while the arm moves (a joint
faster than ``REST_JOINT_SPEED`` or the tool faster than ``REST_TOOL_SPEED``),
while it is pushed (a human or scripted wrench) or while it follows the
trajectory; a motion that starts during the window aborts it the same way.
A torque window whose reading still changes is refused at its end: a torque
sensor reads what its joint holds, and a loop still settling (creeping far
below the speeds above) changes that, so the offset would take in a torque
that is gone a moment later. "Changes" is the mean of the window's second
half against its first by more than ``REST_TORQUE_TREND`` standard deviations
of that difference under the sensor's noise and quantisation alone.
"""

from __future__ import annotations

import numpy as np

from controller.errors import RefusedCommand
from controller.validation import choice, finite_number

TARE_KINDS = ("ft", "torque")
#: What each kind zeroes, for messages.
TARE_NAMES = {"ft": "F/T sensor", "torque": "joint torque sensors"}
#: Fastest joint (link or motor) at rest [rad/s].
REST_JOINT_SPEED = 0.02
#: Fastest tool at rest [m/s].
REST_TOOL_SPEED = 0.005
#: Default averaging window [s].
DEFAULT_TARE_S = 0.1
#: Largest change of a joint's mean torque from the first half of the window
#: to the second [standard deviations of that change under the sensor's
#: noise and quantisation] still at rest (docs/dashboard.md, "Tare").
REST_TORQUE_TREND = 6.0
#: The smallest such change refused [N m], for a sensor without noise or quantisation.
REST_TORQUE_TREND_FLOOR = 1e-3


def motion_refusal(sim, meas, kind: str) -> str | None:
    """Why ``kind`` cannot be zeroed now (the arm moves or is pushed), or None."""
    what = TARE_NAMES[kind]
    if np.any(sim.human != 0.0):
        return (f"{what} not zeroed: the arm is pushed ({np.linalg.norm(sim.human[:3]):.1f} N); "
                f"release the drag or wait for the push to end")
    if sim.scenario != "free_drag":
        return f"{what} not zeroed: the arm follows the {sim.scenario} scenario; switch to free drag"
    speed = max(float(np.abs(meas.dq).max()), float(np.abs(meas.dphi).max()))
    if speed > REST_JOINT_SPEED:
        return (f"{what} not zeroed: the arm moves (a joint at {speed:.3f} rad/s > "
                f"{REST_JOINT_SPEED:g} rad/s); wait until it is at rest")
    tool = float(np.linalg.norm(meas.tool_velocity[:3]))
    if tool > REST_TOOL_SPEED:
        return (f"{what} not zeroed: the tool moves ({tool * 1e3:.1f} mm/s > "
                f"{REST_TOOL_SPEED * 1e3:g} mm/s); wait until it is at rest")
    return None


class TareAverage:
    """The running mean of one kind's reading over ``seconds`` of ticks.

    ``add(sim, meas)`` once per tick returns a refusal (the window is
    aborted) or None; ``done`` once the window is full.
    """

    def __init__(self, kind: str, seconds: float = DEFAULT_TARE_S, dt: float = 1e-3,
                 n_joints: int = 7) -> None:
        self.kind = choice(kind, "tare kind", TARE_KINDS)
        self.seconds = finite_number(seconds, "tare window [s]", 0.0, 5.0, low_open=True)
        self.ticks = max(1, int(round(self.seconds / dt)))
        self.count = 0
        self._sum = np.zeros(6 if kind == "ft" else n_joints)
        self._first_half = np.zeros_like(self._sum)  # the sum over the first ticks // 2
        self._q = np.zeros(n_joints)

    @property
    def done(self) -> bool:
        return self.count >= self.ticks

    def add(self, sim, meas) -> str | None:
        reason = motion_refusal(sim, meas, self.kind)
        if reason is not None:
            return reason.replace("not zeroed", "zeroing aborted")
        self._sum += meas.ft_flange if self.kind == "ft" else meas.tau_t
        self._q += meas.q
        self.count += 1
        if self.count == self.ticks // 2:
            self._first_half[:] = self._sum
        if self.done and self.kind == "torque":
            return self._settling(sim)
        return None

    def _settling(self, sim) -> str | None:
        """Why the torque window was not at rest (module docstring), or None."""
        first = self.ticks // 2
        if first == 0:
            return None  # one tick: no trend to see
        second = self.ticks - first
        change = np.abs((self._sum - self._first_half) / second - self._first_half / first)
        sensors = sim.plant.params.torque_sensors
        n = change.size
        resolution = np.asarray(sensors.resolution, dtype=float)[:n]
        sigma = np.sqrt(sensors.noise ** 2 + resolution ** 2 / 12.0) * np.sqrt(1 / first + 1 / second)
        limit = np.maximum(REST_TORQUE_TREND * sigma, REST_TORQUE_TREND_FLOOR)
        j = int(np.argmax(change / limit))
        if change[j] <= limit[j]:
            return None
        return (f"{TARE_NAMES['torque']} zeroing aborted: the readings still change (joint "
                f"{j + 1} by {change[j]:.3f} N m over the window, > {limit[j]:.3f} N m at rest); "
                f"the loop is still settling, wait until it is at rest")

    def mean(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean reading and mean link position [rad] of the window."""
        return self._sum / self.count, self._q / self.count


def apply_tare(sim, average: TareAverage) -> str:
    """Zero ``sim``'s sensors by ``average`` (module docstring); returns what was done."""
    reading, q = average.mean()
    if average.kind == "ft":
        sim.plant.zero_ft_sensor(reading)
        detail = (f"offset {np.linalg.norm(reading[:3]):.2f} N, "
                  f"{np.linalg.norm(reading[3:]) * 1e3:.1f} mN m (flange frame)")
    else:
        offset = reading - sim.observer_gravity(q)
        sim.torque_offset = offset
        detail = f"offsets up to {np.abs(offset).max():.3f} N m"
    sim.tared_at[average.kind] = float(sim.meas.t)
    return (f"{TARE_NAMES[average.kind]} zeroed at t = {sim.meas.t:.2f} s over "
            f"{average.seconds:g} s at rest: {detail}")


def refuse_tare(sim, kind: str) -> None:
    """``InvalidParameter`` for an unknown ``kind``; ``RefusedCommand`` if it
    cannot be zeroed now (ideal F/T sensor, motion, push)."""
    choice(kind, "tare kind", TARE_KINDS)
    if kind == "ft" and sim.plant.sensors is None:
        raise RefusedCommand("F/T sensor not zeroed: the ideal sensor (simulation.ideal_sensors) "
                             "has no bias or tool-load error")
    reason = motion_refusal(sim, sim.meas, kind)
    if reason is not None:
        raise RefusedCommand(reason)


__all__ = ["DEFAULT_TARE_S", "REST_JOINT_SPEED", "REST_TOOL_SPEED", "REST_TORQUE_TREND",
           "REST_TORQUE_TREND_FLOOR", "TARE_KINDS", "TARE_NAMES", "TareAverage", "apply_tare",
           "motion_refusal", "refuse_tare"]
