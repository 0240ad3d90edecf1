"""Real-time scheduling for the 1 kHz thread (Linux; best effort).

What the loop asks for (:class:`RealtimeConfig`) and got (:class:`RealtimeStatus`),
and :class:`RealtimeSession`, which asks for it for one run of the thread:

* a PM QoS CPU latency request (``/dev/cpu_dma_latency`` held open, as
  ``cyclictest`` does), so that idle CPUs do not halt between ticks;
* ``SCHED_FIFO`` for the control thread, so that a busy browser cannot delay
  its wake-up;
* ``SCHED_FIFO`` just below it for the process's other Python threads
  ("companions"), which share the GIL with it: at normal priority one of them
  could be preempted while holding the GIL (priority inversion).

Why each matters, measured with ``vdc-lab bench --browser``: the README's
Performance section. All of it needs privileges (root, ``CAP_SYS_NICE`` or an
``rtprio`` limit, write access to the latency device); what is refused is
logged and reported, and the loop then runs as a normal thread.
``SCHED_RESET_ON_FORK`` keeps child processes out of the real-time class. A
runaway real-time thread cannot lock the machine up: Linux keeps 5 % of every
second for normal tasks (``/proc/sys/kernel/sched_rt_runtime_us``), and the
loop drops its backlog rather than compute back to back for long
(``LoopConfig.max_catch_up``).
"""

from __future__ import annotations

import logging
import os
import struct
import threading
from dataclasses import dataclass

from controller.validation import whole_number

log = logging.getLogger(__name__)

CPU_LATENCY_DEVICE = "/dev/cpu_dma_latency"
_RESET_ON_FORK = getattr(os, "SCHED_RESET_ON_FORK", 0x40000000)


@dataclass(frozen=True)
class RealtimeConfig:
    """What the loop asks of the operating system.

    Attributes:
        control_priority: ``SCHED_FIFO`` priority of the 1 kHz thread [1..99].
        companion_priority: ``SCHED_FIFO`` priority of the process's other
            Python threads, which share the GIL with it [1..99], below
            ``control_priority``; None leaves them at normal priority.
        cpu_latency_us: PM QoS CPU wake-up latency held while the loop runs
            [us]; None makes no request.
    """

    control_priority: int = 80
    companion_priority: int | None = 40
    cpu_latency_us: int | None = 0

    def __post_init__(self) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("control_priority", whole_number(self.control_priority, "control_priority", 1, 99))
        if self.companion_priority is not None:
            put("companion_priority", whole_number(self.companion_priority, "companion_priority",
                                                   1, self.control_priority - 1))
        if self.cpu_latency_us is not None:
            put("cpu_latency_us", whole_number(self.cpu_latency_us, "cpu_latency_us", 0, 1_000_000))


@dataclass(frozen=True)
class RealtimeStatus:
    """What the loop got.

    Attributes:
        control: ``"SCHED_FIFO 80"``, or ``"normal"`` with ``reasons``.
        companions: threads raised to ``companion_priority`` [-].
        cpu_latency_us: the PM QoS latency held [us], or None.
        reasons: why something was not granted (empty when all was).
    """

    control: str = "normal"
    companions: int = 0
    cpu_latency_us: int | None = None
    reasons: tuple[str, ...] = ()

    @property
    def realtime(self) -> bool:
        """True when the control thread runs in the real-time class."""
        return self.control != "normal"

    def summary(self) -> str:
        """One line for a status bar or a log."""
        parts = [f"control thread {self.control}"]
        if self.companions:
            parts.append(f"{self.companions} companion thread{'s' * (self.companions != 1)} real-time")
        if self.cpu_latency_us is not None:
            parts.append(f"CPU latency held at {self.cpu_latency_us} us")
        text = ", ".join(parts)
        if self.reasons:
            text += " (" + "; ".join(self.reasons) + ")"
        return text


def set_fifo(tid: int, priority: int) -> str | None:
    """Put thread ``tid`` (0 = the caller) in ``SCHED_FIFO`` at ``priority``.

    Returns:
        None on success, else why not.
    """
    if not hasattr(os, "sched_setscheduler"):
        return "this platform has no sched_setscheduler"
    try:
        os.sched_setscheduler(tid, os.SCHED_FIFO | _RESET_ON_FORK, os.sched_param(priority))
    except PermissionError:
        return "SCHED_FIFO not permitted (needs root, CAP_SYS_NICE or an rtprio limit)"
    except OSError as exc:
        return f"SCHED_FIFO refused: {exc}"
    return None


def scheduler_of(tid: int = 0) -> tuple[str, int]:
    """(policy name, priority) of thread ``tid`` (0 = the caller)."""
    policy = os.sched_getscheduler(tid) & ~_RESET_ON_FORK
    names = {os.SCHED_OTHER: "normal", os.SCHED_FIFO: "SCHED_FIFO", os.SCHED_RR: "SCHED_RR"}
    return names.get(policy, str(policy)), os.sched_getparam(tid).sched_priority


def raise_companions(priority: int, exclude: set[int]) -> tuple[dict[int, tuple], str | None]:
    """Raise every live Python thread but ``exclude`` (native ids) to
    ``SCHED_FIFO`` ``priority``.

    Only Python threads: they are the ones that take the GIL.  Native helper
    threads (BLAS workers that spin while they wait) stay as they are.

    Returns:
        ({native id: its scheduling before, for ``restore``}, the first
        refusal or None).
    """
    raised, reason = {}, None
    for thread in threading.enumerate():
        tid = thread.native_id
        if tid is None or tid in exclude:
            continue
        try:
            before = (os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority)
        except OSError:
            continue  # ended meanwhile
        why = set_fifo(tid, priority)
        if why is None:
            raised[tid] = before
        elif reason is None:
            reason = why
    return raised, reason


def restore(scheduling: dict[int, tuple]) -> None:
    """Put threads back as ``raise_companions`` found them (those still alive)."""
    for tid, (policy, priority) in scheduling.items():
        try:
            os.sched_setscheduler(tid, policy, os.sched_param(priority))
        except OSError:
            pass  # the thread has ended


class CpuLatencyRequest:
    """A PM QoS CPU latency request, held until ``close()``.

    The kernel keeps the request while the file stays open, so this object
    owns the file descriptor.
    """

    def __init__(self, latency_us: int) -> None:
        self.latency_us = int(latency_us)
        self._fd: int | None = None
        self.reason: str | None = None
        try:
            fd = os.open(CPU_LATENCY_DEVICE, os.O_WRONLY)
        except FileNotFoundError:
            self.reason = f"{CPU_LATENCY_DEVICE} does not exist"
            return
        except OSError as exc:
            self.reason = f"cannot open {CPU_LATENCY_DEVICE}: {exc.strerror}"
            return
        try:
            os.write(fd, struct.pack("i", self.latency_us))
        except OSError as exc:
            os.close(fd)
            self.reason = f"cannot write {CPU_LATENCY_DEVICE}: {exc.strerror}"
            return
        self._fd = fd

    @property
    def held(self) -> bool:
        return self._fd is not None

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __del__(self) -> None:  # pragma: no cover - a safety net only
        self.close()


class RealtimeSession:
    """What one run of a control thread asked for and got (``LoopConfig.realtime``).

    ``open()`` before starting the thread (the CPU latency request),
    ``claim()`` in the thread itself (``SCHED_FIFO``), ``raise_companions()``
    after other threads have started, ``close()`` after the thread ended:
    it drops the latency request and gives every raised thread its
    scheduling back.
    """

    def __init__(self, config: RealtimeConfig | None) -> None:
        self.config = config
        self.status = RealtimeStatus()
        self._latency: CpuLatencyRequest | None = None
        self._seen: set[int] = set()  # native ids already looked at
        self._raised: dict[int, tuple] = {}  # their scheduling before, for close()

    def open(self) -> None:
        self.status = RealtimeStatus()
        self._seen = set()
        rt = self.config
        if rt is not None and rt.cpu_latency_us is not None:
            self._latency = CpuLatencyRequest(rt.cpu_latency_us)

    def claim(self) -> None:
        """Ask for ``SCHED_FIFO`` for the calling thread; record what was granted."""
        rt = self.config
        if rt is None:
            return
        reasons = []
        why = set_fifo(0, rt.control_priority)
        if why is not None:
            reasons.append(why)
        latency = self._latency
        if latency is not None and not latency.held:
            reasons.append(latency.reason)
        self.status = RealtimeStatus(
            control="normal" if why else f"SCHED_FIFO {rt.control_priority}",
            cpu_latency_us=latency.latency_us if latency is not None and latency.held else None,
            reasons=tuple(reasons))

    def raise_companions(self, control_tid: int) -> int:
        """Put the process's Python threads not yet looked at (except
        ``control_tid``) at ``companion_priority``; returns how many now.
        Nothing while the control thread itself is not real-time: companions
        above a normal control thread would starve it."""
        rt = self.config
        status = self.status
        if rt is None or rt.companion_priority is None or not status.realtime:
            return 0
        raised, reason = raise_companions(rt.companion_priority, self._seen | {control_tid})
        self._raised.update(raised)
        self._seen |= {t.native_id for t in threading.enumerate()} - {control_tid}
        if raised or reason:
            reasons = status.reasons + ((reason,) if reason and reason not in status.reasons else ())
            self.status = RealtimeStatus(
                control=status.control, companions=status.companions + len(raised),
                cpu_latency_us=status.cpu_latency_us, reasons=reasons)
        return len(raised)

    def close(self) -> None:
        if self._latency is not None:
            self._latency.close()
            self._latency = None
        raised, self._raised = self._raised, {}
        restore(raised)  # the process's threads are not ours to keep raised


__all__ = ["CPU_LATENCY_DEVICE", "CpuLatencyRequest", "RealtimeConfig", "RealtimeSession",
           "RealtimeStatus",
           "raise_companions", "restore", "scheduler_of", "set_fifo"]
