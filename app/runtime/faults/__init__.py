"""Faults of the 1 kHz loop: thresholds (``limits``), detection (``monitor``)
and injection (``injection``); pure logic, no threads.

Where they sit in one tick of :class:`app.runtime.loop.ControlLoop`::

    human   = injector.wrench(human_wrench)         scripted pushes are added
    tau_cmd = injector.command(controller torque)   scripted motor torques are added
    meas    = injector.measurement(plant.step(tau_cmd, human))   sensors corrupted
    reason  = monitor.check(meas, tau_cmd, force_source)   -> None or a fault
    observer, admittance and VDC only see ``meas`` when ``reason`` is None
"""

from .injection import DIVERGENCE_FORCE, DROPOUT_MODES, INJECTION_KINDS, FaultInjector, InjectedFault
from .limits import FAULT_KINDS, FaultLimits, fault_limits_for, urdf_joint_limits
from .monitor import FaultMonitor

__all__ = [
    "DIVERGENCE_FORCE", "DROPOUT_MODES", "FAULT_KINDS", "FaultInjector", "FaultLimits",
    "FaultMonitor", "INJECTION_KINDS", "InjectedFault", "fault_limits_for", "urdf_joint_limits",
]
