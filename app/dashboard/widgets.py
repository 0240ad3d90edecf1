"""Input widgets that show what the control loop accepted, and refuse the rest visibly.

Contract.  Each input widget keeps the last value the loop accepted (its
*good* value).  A callback whose widget already shows the good value is an
echo of our own assignment (viser runs update callbacks on assignment too)
and does nothing.  Such a callback (viser's event has no client) reads the
widget under the lock that every assignment here holds, because viser runs
it later, on its event loop: read before the lock, it could see a value
that a newer assignment (a second key pressed while the first key's law
was being built) replaced while it waited, and undo that one.  A
browser's edit is applied to the widget by viser and read by its callback
with the lock held (the message guard takes :meth:`Widgets.edit_lock` before
viser's dispatch, ``app/dashboard/_viser_guard.py``): a value the publisher
copies in (after a reset or a preset) cannot land between the two, where
the callback would read the copy, take it for an echo and lose the edit.  Code
outside this module enters a value with :meth:`Widgets.choose`: a handle
assignment of its own, without the lock, is taken for such an echo, and one
made while the last edit's callback runs is put back to that edit's value.  Anything
else goes to the widget's setter, which
validates it, posts it to the loop and returns the accepted value, or
raises :class:`~controller.errors.VdcError`: then the widget is reverted to
the good value and the refusal is reported with a red notification and in
the status line.  Values changed behind the dashboard's back (reset,
another program) are copied in by :meth:`Widgets.sync`, except values we
sent ourselves and the loop has not applied yet, so that a slider never
jumps under the user's hand.  viser shares GUI handles between all
browsers, so every browser shows the same values.
"""

from __future__ import annotations

import collections
import logging
import math
import threading
import time
from typing import Any, Callable

from controller.errors import VdcError

log = logging.getLogger(__name__)


class Field:
    """An input widget, its last accepted value and the values in flight to the loop."""

    def __init__(self, handle, good, setter: Callable[[Any], Any] = lambda value: value) -> None:
        self.handle = handle
        self.good = good
        self.setter = setter
        self.sent: collections.deque = collections.deque(maxlen=32)
        self.last_seen = good


def same(a, b) -> bool:
    """Widget values equal (floats to 1e-9 relative)."""
    if isinstance(a, float) or isinstance(b, float):
        try:
            return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
        except (TypeError, ValueError):
            return False
    return a == b


class Widgets:
    """The dashboard's input widgets by key (module docstring).

    Args:
        on_refused: called after every refusal (the status line redraws).
    """

    def __init__(self, on_refused: Callable[[], None] = lambda: None) -> None:
        self.fields: dict[str, Field] = {}
        self.lock = threading.RLock()  # widget values: callbacks vs publisher
        self._handles: dict[int, Any] = {}  # id -> every handle registered by add()
        self.last_error: tuple[float, str] | None = None
        self.on_refused = on_refused

    def __getitem__(self, key: str) -> Field:
        return self.fields[key]

    def add(self, key: str, handle, good, setter: Callable[[Any], Any]) -> Field:
        """Register ``handle`` under ``key`` with its accepted value and setter."""
        field = Field(handle, good, setter)
        self.fields[key] = field
        self._handles[id(handle)] = handle

        async def callback(event) -> None:
            try:
                value = field.handle.value  # a browser's edit: viser has just set it (lock held)
                with self.lock:
                    if event.client is None:  # an assignment made here (module docstring)
                        value = field.handle.value
                    self._changed(field, value, event.client)
            except Exception as exc:  # a callback must never die silently
                log.exception("GUI callback %s failed", key)
                self.refuse(event.client, "Input error", f"{key}: {exc}")

        handle.on_update(callback)
        return field

    def edit_lock(self, handle):
        """The lock a client's edit of ``handle`` is applied under: the widgets'
        lock for a handle registered here, else None (module docstring)."""
        return self.lock if self._handles.get(id(handle)) is handle else None

    def choose(self, key: str, value, client=None) -> None:
        """``value`` for widget ``key`` as if ``client`` had entered it (a
        hotkey, a command): set, or refused and reported, like the widget's own input."""
        self._changed(self.fields[key], value, client)

    def _changed(self, field: Field, value, client) -> None:
        with self.lock:
            if same(value, field.good):
                return  # echo of our own assignment
            try:
                accepted = field.setter(value)
            except VdcError as exc:
                self.show(field, field.good)
                self.refuse(client, f"{field.handle.label}: refused", f"{exc} (kept {field.good!r})")
                return
            field.good = accepted
            field.sent.append(accepted)
            if not same(field.handle.value, accepted):
                self.show(field, accepted)

    def show(self, field: Field | str, value) -> None:
        """Show ``value`` as accepted (the callback it triggers sees value == good: a no-op)."""
        field = self.fields[field] if isinstance(field, str) else field
        with self.lock:  # good and the handle change together (the callback reads both under it)
            field.good = value
            field.handle.value = value

    def sent_by_us(self, key: str, value) -> None:
        """``value`` was posted to the loop on the user's behalf: show it, and
        do not take the loop's older value for a change behind our back."""
        field = self.fields[key]
        field.sent.append(value)
        self.show(field, value)

    def refuse(self, client, title: str, body: str) -> None:
        """Report refused input: a red notification to ``client`` (if any) and the status line."""
        log.info("refused input: %s: %s", title, body)
        self.last_error = (time.monotonic(), f"{title}: {body}")
        if client is not None:
            try:
                client.add_notification(title, body, color="red", auto_close_seconds=6.0)
            except Exception:  # the client may be gone
                log.debug("notification failed", exc_info=True)
        self.on_refused()

    def recent_error(self, seconds: float = 15.0) -> str | None:
        """The last refusal, if it is at most ``seconds`` old."""
        if self.last_error is not None and time.monotonic() - self.last_error[0] < seconds:
            return self.last_error[1]
        return None

    def sync(self, observed: dict[str, Any], force: bool = False) -> set[str]:
        """Copy values the loop reports (``observed``, by key) into the widgets.

        Returns the keys whose widgets changed.
        """
        changed = set()
        with self.lock:
            for key, value in observed.items():
                field = self.fields.get(key)
                if field is None or value is None:
                    continue
                if not force and same(value, field.last_seen):
                    continue
                field.last_seen = value
                if not force and any(same(value, s) for s in field.sent):
                    continue  # our own command arriving; the widget already shows it
                if not same(value, field.good):
                    field.sent.clear()
                    self.show(field, value)
                    changed.add(key)
        return changed


__all__ = ["Field", "Widgets", "same"]
