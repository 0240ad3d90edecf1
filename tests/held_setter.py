"""A dashboard widget's edit held in the window where a second write can land: its
setter held after it posted (between the edit reaching the loop and its callback
finishing), or its callback's first read of the value viser has just set held
(between viser setting the widget and the callback reading it)."""

from __future__ import annotations

import linecache
import sys
import threading

from app.dashboard import widgets


def hold_after_posting(field, value: float, monkeypatch, timeout_s: float):
    """Replace ``field.setter`` so that the edit to ``value`` blocks once the
    setter has posted it to the loop, until the returned ``go`` is set.

    Returns ``(posted, go)``: ``posted`` is set when that edit is held.
    """
    posted, go = threading.Event(), threading.Event()
    setter = field.setter

    def held(v):
        accepted = setter(v)  # posted to the loop
        if v == value:
            posted.set()
            assert go.wait(timeout_s), "the test never let the callback finish"
        return accepted

    monkeypatch.setattr(field, "setter", held)
    return posted, go


class _HeldRead:
    """A widget handle whose first read of ``value`` showing ``value`` waits for ``go``."""

    def __init__(self, handle, value, arrived, go, timeout_s: float) -> None:
        self.__dict__.update(_handle=handle, _value=value, _arrived=arrived, _go=go,
                             _timeout_s=timeout_s)

    @property
    def value(self):
        if self._handle.value == self._value and not self._arrived.is_set():
            self._arrived.set()
            assert self._go.wait(self._timeout_s), "the test never let the callback read"
        return self._handle.value  # what the widget holds when the read goes on

    @value.setter
    def value(self, v) -> None:
        self._handle.value = v

    def __getattr__(self, name):
        return getattr(self._handle, name)


def hold_the_callbacks_read(field, value: float, monkeypatch, timeout_s: float):
    """Replace ``field.handle`` (the dashboard's own reference; viser keeps the real
    handle) so that the first read of it showing ``value``, the callback's read of
    a client's edit that viser has just set, waits until the returned ``go`` is set.

    Returns ``(arrived, go)``: ``arrived`` is set when that read is held.
    """
    arrived, go = threading.Event(), threading.Event()
    monkeypatch.setattr(field, "handle", _HeldRead(field.handle, value, arrived, go, timeout_s))
    return arrived, go


def waits_for_the_widgets_lock(thread: threading.Thread, function: str = "_changed") -> bool:
    """``thread`` waits in ``Widgets.<function>`` for the widgets' lock (another holds it)."""
    frame = sys._current_frames().get(thread.ident)
    return (frame is not None and frame.f_code.co_name == function
            and frame.f_code.co_filename == widgets.__file__
            and "self.lock" in linecache.getline(frame.f_code.co_filename, frame.f_lineno))
