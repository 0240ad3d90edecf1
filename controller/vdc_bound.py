"""The VDC chain's per-tick kernels with their arrays bound once (``controller.bound_arrays``).

``joint_kinematics_bound(table, q)`` is ``vdc_kernels._joint_kinematics`` and
``chain_step_bound(table, dq)`` is ``vdc_kernels._chain_step`` on the arrays
``VdcChain`` binds in its argument order (without ``q``, ``dq``): the same
kernels on the same memory, for one unboxed array instead of 15 or 30.
"""

from __future__ import annotations

from numba import njit

from .bound_arrays import f8_1d, f8_2d, f8_3d
from .vdc_kernels import _chain_step, _joint_kinematics


@njit(cache=True)
def joint_kinematics_bound(t, q) -> bool:
    """``_joint_kinematics(q, *table)`` (rows: rp, srp, pp, flange_tool_ut,
    r_flange_tool, p_flange_tool, rloc, u, r_world, p_world, tool_rotation,
    tool_position, jac, work)."""
    return _joint_kinematics(q, f8_3d(t, 0), f8_3d(t, 1), f8_2d(t, 2), f8_2d(t, 3),
                             f8_2d(t, 4), f8_1d(t, 5), f8_3d(t, 6), f8_3d(t, 7), f8_3d(t, 8),
                             f8_2d(t, 9), f8_2d(t, 10), f8_1d(t, 11), f8_2d(t, 12),
                             f8_3d(t, 13))


@njit(cache=True)
def chain_step_bound(t, dq) -> bool:
    """``_chain_step`` with ``dq`` and the table's rows in the remaining argument order."""
    return _chain_step(f8_3d(t, 0), f8_2d(t, 1), f8_2d(t, 2), f8_2d(t, 3), dq, f8_1d(t, 4),
                       f8_1d(t, 5), f8_1d(t, 6), f8_3d(t, 7), f8_2d(t, 8), f8_1d(t, 9),
                       f8_1d(t, 10), f8_1d(t, 11), f8_2d(t, 12), f8_1d(t, 13), f8_2d(t, 14),
                       f8_1d(t, 15), f8_1d(t, 16), f8_1d(t, 17), f8_2d(t, 18), f8_2d(t, 19),
                       f8_2d(t, 20), f8_2d(t, 21), f8_2d(t, 22), f8_2d(t, 23), f8_3d(t, 24),
                       f8_1d(t, 25), f8_1d(t, 26), f8_1d(t, 27), f8_1d(t, 28))
