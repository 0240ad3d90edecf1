"""The stability watch patched for a study: each tick handed to a recorder, and a
firing observed only (the watch re-armed, the loop not moved) while asked.

For studies only: the app never patches its watch.
"""

from __future__ import annotations

from collections.abc import Callable


def patch_watch(record: Callable, observe_only: Callable[[], bool]) -> Callable[[], None]:
    """Patch ``StabilityGuard.update``: ``record(guard, meas, fired)`` every tick, and
    a firing while ``observe_only()`` is true re-arms the watch and is not acted on.
    Returns the function that restores the original."""
    from app.runtime import stability

    original = stability.StabilityGuard.update

    def update(self, meas, tau=None):
        fired = original(self, meas, tau)
        record(self, meas, fired)
        if fired and observe_only():
            self.watch.rearm()
            return False
        return fired

    stability.StabilityGuard.update = update
    return lambda: setattr(stability.StabilityGuard, "update", original)


__all__ = ["patch_watch"]
