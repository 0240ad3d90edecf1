"""What every group of :class:`~controller.gains.VdcGains` shares: checks and ``replace``.

A group is a frozen dataclass that names its namespace (``feedback``,
``filters``, ...) and lists, for each numeric field, the shape and lower
bound it must have. Construction turns each value into its canonical form
(a ``float``, or a read-only float array broadcast to the shape) or raises
:class:`~controller.errors.InvalidParameter` naming ``namespace.field``.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from ..errors import InvalidParameter
from ..validation import finite_number, finite_vector


#: The joint dimension in an ``_ARRAYS`` shape: as many rows as the arm has
#: joints (taken from the values given; a scalar is broadcast to the
#: default's number of joints, or to that of the other per-joint fields).
JOINTS = "joints"


def default_array(values):
    """A dataclass field whose default is a fresh float array of ``values``."""
    return dataclasses.field(default_factory=lambda: np.array(values, dtype=float))


class SettingsGroup:
    """Base of the groups: validates ``_ARRAYS`` and ``_NUMBERS`` in ``__post_init__``.

    Subclasses set

    * ``_NAMESPACE``: the group's name in ``VdcGains`` (and in error messages);
    * ``_ARRAYS``: field -> (shape, lower bound, strict) for array fields; a
      value that is None is left as it is (an optional array); ``JOINTS`` as
      the first dimension makes it per joint (every per-joint field of a
      group has the same number of joints, ``n_joints``);
    * ``_NUMBERS``: field -> (lower bound, strict) for scalar fields;
    * ``_UNSET_ALLOWED``: scalar fields that may be None ("not set": a default
      that an application, e.g. a rendering, may fill in);

    and may override ``_check`` for rules that relate fields.
    """

    _NAMESPACE: ClassVar[str] = ""
    _ARRAYS: ClassVar[dict] = {}
    _NUMBERS: ClassVar[dict] = {}
    _UNSET_ALLOWED: ClassVar[frozenset] = frozenset()

    def __post_init__(self) -> None:
        n = self._joint_count()
        for name, (shape, low, strict) in self._ARRAYS.items():
            raw = getattr(self, name)
            if raw is None:
                continue
            shape = tuple(n if d == JOINTS else d for d in shape)
            arr = finite_vector(raw, self.qualified(name), shape, broadcast=True, low=low,
                                low_open=strict)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name, (low, strict) in self._NUMBERS.items():
            value = getattr(self, name)
            if value is None and name in self._UNSET_ALLOWED:
                continue
            value = finite_number(value, self.qualified(name), low, low_open=strict)
            object.__setattr__(self, name, value)
        self._check()

    def _joint_count(self) -> int | None:
        """Joints of the per-joint fields: the first one given as an array, else the default's."""
        fields = {f.name: f for f in dataclasses.fields(self)}
        per_joint = [k for k, (shape, _, _) in self._ARRAYS.items() if shape and shape[0] == JOINTS]
        for name in per_joint:
            raw = getattr(self, name)
            if raw is not None and np.ndim(raw) >= 1:
                return len(raw)
        for name in per_joint:
            factory = fields[name].default_factory
            if factory is not dataclasses.MISSING:
                return len(factory())
        return None

    @property
    def n_joints(self) -> int | None:
        """Number of joints of the per-joint fields (None: the group has none)."""
        per_joint = [k for k, (shape, _, _) in self._ARRAYS.items() if shape and shape[0] == JOINTS]
        values = [getattr(self, k) for k in per_joint if getattr(self, k) is not None]
        return len(values[0]) if values else None

    def _check(self) -> None:
        """Rules that relate fields (raise ``InvalidParameter``); none by default."""

    @classmethod
    def qualified(cls, name: str) -> str:
        """``namespace.name``, as error messages and the docs spell a setting."""
        return f"{cls._NAMESPACE}.{name}"

    def replace(self, **changes):
        """A copy with the named fields changed, validated again.

        Raises:
            InvalidParameter: a name that is not a field of this group (the
                message lists the group's fields), or an invalid value.
        """
        names = [f.name for f in dataclasses.fields(self)]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise InvalidParameter(f"{type(self).__name__} has no setting "
                                   f"{', '.join(map(repr, unknown))}; its settings are "
                                   f"{', '.join(names)}")
        return dataclasses.replace(self, **changes)


__all__ = ["JOINTS", "SettingsGroup", "default_array"]
