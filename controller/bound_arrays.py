"""Arrays bound once to a compiled kernel: one table argument instead of many arrays.

Calling a numba kernel from Python unboxes every array argument (a type
look-up, a reference-counted wrapper made and freed), about as costly as a
small kernel's arithmetic. The 1 kHz tick passes the same arrays (an
object's own state and settings) on every call, so ``ArrayTable`` records
their addresses and shapes once; the kernel's ``*_bound`` entry point takes
the table (one array) and rebuilds each view with ``f8_1d`` ... ``i8_2d``,
then runs the same kernel on the same memory: same code, same results.

Contract: every bound array is C-contiguous float64 or int64 of 1 to 3
dimensions, is kept alive by the table, and is never resized; an owner that
rebinds an attribute to a new array must call ``rebind``.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit, types
from numba.extending import intrinsic

from .errors import InvalidParameter

#: Columns of a table row: address, then up to three extents.
_COLUMNS = 4


def _pointer_intrinsic(dtype):
    @intrinsic
    def as_pointer(typingctx, address):
        pointer = types.CPointer(dtype)

        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(pointer))

        return pointer(types.int64), codegen

    return as_pointer


_f8_pointer = _pointer_intrinsic(types.float64)
_i8_pointer = _pointer_intrinsic(types.int64)


@njit(cache=True)
def f8_1d(table, i):
    """The float64 vector bound at row ``i`` of ``table``."""
    return carray(_f8_pointer(table[i, 0]), (table[i, 1],))


@njit(cache=True)
def f8_2d(table, i):
    """The float64 matrix bound at row ``i`` of ``table``."""
    return carray(_f8_pointer(table[i, 0]), (table[i, 1], table[i, 2]))


@njit(cache=True)
def f8_3d(table, i):
    """The float64 3-D array bound at row ``i`` of ``table``."""
    return carray(_f8_pointer(table[i, 0]), (table[i, 1], table[i, 2], table[i, 3]))


@njit(cache=True)
def i8_2d(table, i):
    """The int64 matrix bound at row ``i`` of ``table``."""
    return carray(_i8_pointer(table[i, 0]), (table[i, 1], table[i, 2]))


class ArrayTable:
    """Addresses and shapes of a fixed list of arrays (rows in argument order).

    Args:
        arrays: C-contiguous float64 or int64 arrays of 1-3 dimensions.

    Attributes:
        table: (len(arrays), 4) int64: address, extents (pass it to the kernel).
    """

    def __init__(self, *arrays: np.ndarray) -> None:
        self.table = np.zeros((len(arrays), _COLUMNS), dtype=np.int64)
        self._arrays: list[np.ndarray] = [None] * len(arrays)  # type: ignore[list-item]
        for i, array in enumerate(arrays):
            self._set(i, array)

    def _set(self, i: int, array: np.ndarray) -> None:
        if not isinstance(array, np.ndarray) or array.dtype not in (np.float64, np.int64):
            raise InvalidParameter(f"array {i}: a float64 or int64 ndarray is needed, got "
                                   f"{getattr(array, 'dtype', type(array).__name__)}")
        if not 1 <= array.ndim <= _COLUMNS - 1 or not array.flags.c_contiguous:
            raise InvalidParameter(f"array {i}: a C-contiguous array of 1 to 3 dimensions is "
                                   f"needed, got shape {array.shape}")
        self._arrays[i] = array  # keeps the memory alive
        self.table[i] = 0
        self.table[i, 0] = array.ctypes.data
        self.table[i, 1:1 + array.ndim] = array.shape

    def rebind(self, i: int, array: np.ndarray) -> None:
        """Bind a new array at row ``i`` (same dtype and number of dimensions)."""
        old = self._arrays[i]
        if not isinstance(array, np.ndarray) or array.dtype != old.dtype or array.ndim != old.ndim:
            raise InvalidParameter(f"array {i}: rebinding needs a {old.ndim}-D {old.dtype} array")
        self._set(i, array)

    def __reduce__(self):
        # Addresses are this process's: a copy binds its own (copied) arrays.
        return ArrayTable, tuple(self._arrays)

    def __deepcopy__(self, memo: dict) -> "ArrayTable":
        import copy

        return ArrayTable(*[copy.deepcopy(a, memo) for a in self._arrays])

    def __getitem__(self, i: int) -> np.ndarray:
        return self._arrays[i]

    def __len__(self) -> int:
        return len(self._arrays)
