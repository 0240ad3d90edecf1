"""A headless ``ControlLoop`` copied whole, so that a study can branch a run at a moment.

``clone(loop)`` returns an independent copy of a loop that is driven from one
thread by ``run_ticks`` (the soak's way): plant, MuJoCo model and data,
observer, controller with its estimates and filters, the drag, the watch and
the records. ``copy.deepcopy`` alone is not enough: it copies a NumPy view
as a free array, so a view into another array (a kernel's parameter block) or
into MuJoCo's memory (``data.ctrl``, ``data.qfrc_applied``, the sensor
readings) would no longer see what its owner writes. Here each such view is
made again, with the same offset and strides, into the copy of its owner.
A read-only array stays read-only in the copy (the kernels' compiled types
stay the ones the original uses). The lock, the stop event and the command queue are new. A study checks the
copy by running it beside the original (``tests/studies/test_loop_checkpoint.py``:
the same ticks give the same state).

For studies only: the app never copies a loop.
"""

from __future__ import annotations

import collections
import copy
import queue
import threading
import types

import mujoco
import numpy as np

_ATOMS = (str, bytes, int, float, bool, complex, type(None), types.FunctionType,
          types.BuiltinFunctionType, types.ModuleType, type)
_MUJOCO = (mujoco.MjModel, mujoco.MjData)


def _children(o):
    if isinstance(o, dict):
        return list(o.values())
    if isinstance(o, (list, tuple, set, frozenset, collections.deque)):
        return list(o)
    out = []
    d = getattr(o, "__dict__", None)
    if isinstance(d, dict):
        out += list(d.values())
    for cls in type(o).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if isinstance(name, str) and hasattr(o, name):
                out.append(getattr(o, name))
    return out


def _reachable(root) -> tuple[list[np.ndarray], list]:
    """The NumPy arrays and the MuJoCo objects reachable from ``root``."""
    seen, arrays, mj, stack = set(), [], [], [root]
    while stack:
        o = stack.pop()
        if id(o) in seen or isinstance(o, _ATOMS):
            continue
        seen.add(id(o))
        if isinstance(o, np.ndarray):
            arrays.append(o)
        elif isinstance(o, _MUJOCO):
            mj.append(o)
        else:
            stack.extend(_children(o))
    return arrays, mj


def _address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


def _root(a: np.ndarray):
    while isinstance(a, np.ndarray) and a.base is not None:
        a = a.base
    return a


def _fields(obj) -> list[tuple[str, np.ndarray]]:
    out = []
    for name in dir(obj):
        if name.startswith("_"):
            continue
        try:
            v = getattr(obj, name)
        except Exception:  # noqa: BLE001 - a property that needs arguments or a state
            continue
        if isinstance(v, np.ndarray) and v.size:
            out.append((name, v))
    return out


def _view_into(view: np.ndarray, owner: np.ndarray, owner_copy: np.ndarray) -> np.ndarray:
    if not owner_copy.flags.c_contiguous:
        raise TypeError("cannot copy a view of a non-contiguous array")
    return np.ndarray(view.shape, view.dtype, buffer=owner_copy, offset=_address(view) - _address(owner),
                      strides=view.strides)


def _frozen(a: np.ndarray) -> np.ndarray:
    # A read-only array copied stays read-only: numba types a read-only array
    # apart from a writeable one, so a writeable copy would make every kernel that
    # reads it compile again on the copy's first tick.
    a.flags.writeable = False
    return a


def clone(loop):
    """An independent copy of the headless ``loop`` (module docstring)."""
    arrays, mj = _reachable(loop)
    memo = {id(getattr(loop, n)): getattr(loop, n) for n in ("_snapshot_lock", "_stop", "_commands")}
    models = [m for m in mj if isinstance(m, mujoco.MjModel)]
    for m in models:
        memo[id(m)] = copy.copy(m)
    for d in (x for x in mj if isinstance(x, mujoco.MjData)):
        memo[id(d)] = copy.deepcopy(d)  # mujoco's own: mj_copyData
    owners = []  # (original field array, its copy) of MuJoCo memory
    for o in mj:
        for name, v in _fields(o):
            owners.append((v, getattr(memo[id(o)], name)))
    for a in arrays:
        if a.base is None:
            if not a.flags.writeable and id(a) not in memo:  # a view's root may be copied already
                memo[id(a)] = a.copy()
            continue
        root = _root(a)
        if isinstance(root, np.ndarray):
            if id(root) not in memo:
                memo[id(root)] = root.copy()
            memo[id(a)] = _view_into(a, root, memo[id(root)])
            continue
        start = _address(a)
        for owner, owner_copy in owners:
            lo = _address(owner)
            if lo <= start < lo + owner.nbytes:
                memo[id(a)] = _view_into(a, owner, owner_copy)
                break
        else:
            raise TypeError(f"cannot copy a view of {type(root).__name__} memory")
    for a in arrays:
        if not a.flags.writeable and id(a) in memo:
            _frozen(memo[id(a)])
    new = copy.deepcopy(loop, memo)
    new._commands = queue.SimpleQueue()
    new._snapshot_lock = threading.Lock()
    new._stop = threading.Event()
    return new


# Read-only mappings (the loop's constants) are shared, not copied.
copy._deepcopy_dispatch.setdefault(types.MappingProxyType, lambda x, memo: x)

__all__ = ["clone"]
