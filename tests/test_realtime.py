import os
import struct
import subprocess
import sys
import threading

import pytest

from app.runtime import realtime
from app.runtime.realtime import CpuLatencyRequest, RealtimeConfig, RealtimeStatus, raise_companions, restore
from controller.errors import VdcError


def _fifo_permitted() -> bool:
    """Whether this process may use SCHED_FIFO (root in CI; often not on a laptop)."""
    result = {}

    def probe():
        result["why"] = realtime.set_fifo(0, 1)

    t = threading.Thread(target=probe)  # a throwaway thread: its class dies with it
    t.start()
    t.join()
    return result["why"] is None


needs_fifo = pytest.mark.skipif(not _fifo_permitted(), reason="SCHED_FIFO is not permitted here")


class _Parked:
    """A Python thread that waits until closed (a stand-in for a UI thread)."""

    def __init__(self) -> None:
        self.release = threading.Event()
        self.thread = threading.Thread(target=self.release.wait, name="parked")
        self.thread.start()

    def close(self) -> None:
        self.release.set()
        self.thread.join()


@pytest.mark.parametrize("kw", [
    {"control_priority": 0}, {"control_priority": 100}, {"control_priority": 50.5},
    {"control_priority": True}, {"companion_priority": 80}, {"companion_priority": 0},
    {"control_priority": 10, "companion_priority": 20}, {"cpu_latency_us": -1},
    {"cpu_latency_us": 2_000_000}, {"cpu_latency_us": float("nan")},
])
def test_out_of_range_requests_are_refused_with_the_setting_named(kw):
    with pytest.raises(VdcError, match=list(kw)[-1]):
        RealtimeConfig(**kw)


def test_companions_and_cpu_latency_can_be_left_out():
    cfg = RealtimeConfig(companion_priority=None, cpu_latency_us=None)
    assert cfg.control_priority == 80


def test_status_summary_says_what_was_granted_and_why_not():
    granted = RealtimeStatus(control="SCHED_FIFO 80", companions=3, cpu_latency_us=0)
    assert granted.realtime
    assert granted.summary() == ("control thread SCHED_FIFO 80, 3 companion threads real-time, "
                                 "CPU latency held at 0 us")
    refused = RealtimeStatus(reasons=("SCHED_FIFO not permitted",))
    assert not refused.realtime
    assert refused.summary() == "control thread normal (SCHED_FIFO not permitted)"


def test_a_refused_scheduling_request_returns_the_reason(monkeypatch):
    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(realtime.os, "sched_setscheduler", refuse)
    assert "not permitted" in realtime.set_fifo(0, 80)


@needs_fifo
def test_a_raised_thread_runs_sched_fifo_and_restore_puts_it_back():
    parked = _Parked()
    try:
        tid = parked.thread.native_id
        others = {t.native_id for t in threading.enumerate()} - {tid}
        raised, reason = raise_companions(33, exclude=others)
        assert reason is None
        assert list(raised) == [tid]
        assert realtime.scheduler_of(tid) == ("SCHED_FIFO", 33)
        restore(raised)
        assert realtime.scheduler_of(tid) == ("normal", 0)
    finally:
        parked.close()


@needs_fifo
def test_a_process_started_from_a_real_time_thread_runs_at_normal_priority():
    out = {}

    def spawn():
        assert realtime.set_fifo(0, 20) is None
        out["policy"] = subprocess.run(
            [sys.executable, "-c", "import os; print(os.sched_getscheduler(0))"],
            capture_output=True, text=True, check=True).stdout.strip()

    t = threading.Thread(target=spawn)
    t.start()
    t.join()
    assert out["policy"] == str(os.SCHED_OTHER)


def test_the_cpu_latency_request_writes_the_latency_and_holds_the_file_until_closed(tmp_path, monkeypatch):
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    monkeypatch.setattr(realtime, "CPU_LATENCY_DEVICE", str(device))
    request = CpuLatencyRequest(7)
    assert request.held and request.reason is None
    assert struct.unpack("i", device.read_bytes()) == (7,)
    def open_on_device():
        return [fd for fd in os.listdir("/proc/self/fd")
                if os.path.realpath(f"/proc/self/fd/{fd}") == str(device)]

    assert len(open_on_device()) == 1  # the kernel keeps the request while it is open
    request.close()
    assert not request.held
    assert open_on_device() == []


def test_a_missing_latency_device_is_reported_not_raised(tmp_path, monkeypatch):
    monkeypatch.setattr(realtime, "CPU_LATENCY_DEVICE", str(tmp_path / "absent"))
    request = CpuLatencyRequest(0)
    assert not request.held
    assert "does not exist" in request.reason
    request.close()  # harmless
