"""Realistic sensing of the plant (``simulation.ideal_sensors=False``).

``RealisticSensors`` holds the sensors' state; its compiled kernel
``realistic_readings`` runs on the plant's per-tick buffer (``sensors.SLICES``) and turns the ideal sample written by
``kernels.read_sensors`` into what a Gen3 with an Axia80 reports:

* encoders: ``q``, ``phi`` quantised at the encoder resolution; ``dq``,
  ``dphi`` differenced from the quantised positions over one tick and
  low-passed (first order, ``encoders.velocity_cutoff_hz``), as a drive computes them;
* joint torque sensors: the true spring torque plus a seeded constant bias,
  a slow first-order Gauss-Markov drift and the white noise, quantised;
* wrist F/T sensor: the wrench the gripper really puts on the flange,
  ``F_ext + m g - m a_c`` (and its moment, with ``I alpha + w x I w``), minus
  a *static* load compensation with the nominal gripper mass and centre of
  mass, plus a seeded bias and the noise, quantised and low-passed. The
  gripper's inertial force and its mass error therefore show in the reading.

State (filters, previous samples, drift) advances only when ``advance`` is
True (``Gen3Plant.step``); ``measure()`` re-reads the same sample.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from controller.bound_arrays import ArrayTable, f8_1d, f8_2d
from controller.model import RigidBodyParameters

from .parameters import PlantParameters
from .sensors import SLICES

_Q, _PHI = SLICES["q"].start, SLICES["phi"].start
_DQ, _DPHI = SLICES["dq"].start, SLICES["dphi"].start
_TAU_T, _TAU_TRUE = SLICES["tau_t"].start, SLICES["tau_t_true"].start
_FT_WRENCH, _FT_FLANGE = SLICES["ft_wrench"].start, SLICES["ft_flange"].start
_TOOL_ROT = SLICES["tool_rotation"].start
_TOOL_VEL = SLICES["tool_velocity"].start
#: Gravity [m/s^2] in world axes (z up).
_GRAVITY_Z = -9.81

#: Random rows drawn at once for the drift (one row of n per tick).
DRIFT_BLOCK = 1000


@njit(cache=True)
def quantise(x: float, step: float) -> float:
    """``x`` rounded to the nearest multiple of ``step`` (unchanged if ``step <= 0``)."""
    if step <= 0.0:
        return x
    return step * math.floor(x / step + 0.5)


@njit(cache=True)
def first_order_alpha(cutoff_hz: float, dt: float) -> float:
    """Gain ``a`` of ``y += a (x - y)``: the exact discretisation of ``1 / (1 + s / w_c)``."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


@njit(cache=True)
def realistic_readings(buf, joint_state, enc_prev, enc_filt, ft_state, primed, advance,
                       encoder_resolution, velocity_alpha, torque_resolution, drift_decay,
                       drift_scale, drift_noise, row, grip_mass, grip_com, grip_inertia,
                       nominal_mass, nominal_com, ft_resolution, ft_alpha, dt, tool_offset, work):
    """Overwrite the ideal encoders, torque sensors and F/T reading in ``buf``.

    Args:
        buf: the per-tick buffer after ``read_sensors`` (true positions and
            velocities, ``tau_t`` = true + white noise, ``ft_flange`` = the
            external wrench at the flange + white noise).
        joint_state: (2, n) rows bias [N m], drift [N m] of the torque sensors.
        enc_prev, enc_filt: (2, n) previous quantised ``q``/``phi`` [rad]
            and filtered ``dq``/``dphi`` [rad/s].
        ft_state: (4, 6) rows F/T bias, filter output (flange axes), previous
            COM velocity and angular velocity, their differences (world axes).
        primed: (1,) 0 right after a reset (the filters start from the
            current sample), set to 1 here.
        advance: advance filters and drift (a new tick) or re-read.
        encoder_resolution: (2,) link and motor steps [rad].
        velocity_alpha, ft_alpha: first-order filter gains [-].
        torque_resolution: (n,) [N m]; drift_decay, drift_scale: Gauss-Markov
            ``d = decay d + scale w`` with ``w = drift_noise[row]``.
        grip_mass, grip_com, grip_inertia: the true gripper [kg], its COM in
            the flange frame [m] (3,), inertia about the COM, flange axes
            [kg m^2] (3, 3); nominal_mass, nominal_com: the compensated load.
        ft_resolution: (2,) force [N] and moment [N m] steps.
        dt: the tick [s].
        tool_offset: {E} along the flange z [m].
        work: (11, 6) scratch rows, overwritten (the kernel allocates nothing).
    """
    first = primed[0] == 0.0
    n_joints = joint_state.shape[1]
    step = advance and not first
    # -- encoders: quantised positions, differenced and low-passed velocities
    for side in range(2):
        pos0 = _Q if side == 0 else _PHI
        vel0 = _DQ if side == 0 else _DPHI
        for i in range(n_joints):
            measured = quantise(buf[pos0 + i], encoder_resolution[side])
            if first:
                enc_filt[side, i] = buf[vel0 + i]
            elif step:
                raw = (measured - enc_prev[side, i]) / dt
                enc_filt[side, i] += velocity_alpha * (raw - enc_filt[side, i])
            enc_prev[side, i] = measured
            buf[pos0 + i] = measured
            buf[vel0 + i] = enc_filt[side, i]
    # -- joint torque sensors: bias + drift + noise, quantised
    for i in range(n_joints):
        if step:
            joint_state[1, i] = drift_decay * joint_state[1, i] + drift_scale * drift_noise[row, i]
        buf[_TAU_T + i] = quantise(buf[_TAU_T + i] + joint_state[0, i] + joint_state[1, i],
                                   torque_resolution[i])
    # -- F/T sensor: the gripper's true load minus a static compensation
    rot = buf[_TOOL_ROT:_TOOL_ROT + 9]  # world_R_flange, row-major
    arm = work[0]  # from {E} to the gripper COM, world axes
    for j in range(3):
        arm[j] = (rot[3 * j] * grip_com[0] + rot[3 * j + 1] * grip_com[1]
                  + rot[3 * j + 2] * (grip_com[2] - tool_offset))
    w = buf[_TOOL_VEL + 3:_TOOL_VEL + 6]
    kin = work[1]
    kin[0] = buf[_TOOL_VEL + 0] + w[1] * arm[2] - w[2] * arm[1]
    kin[1] = buf[_TOOL_VEL + 1] + w[2] * arm[0] - w[0] * arm[2]
    kin[2] = buf[_TOOL_VEL + 2] + w[0] * arm[1] - w[1] * arm[0]
    for j in range(3):
        kin[3 + j] = w[j]
    for j in range(6):
        if first:
            ft_state[3, j] = 0.0
        elif step:
            ft_state[3, j] = (kin[j] - ft_state[2, j]) / dt
        ft_state[2, j] = kin[j]
    # Flange axes: gravity, COM acceleration, angular velocity and acceleration.
    g_f, a_f, w_f, al_f = work[2], work[3], work[4], work[5]
    for j in range(3):
        g_f[j] = rot[3 * 2 + j] * _GRAVITY_Z
        a_f[j] = rot[j] * ft_state[3, 0] + rot[3 + j] * ft_state[3, 1] + rot[6 + j] * ft_state[3, 2]
        w_f[j] = rot[j] * w[0] + rot[3 + j] * w[1] + rot[6 + j] * w[2]
        al_f[j] = rot[j] * ft_state[3, 3] + rot[3 + j] * ft_state[3, 4] + rot[6 + j] * ft_state[3, 5]
    load, comp, iw, ial = work[6], work[7], work[8], work[9]
    for j in range(3):
        iw[j] = grip_inertia[j, 0] * w_f[0] + grip_inertia[j, 1] * w_f[1] + grip_inertia[j, 2] * w_f[2]
        ial[j] = (grip_inertia[j, 0] * al_f[0] + grip_inertia[j, 1] * al_f[1]
                  + grip_inertia[j, 2] * al_f[2])
    for j in range(3):
        load[j] = grip_mass * (g_f[j] - a_f[j])
        comp[j] = nominal_mass * g_f[j]
    for j in range(3):
        k, m = (j + 1) % 3, (j + 2) % 3
        # Moment about the flange: c x f - (I alpha + w x I w), minus c_nom x f_comp.
        load[3 + j] = (grip_com[k] * load[m] - grip_com[m] * load[k]
                       - ial[j] - (w_f[k] * iw[m] - w_f[m] * iw[k])
                       - (nominal_com[k] * comp[m] - nominal_com[m] * comp[k]))
    for j in range(3):
        load[j] -= comp[j]
    for j in range(6):
        raw = quantise(buf[_FT_FLANGE + j] + load[j] + ft_state[0, j], ft_resolution[j // 3])
        if first:
            ft_state[1, j] = raw
        elif step:
            ft_state[1, j] += ft_alpha * (raw - ft_state[1, j])
        buf[_FT_FLANGE + j] = ft_state[1, j]
    # The same reading at {E}, world axes: f = R f_s, n = R (n_s + [L f_sy, -L f_sx, 0]).
    fs = ft_state[1]
    n_e = work[10]
    n_e[0] = fs[3] + tool_offset * fs[1]
    n_e[1] = fs[4] - tool_offset * fs[0]
    n_e[2] = fs[5]
    for j in range(3):
        f = 0.0
        n = 0.0
        for k in range(3):
            f += rot[3 * j + k] * fs[k]
            n += rot[3 * j + k] * n_e[k]
        buf[_FT_WRENCH + j] = f
        buf[_FT_WRENCH + 3 + j] = n
    primed[0] = 1.0


@njit(cache=True)
def realistic_readings_bound(t, advance, velocity_alpha, drift_decay, drift_scale, row,
                             grip_mass, nominal_mass, ft_alpha, dt, tool_offset):
    """``realistic_readings`` on the arrays bound in ``t`` (``controller.bound_arrays``;
    rows: buf, joint_state, enc_prev, enc_filt, ft_state, primed,
    encoder_resolution, torque_resolution, drift_noise, grip_com, grip_inertia,
    nominal_com, ft_resolution, work)."""
    realistic_readings(f8_1d(t, 0), f8_2d(t, 1), f8_2d(t, 2), f8_2d(t, 3), f8_2d(t, 4),
                       f8_1d(t, 5), advance, f8_1d(t, 6), velocity_alpha, f8_1d(t, 7),
                       drift_decay, drift_scale, f8_2d(t, 8), row, grip_mass, f8_1d(t, 9),
                       f8_2d(t, 10), nominal_mass, f8_1d(t, 11), f8_1d(t, 12), ft_alpha, dt,
                       tool_offset, f8_2d(t, 13))


class RealisticSensors:
    """State and settings of the realistic sensors of one plant.

    Random numbers come from streams of their own, seeded by ``simulation.noise_seed``:
    the torque-sensor bias from ``default_rng([seed, 2])`` and the F/T bias
    from ``default_rng([seed, 3])`` (drawn at ``reset``), the drift from
    ``default_rng([seed, 1])`` in blocks, so tick k's drift depends only on the
    seed and k (as the white noise does).

    Args:
        params: the plant's parameters.
        gripper: the true gripper (mass, COM, inertia in the flange frame).
        gripper_nominal: the nominal gripper the static compensation uses.
        dt: the tick [s].
        tool_offset: {E} along the flange z [m] (the robot description's; the Gen3's by default).
    """

    def __init__(self, params: PlantParameters, gripper: RigidBodyParameters,
                 gripper_nominal: RigidBodyParameters, dt: float,
                 tool_offset: float | None = None) -> None:
        p = self.params = params
        self.dt = dt
        if tool_offset is None:
            from controller.robot import load_robot

            tool_offset = load_robot("gen3").tool_offset
        self._tool_offset = float(tool_offset)
        n = self._n = p.n_joints
        self._encoder_resolution = np.array([p.encoders.link_resolution, p.encoders.motor_resolution])
        self._velocity_alpha = first_order_alpha(p.encoders.velocity_cutoff_hz, dt)
        self._ft_alpha = first_order_alpha(p.ft_sensor.cutoff_hz, dt)
        self._torque_resolution = np.array(p.torque_sensors.resolution)
        self._drift_decay = math.exp(-dt / p.torque_sensors.drift_time)
        self._drift_scale = p.torque_sensors.drift * math.sqrt(1.0 - self._drift_decay**2)
        self._ft_resolution = np.array([p.ft_sensor.force_resolution, p.ft_sensor.torque_resolution])
        self._grip = (float(gripper.mass), np.array(gripper.com, dtype=float),
                      np.array(gripper.inertia_com, dtype=float))
        self._nominal = (float(gripper_nominal.mass), np.array(gripper_nominal.com, dtype=float))
        self._joint_state = np.zeros((2, n))
        self._enc_prev = np.zeros((2, n))
        self._enc_filt = np.zeros((2, n))
        self._ft_state = np.zeros((4, 6))
        self._ft_zero = np.zeros(6)
        self._primed = np.zeros(1)
        self._work = np.zeros((11, 6))
        self._drift = np.zeros((DRIFT_BLOCK, n))  # drawn per block by read()
        self._arrays: ArrayTable | None = None
        self.reset()

    def bind(self, buf: np.ndarray) -> None:
        """Bind the plant's per-tick buffer and this object's arrays once, for ``read_bound``."""
        self._arrays = ArrayTable(
            buf, self._joint_state, self._enc_prev, self._enc_filt, self._ft_state, self._primed,
            self._encoder_resolution, self._torque_resolution, self._drift, self._grip[1],
            self._grip[2], self._nominal[1], self._ft_resolution, self._work)

    @property
    def torque_bias(self) -> np.ndarray:
        """The torque sensors' constant bias [N m] (n,) (a copy)."""
        return self._joint_state[0].copy()

    @property
    def ft_bias(self) -> np.ndarray:
        """The F/T sensor's bias, flange axes [N, N m] (6,) (a copy), before any ``zero_ft``."""
        return self._ft_state[0] + self._ft_zero

    @property
    def ft_zero(self) -> np.ndarray:
        """What ``zero_ft`` takes off the raw reading, flange axes [N, N m] (6,) (a copy)."""
        return self._ft_zero.copy()

    def zero_ft(self, offset: np.ndarray) -> None:
        """Subtract ``offset`` (6,) from the raw F/T reading from now on (the
        sensor's bias command); the filter's state moves with it, so the
        reading steps at once instead of settling. ``reset`` clears it."""
        self._ft_zero += offset
        self._ft_state[0] -= offset
        self._ft_state[1] -= offset

    def reset(self) -> None:
        """New power-up: biases drawn, drift at its stationary spread, filters empty."""
        p = self.params
        seed = p.simulation.noise_seed
        self._joint_state[0] = np.random.default_rng([seed, 2]).uniform(
            -p.torque_sensors.bias, p.torque_sensors.bias, self._n)
        self._drift_rng = np.random.default_rng([seed, 1])
        self._joint_state[1] = p.torque_sensors.drift * self._drift_rng.standard_normal(self._n)
        ft = np.random.default_rng([seed, 3]).uniform(-1.0, 1.0, 6)
        self._ft_state[:] = 0.0
        self._ft_zero[:] = 0.0
        self._ft_state[0, :3] = ft[:3] * p.ft_sensor.force_bias
        self._ft_state[0, 3:] = ft[3:] * p.ft_sensor.torque_bias
        self._primed[0] = 0.0
        self._block = -1

    def _drift_row(self, tick: int) -> int:
        block, row = divmod(tick, DRIFT_BLOCK)
        while self._block < block:
            self._drift = self._drift_rng.standard_normal((DRIFT_BLOCK, self._n))
            if self._arrays is not None:
                self._arrays.rebind(8, self._drift)
            self._block += 1
        return row

    def read_bound(self, tick: int, advance: bool) -> None:
        """``read(buf, tick, advance)`` on the buffer of the last ``bind``."""
        row = self._drift_row(tick)
        realistic_readings_bound(
            self._arrays.table, advance, self._velocity_alpha, self._drift_decay,
            self._drift_scale, row, self._grip[0], self._nominal[0], self._ft_alpha, self.dt,
            self._tool_offset)

    def read(self, buf: np.ndarray, tick: int, advance: bool) -> None:
        """Turn the ideal sample of tick ``tick`` in ``buf`` into the realistic one."""
        row = self._drift_row(tick)
        realistic_readings(
            buf, self._joint_state, self._enc_prev, self._enc_filt, self._ft_state,
            self._primed, advance, self._encoder_resolution, self._velocity_alpha,
            self._torque_resolution, self._drift_decay, self._drift_scale, self._drift, row,
            *self._grip, *self._nominal, self._ft_resolution, self._ft_alpha, self.dt,
            self._tool_offset, self._work,
        )
