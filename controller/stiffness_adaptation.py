"""The deflection term of the joint-stiffness adaptation: filtered, behind a dead zone.

The spring of joint ``i`` (eq. 6) is static: ``tau_t = k_f (phi - q)``.  A
joint torque sensor and the two encoders therefore measure ``k_f`` directly,
up to errors that do not depend on ``k_f``::

    tau_t,meas = k_f delta + b + w ,   delta = (phi - q)_meas + eps

(``b`` the sensor's bias and drift, ``w`` its noise, ``eps`` the encoders'
quantisation).  Both channels go through the same first-order low-pass
(``cutoff_hz``), which keeps the relation exact and removes most of ``w``;
the torque error of the estimate ``k = kf_hat`` is then::

    e_tau = LP(tau_t) - k LP(delta) = (k_f - k) LP(delta) + b' ,   |b'| <= D

and the adaptation signal is ``s = LP(delta) dz(e_tau, D) / k`` [rad^2]
(``dz`` the dead zone of ``controller.adaptation``), the update
``kf_hat += dt rho lambda s`` through the projection.

Why a dead zone sized from the sensors and not a smaller one: whenever
``|e_tau| > D >= |b'|``, the sign of ``e_tau`` is the sign of
``(k_f - k) LP(delta)``, so ``s`` has the sign of ``k_f - k``: every step
moves ``kf_hat`` toward the true stiffness, whatever the motion, the
friction, the contact or the controller's tracking error.  It stops where
``|k_f - k| |LP(delta)| <= D + |b'| <= 2 D``: a joint loaded to ``|tau|``
ends within ``2 D / |tau|`` (relative) of its stiffness, and a joint that
never carries more than ``D`` does not move at all (its stiffness is not
observable through a biased sensor).  ``D`` must therefore bound the bias,
drift, filtered noise and encoder quantisation of the real sensors (the
default, ``AdaptationRates.kf_dead_zone``, is sized on the docs' estimation
page).  The regressor is the measured deflection, not ``tau_tid / kf_hat``:
the required torque differs in sign from the spring's on a joint whose
friction holds it, which reversed the step.

Without a torque sensor the spring torque is taken as ``tau_tid`` (the
deflection error of eq. 40), and the guarantee above no longer holds.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .adaptation import dead_zone

#: Rows of the filter state (3, n): filtered torque, filtered deflection, primed (0/1).
TORQUE_F, DEFLECTION_F, PRIMED = 0, 1, 2
N_ROWS = 3


def low_pass_gain(cutoff_hz: float, dt: float) -> float:
    """Gain ``a`` of ``y += a (x - y)``: the exact discretisation of ``1 / (1 + s / w_c)``.

    ``cutoff_hz`` [Hz] > 0, ``dt`` [s] > 0.
    """
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def sensor_error_bound(k_f, bias: float, drift: float, noise: float, torque_resolution,
                       link_resolution: float, motor_resolution: float, cutoff_hz: float,
                       dt: float, drift_sigmas: float = 3.0,
                       noise_sigmas: float = 5.0) -> np.ndarray:
    """A bound of ``|b'|`` (module docstring) per joint [N m]: what ``D`` must cover.

    ``bias`` (the sensor's offset bound) ``+ drift_sigmas drift`` (the std of its
    slow drift) ``+ noise_sigmas noise sqrt(a / (2 - a))`` (the std of white
    noise of std ``noise`` after the filter of gain ``a = low_pass_gain(cutoff_hz,
    dt)``) ``+`` half the torque quantisation ``+ k_f`` times half a link and half
    a motor encoder step (the deflection's quantisation seen through the spring).
    Torques [N m], ``k_f`` [N m/rad] (n,), resolutions [rad] (the motor's on the
    link side), ``cutoff_hz`` [Hz], ``dt`` [s].
    """
    a = low_pass_gain(cutoff_hz, dt)
    filtered_noise = noise * math.sqrt(a / (2.0 - a))
    k_f = np.asarray(k_f, dtype=float)
    return (bias + drift_sigmas * drift + noise_sigmas * filtered_noise
            + 0.5 * np.asarray(torque_resolution, dtype=float)
            + 0.5 * k_f * (link_resolution + motor_resolution))


@njit(cache=True)
def deflection_signal(filt, i, torque, deflection, k, alpha, width) -> float:
    """``s = LP(delta) dz(LP(tau) - k LP(delta), width) / k`` of joint ``i`` [rad^2].

    Advances joint ``i``'s filters (rows of ``filt``) by one sample of the
    spring torque ``torque`` [N m] and the deflection ``deflection`` [rad];
    the first sample after ``reset`` starts them there.  ``k`` is ``kf_hat``
    [N m/rad], ``alpha`` the filters' gain, ``width`` the dead zone ``D`` [N m].
    """
    if filt[PRIMED, i] == 0.0:
        filt[TORQUE_F, i] = torque
        filt[DEFLECTION_F, i] = deflection
        filt[PRIMED, i] = 1.0
    else:
        filt[TORQUE_F, i] += alpha * (torque - filt[TORQUE_F, i])
        filt[DEFLECTION_F, i] += alpha * (deflection - filt[DEFLECTION_F, i])
    d = filt[DEFLECTION_F, i]
    return d * dead_zone(filt[TORQUE_F, i] - k * d, width) / k


__all__ = ["DEFLECTION_F", "N_ROWS", "PRIMED", "TORQUE_F", "deflection_signal", "low_pass_gain",
           "sensor_error_bound"]
