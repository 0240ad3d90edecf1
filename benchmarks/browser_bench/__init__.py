"""``vdc-lab bench --browser``: the 1 kHz loop with and without a real browser.

Modules: ``harness`` (the run and its windows), ``page`` (chromium, playwright
and the dashboard page, in a child process), ``machine`` (CPU use, GC pauses,
cyclictest), ``report`` (window figures, verdicts, the printed table).
"""

from .harness import SLIDER_LABEL, TickRecorder, measure_window, run_browser_bench
from .machine import MachineNoise
from .report import TARGETS, WINDOWS, format_report, wake_figures

__all__ = ["SLIDER_LABEL", "TARGETS", "WINDOWS", "MachineNoise", "TickRecorder", "format_report",
           "measure_window", "run_browser_bench", "wake_figures"]
