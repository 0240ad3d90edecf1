"""Compiled (numba) per-tick kernels of the plant.

They read and write the per-tick buffer at the offsets of
``app.plant.sensors.SLICES`` and allocate nothing: ``apply_inputs`` checks,
saturates and holds the inputs of a tick, ``read_sensors`` fills one sample
(encoders, torque sensors, tool state, contact, F/T). Inputs are trusted
(shapes checked by the caller); they are for the 1 kHz tick only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from controller.bound_arrays import f8_1d, f8_2d, f8_3d, i8_2d

from .contact import penalty_contact
from .sensors import SLICES

_Q, _PHI = SLICES["q"].start, SLICES["phi"].start
_DQ, _DPHI = SLICES["dq"].start, SLICES["dphi"].start
_TAU_T, _TAU_TRUE = SLICES["tau_t"].start, SLICES["tau_t_true"].start
_TAU_MOTOR = SLICES["tau_motor"].start
_FT_WRENCH, _FT_FLANGE = SLICES["ft_wrench"].start, SLICES["ft_flange"].start
_F_EXT, _HUMAN = SLICES["f_ext_true"].start, SLICES["human_wrench"].start
_CONTACT = SLICES["contact_wrench"].start
_TOOL_POS, _TOOL_ROT = SLICES["tool_position"].start, SLICES["tool_rotation"].start
_TOOL_VEL = SLICES["tool_velocity"].start


@njit(cache=True)
def all_finite(x: np.ndarray) -> bool:
    """Whether every element of the 1-D array ``x`` is finite."""
    for v in x:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def apply_inputs(tau: np.ndarray, human: np.ndarray, limit: np.ndarray, ctrl: np.ndarray,
                 buf: np.ndarray) -> bool:
    """Saturate ``tau`` at ``+-limit`` into ``ctrl`` and the buffer's
    ``tau_motor``, hold ``human``, and set ``f_ext = human + contact``.

    Returns False, and writes nothing, if an input is not finite.
    """
    if not (all_finite(tau) and all_finite(human)):
        return False
    for i in range(tau.shape[0]):
        applied = max(min(tau[i], limit[i]), -limit[i])
        ctrl[i] = applied
        buf[_TAU_MOTOR + i] = applied
    for i in range(6):
        buf[_HUMAN + i] = human[i]
        buf[_F_EXT + i] = human[i] + buf[_CONTACT + i]
    return True


@njit(cache=True)
def read_sensors(qpos, qvel, adr, stiffness, site_xpos, site_xmat, site, jac, noise_tau,
                 noise_flange, noise_tool, row, enabled, height, k_contact, d_contact,
                 mu_contact, tool_offset, buf) -> bool:
    """All sensors of one sample into the buffer; returns ``in_contact``.

    Encoders (``adr`` rows: q qpos, phi qpos, q dof, phi dof addresses);
    torque sensors ``k_f (phi - q)`` plus noise row ``row``; tool pose from
    site ``site`` and twist ``J qvel`` (world axes); the contact wrench and
    ``f_ext = human + contact``; the F/T reading at the flange (flange axes)
    ``f_s = R^T f``, ``n_s = R^T (n_E + r x f)`` with ``r = R [0, 0, L]``
    ({E} is ``L = tool_offset`` [m] along the flange z, same axes), i.e.
    ``n_s = R^T n_E + [-L f_sy, L f_sx, 0]``, plus noise; and the same
    reading at {E}, world axes: ``f_ext`` plus the noise carried back
    through the inverse transform (prepared per block in ``noise_tool``).
    """
    n = adr.shape[1]
    for i in range(n):
        q = qpos[adr[0, i]]
        phi = qpos[adr[1, i]]
        buf[_Q + i] = q
        buf[_PHI + i] = phi
        buf[_DQ + i] = qvel[adr[2, i]]
        buf[_DPHI + i] = qvel[adr[3, i]]
        tau = (phi - q) * stiffness[i]
        buf[_TAU_TRUE + i] = tau
        buf[_TAU_T + i] = tau + noise_tau[row, i]
    rot = site_xmat[site]  # world_R_E, row-major (3, 3) as 9 values
    for i in range(3):
        buf[_TOOL_POS + i] = site_xpos[site, i]
    for i in range(9):
        buf[_TOOL_ROT + i] = rot[i]
    for i in range(6):
        v = 0.0
        for j in range(qvel.shape[0]):
            v += jac[i, j] * qvel[j]
        buf[_TOOL_VEL + i] = v
    in_contact = penalty_contact(
        buf[_TOOL_POS:_TOOL_POS + 3], buf[_TOOL_VEL:_TOOL_VEL + 6], enabled, height,
        k_contact, d_contact, mu_contact, buf[_CONTACT:_CONTACT + 6],
    )
    for i in range(6):
        buf[_F_EXT + i] = buf[_HUMAN + i] + buf[_CONTACT + i]
    for h in range(2):  # force, then moment
        for j in range(3):
            flange = 0.0  # (R^T x)_j
            world = 0.0  # (R e)_j, e the noise at {E} in flange axes
            for k in range(3):
                flange += buf[_F_EXT + 3 * h + k] * rot[3 * k + j]
                world += noise_tool[row, h, k] * rot[3 * j + k]
            buf[_FT_FLANGE + 3 * h + j] = flange
            buf[_FT_WRENCH + 3 * h + j] = world + buf[_F_EXT + 3 * h + j]
    buf[_FT_FLANGE + 3] -= tool_offset * buf[_FT_FLANGE + 1]
    buf[_FT_FLANGE + 4] += tool_offset * buf[_FT_FLANGE + 0]
    for i in range(6):
        buf[_FT_FLANGE + i] += noise_flange[row, i]
    return in_contact


@njit(cache=True)
def read_sensors_bound(t, site, row, enabled, height, k_contact, d_contact, mu_contact,
                       tool_offset) -> bool:
    """``read_sensors`` on the arrays bound in ``t`` (``controller.bound_arrays``; rows:
    qpos, qvel, adr, stiffness, site_xpos, site_xmat, jac, noise_tau, noise_flange,
    noise_tool, buf)."""
    return read_sensors(f8_1d(t, 0), f8_1d(t, 1), i8_2d(t, 2), f8_1d(t, 3), f8_2d(t, 4),
                        f8_2d(t, 5), site, f8_2d(t, 6), f8_2d(t, 7), f8_2d(t, 8), f8_3d(t, 9),
                        row, enabled, height, k_contact, d_contact, mu_contact, tool_offset,
                        f8_1d(t, 10))
