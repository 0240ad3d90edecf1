"""``studies.watch_patch``: the studies' watch hands every tick to a recorder and is restored."""

from __future__ import annotations

from app.dashboard.server import dashboard_loop_config
from app.runtime import ControlLoop, stability
from studies.watch_patch import patch_watch


def test_the_patched_watch_records_every_tick_and_the_restore_puts_the_original_back():
    original = stability.StabilityGuard.update
    seen = []
    restore = patch_watch(lambda guard, meas, fired: seen.append((meas.t, fired)), lambda: True)
    try:
        assert stability.StabilityGuard.update is not original
        ControlLoop(dashboard_loop_config(realtime=False)).run_ticks(30)
    finally:
        restore()
    assert stability.StabilityGuard.update is original
    assert len(seen) == 30 and not any(fired for _, fired in seen)
    assert [t for t, _ in seen] == sorted(t for t, _ in seen)
