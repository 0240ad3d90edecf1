"""A dashboard widget's setter held after it posted: the window between an edit
reaching the loop and its callback finishing, where a second edit can land."""

from __future__ import annotations

import threading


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
