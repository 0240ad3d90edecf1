"""The 1 kHz control thread: loop (commands in, snapshots out), real time, faults."""

from .loop import ControlLoop, LoopConfig, Snapshot, fault_limits_for

__all__ = ["ControlLoop", "LoopConfig", "Snapshot", "fault_limits_for"]
