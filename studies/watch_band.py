"""The stability watch's band as an offline filter, for the studies that read a run's
tool velocity the way the watch does.

``WATCH_BAND``: a 4th-order Butterworth band-pass (second-order sections) over
``controller.oscillation.LIMIT_CYCLE_BAND_HZ`` [Hz] at the control rate
(``app.plant.settings.CONTROL_PERIOD``); apply it with ``scipy.signal.sosfiltfilt``
(zero phase, as the envelope sweep's classifier does).
"""

from __future__ import annotations

from scipy import signal

from app.plant.settings import CONTROL_PERIOD
from controller.oscillation import LIMIT_CYCLE_BAND_HZ

WATCH_BAND = signal.butter(4, LIMIT_CYCLE_BAND_HZ, "bandpass", fs=1.0 / CONTROL_PERIOD,
                           output="sos")

__all__ = ["WATCH_BAND"]
