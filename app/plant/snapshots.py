"""``MeasurementPool``: a plant's Measurements, each refilled in place once nothing can see it.

Making a ``Measurement`` takes a copy of the tick's buffer, fifteen views into it and a
frozen dataclass of seventeen fields, more than a tenth of the plant step outside
``mj_step``. The pool keeps the last few it made. A kept one that nothing else holds
(neither the Measurement nor any of its arrays, nor any other view of its buffer) can be
observed by nobody, so it is refilled with the new sample and returned again; one that is
still held (a recording, a test's list, an array kept by a controller) is left as it is
and a new one is made in its place. So the contract of ``Measurement`` holds: a returned
Measurement never changes while anything can read it.

"Nothing else holds" is read from CPython's reference counts (``sys.getrefcount``) of the
Measurement, of each of its arrays and of the buffer copy, against the counts it had when
the pool made it: every Python reference (a variable, a list, a slice or reshaped view of
one of its arrays, a ``memoryview``, ``dataclasses.replace``'s copy) raises one of them.
A weak reference or a raw data pointer kept across ticks does not; nothing in this
project keeps either.
"""

from __future__ import annotations

import operator
import sys

import numpy as np

from .sensors import Measurement, measurement_from_buffer

#: Measurements kept: the one just returned, the one before (``Simulation.meas`` until
#: the next tick replaces it), and one to refill.
POOL_SIZE = 3


#: The Measurement's arrays, as one tuple.
_arrays = operator.attrgetter(*(name for name in Measurement.__dataclass_fields__
                                if name not in ("t", "in_contact")))


def _references(meas: Measurement, copy: np.ndarray) -> tuple[int, ...]:
    """Reference counts of ``meas``, its buffer ``copy`` and each of its arrays."""
    return (sys.getrefcount(meas), sys.getrefcount(copy), *map(sys.getrefcount, _arrays(meas)))


class MeasurementPool:
    """The Measurements of one plant's buffer (module docstring).

    Args:
        fields: ``sensors.vector_fields(n)`` of the arm (the slices from q to contact_wrench).
    """

    def __init__(self, fields: tuple[slice, ...]) -> None:
        self._fields = fields
        # Entries [Measurement, buffer copy, reference counts when made]; None: not made yet.
        self._entries: list[list | None] = [None] * POOL_SIZE
        self._next = 0

    def snapshot(self, t: float, buf: np.ndarray, in_contact: bool) -> Measurement:
        """A Measurement of ``buf`` at time ``t`` [s] (read-only arrays, views of a copy)."""
        i = self._next
        self._next = (i + 1) % POOL_SIZE
        entry = self._entries[i]
        if entry is not None and _references(entry[0], entry[1]) == entry[2]:
            meas, copy = entry[0], entry[1]
            copy.setflags(write=True)
            np.copyto(copy, buf)
            copy.setflags(write=False)
            object.__setattr__(meas, "t", t)  # frozen for its readers; the pool refills it
            object.__setattr__(meas, "in_contact", in_contact)
            return meas
        # Made in a call of its own so that the counts are taken with no local names
        # bound to it, as they are when they are compared.
        entry = self._entries[i] = self._make(t, buf, in_contact)
        entry[2] = _references(entry[0], entry[1])
        return entry[0]

    def _make(self, t: float, buf: np.ndarray, in_contact: bool) -> list:
        meas = measurement_from_buffer(t, buf, in_contact, self._fields)
        return [meas, meas.tool_position.base, ()]  # the views' base: the buffer's copy
