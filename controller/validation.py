"""Checks for numbers, vectors and choices, shared by every parameter class.

Each function returns the value in canonical form (a ``float``, a float
array of the requested shape, a member of the options) or raises
:class:`~controller.errors.InvalidParameter` with a message that names the
quantity, what was expected and what was given. They are for construction
and for input from users and files, never for the 1 kHz tick.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from .errors import InvalidParameter


def finite_number(value: Any, what: str, low: float | None = None, high: float | None = None,
                  *, low_open: bool = False, high_open: bool = False) -> float:
    """``value`` as a finite float in [low, high] (``low_open``/``high_open``: exclusive).

    Booleans and strings are refused, even where ``float()`` would accept them.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf":
            value = value.item()
        else:
            raise InvalidParameter(f"{what} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InvalidParameter(f"{what} must be finite, got {value!r}")
    too_low = low is not None and (x <= low if low_open else x < low)
    too_high = high is not None and (x >= high if high_open else x > high)
    if too_low or too_high:
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        lo_txt = "-inf" if low is None else f"{low:g}"
        hi_txt = "inf" if high is None else f"{high:g}"
        raise InvalidParameter(f"{what} must be within {lo}{lo_txt}, {hi_txt}{hi}, got {x:g}")
    return x


def positive_number(value: Any, what: str) -> float:
    """``value`` as a finite float > 0."""
    return finite_number(value, what, 0.0, low_open=True)


def finite_vector(value: Any, what: str, shape: tuple[int, ...] | int, *,
                  broadcast: bool = False, low: float | None = None,
                  high: float | None = None, low_open: bool = False) -> np.ndarray:
    """``value`` as a new finite float array of ``shape``, each element in [low, high].

    Args:
        broadcast: accept a scalar (or any shape that broadcasts) for ``shape``.
        low_open: ``low`` is exclusive (``low=0, low_open=True``: every element > 0).
    """
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    try:
        arr = np.asarray(value, dtype=float)
        if broadcast:
            arr = np.broadcast_to(arr, shape)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(
            f"{what} must be {'a number or ' if broadcast else ''}an array of shape {shape}, "
            f"got {value!r}"
        ) from exc
    if arr.shape != shape:
        raise InvalidParameter(f"{what} must have shape {shape}, got shape {arr.shape}")
    arr = np.array(arr, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{what} must be finite, got {arr.tolist()}")
    if low is not None:
        bad = arr <= low if low_open else arr < low
        if np.any(bad):
            raise InvalidParameter(f"{what} must be {'>' if low_open else '>='} {low:g} "
                                   f"everywhere, got {arr.tolist()}")
    if high is not None and np.any(arr > high):
        raise InvalidParameter(f"{what} must be <= {high:g} everywhere, got {arr.tolist()}")
    return arr


def choice(value: Any, what: str, options: Iterable[str]) -> str:
    """``value`` if it is one of ``options``, else an error that lists them."""
    options = tuple(options)
    if not isinstance(value, str) or value not in options:
        raise InvalidParameter(f"{what} must be one of {', '.join(map(repr, options))}; "
                               f"got {value!r}")
    return value


def whole_number(value: Any, what: str, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an ``int`` in [low, high]; floats with a fractional part are refused."""
    if isinstance(value, (bool, np.bool_)):
        raise InvalidParameter(f"{what} must be a whole number, got {value!r}")
    if isinstance(value, (float, np.floating)) and (not math.isfinite(value) or value != int(value)):
        raise InvalidParameter(f"{what} must be a whole number, got {value!r}")
    if not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidParameter(f"{what} must be a whole number, got {value!r}")
    n = int(value)
    if (low is not None and n < low) or (high is not None and n > high):
        raise InvalidParameter(f"{what} must be within [{low}, {high}], got {n}")
    return n





def read_json_file(path, what: str):
    """The parsed JSON document at ``path``; unreadable or invalid files raise
    :class:`~controller.errors.InvalidParameter` naming ``what`` and the path."""
    import json
    from pathlib import Path

    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise InvalidParameter(f"cannot read {what} {path}: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise InvalidParameter(f"{path} is not valid JSON ({what}): {exc}") from exc
__all__ = ["choice", "finite_number", "finite_vector", "positive_number", "read_json_file", "whole_number"]
