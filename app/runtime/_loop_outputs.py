"""``ControlLoop``'s outputs: the tick's record, the published snapshots, the
history and the recording (``app.runtime.loop``)."""

from __future__ import annotations

import io

import numpy as np

from controller.validation import finite_number

from app.plant import CONTROL_PERIOD

from .snapshot import Snapshot

_SNAPSHOT_EVERY = 10  # ticks between published snapshots (100 Hz)
_HISTORY_EVERY = 10  # ticks between history samples (100 Hz)
#: Snapshots kept for ``recent_snapshots`` (0.64 s at 100 Hz).
RECENT_SNAPSHOTS = 64


class LoopOutputs:
    """What :class:`~app.runtime.loop.ControlLoop` publishes and records (a part of
    it: its state is the loop's)."""

    def _log_tick(self, meas) -> None:
        sim = self.sim
        sim.meas = meas
        self._record.write(meas, sim)
        count = self._record.count
        if count % _HISTORY_EVERY == 0:
            self._history.write(meas, sim)
        if count % _SNAPSHOT_EVERY == 0:
            self._publish()

    def _publish(self) -> None:
        sim = self.sim
        meas = sim.meas
        # Inside every 10th tick: the statistics (~25 us) only every 100th,
        # which is still faster than the status line shows them.
        if self._publish_count % 10 == 0:
            self._tick_stats = self._pacer.tick_statistics()
        self._publish_count += 1
        tick_p50, tick_p99, rate = self._tick_stats
        pacer = self._pacer
        snap = Snapshot(
            t=meas.t,
            q=meas.q.copy(),
            link_poses=self._link_poses(),
            tool_position=meas.tool_position.copy(),
            tool_rotation=meas.tool_rotation.copy(),
            x_d=np.array(sim.x_d, dtype=float),
            trajectory_points=self._trajectory_points(),
            f_est=sim.f_est.copy(),
            f_true=meas.f_ext_true.copy(),
            f_sensor=meas.ft_wrench.copy(),
            f_human=sim.human.copy(),
            contact_force=meas.contact_wrench[:3].copy(),
            in_contact=bool(meas.in_contact),
            kf_hat=np.array(sim.controller.kf_hat, dtype=float),
            power_flows=dict(sim.controller.power_flows),
            admittance=sim.admittance,
            force_source=sim.force_source,
            rendering=sim.rendering.name,
            controller=sim.controller_name,
            scenario=sim.scenario,
            obstacle_enabled=bool(sim.plant.obstacle_enabled),
            obstacle_height=float(sim.plant.obstacle_height),
            dragging=self._drag.dragging,
            paused=self._paused,
            rate_hz=rate,
            tick_p50_us=tick_p50 * 1e6,
            tick_p99_us=tick_p99 * 1e6,
            real_time_factor=rate * CONTROL_PERIOD,
            missed_deadlines=pacer.missed_deadlines,
            longest_miss_burst=pacer.longest_miss_burst,
            dropped_ticks=pacer.dropped_ticks,
            warnings=tuple(self._warnings),
            fault=self._hold.reason,
            injected_faults=tuple(f.kind for f in self._injector.active),
            dq=meas.dq.copy(),
            phi=meas.phi.copy(),
            tau_t=meas.tau_t.copy(),
            tau_motor=np.array(sim.tau, dtype=float),
            stability=self._stability.state(),
            tared_at=(sim.tared_at["ft"], sim.tared_at["torque"]),
            taring=None if self._tare is None else self._tare.kind,
            posture=_posture_gains(sim.controller),
        )
        with self._snapshot_lock:
            self._snapshot = snap
            self._recent.append(snap)

    def _trajectory_points(self) -> np.ndarray:
        if self.sim.scenario != "trajectory":
            return np.zeros((0, 3))
        if self._traj_cache[0] is not self.sim.trajectory:
            self._traj_cache = (self.sim.trajectory, self.sim.trajectory.points())
        return self._traj_cache[1]

    def snapshot(self) -> Snapshot:
        with self._snapshot_lock:
            return self._snapshot

    def recent_snapshots(self) -> tuple[Snapshot, ...]:
        """The last ``RECENT_SNAPSHOTS`` published snapshots, oldest first
        (a reader that polls less often than 100 Hz still sees each one)."""
        with self._snapshot_lock:
            return tuple(self._recent)

    def history(self, seconds: float) -> dict[str, np.ndarray]:
        """Recent 100 Hz samples for plots (a copy; ``record.HISTORY_FIELDS``)."""
        seconds = finite_number(seconds, "history seconds", 0.0)
        return self._history.latest(int(seconds * 1000 / _HISTORY_EVERY))

    def record(self, seconds: float) -> bytes:
        """The last ``seconds`` of full-rate data as an .npz file (bytes;
        ``record.RECORD_FIELDS``)."""
        seconds = finite_number(seconds, "record length [s]", 0.0, self.config.record_seconds,
                                low_open=True)
        buf = io.BytesIO()
        np.savez_compressed(buf, robot=self.sim.robot.name,
                            **self._record.latest(int(seconds * 1000)))
        return buf.getvalue()


def _posture_gains(controller) -> tuple[float, float] | None:
    """(k_p [1/s], k_v [-]) the controller's posture term is going to, None without one."""
    posture = getattr(controller, "posture", None)
    return None if posture is None else posture.target
