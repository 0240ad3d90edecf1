"""The FRF's protocol: the multisine's period and lines, the excitation, and one
closed-loop run of it (``run_condition``)."""

from __future__ import annotations

import numpy as np

from controller.errors import InvalidParameter
from controller.gains import VdcGains
from controller.robot import DEFAULT_ROBOT
from controller.validation import finite_number

from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING
from app.frf_analysis import Multisine, interleaved_lines

from ._sets import KNOWN_SETS, AdmittanceSet

#: The default multisine period T_p [s]: lines every 0.1 Hz.
PERIOD = 10.0
#: The shortest and longest period ``check_period`` accepts [s]: the fit needs
#: two lines of each axis within ``FIT_BAND_HZ`` (z's second line is 6 / T_p).
PERIOD_RANGE = (2.0, 100.0)
DEFAULT_PERIODS = 3  # per run; the first is dropped, two are averaged
TOP_LINE_HZ = 5.0  # the highest line, whatever the period [Hz]
TARGET_BAND_HZ = (0.1, 3.0)  # where the target is 1 dB / 5 deg
FIT_BAND_HZ = (0.1, 3.0)
CONDITIONS = ("free", "contact")
#: The inner loop's own compliance: free space with the desired admittance
#: scaled by ``HELD_SCALE`` (M_d, D_d, K_d x 1000), so that the admittance
#: barely moves the target and X / F is what the arm yields around it.
HELD = "held"
HELD_SCALE = 1000.0
HELD_SOURCES = ("observer", "truth")
#: |X/F| of the held arm below this fraction of |H_d| keeps the rendering
#: within 5 deg (and 0.4 dB) whatever the phase of the two: tan(5 deg).
LIMIT_RATIO = float(np.tan(np.radians(5.0)))
CONTACT_PRELOAD = 4.0  # constant push in contact, in units of the z multisine's RMS (+ 5 N)
SURFACE_BELOW_TOOL = 2e-4  # obstacle surface below the tool's start [m]
AXES = "xyz"


def check_period(period) -> float:
    """``period`` T_p [s] as a float, or ``InvalidParameter``: within
    ``PERIOD_RANGE`` and a whole number of control ticks (1 ms)."""
    period = finite_number(period, "FRF multisine period [s]", *PERIOD_RANGE)
    ticks = round(period * 1000.0)
    if abs(ticks - period * 1000.0) > 1e-6:
        raise InvalidParameter(f"FRF multisine period [s] must be a whole number of 1 ms ticks, "
                               f"got {period:g}")
    return period


def axis_lines(period: float = PERIOD) -> list[np.ndarray]:
    """The harmonic numbers of x, y and z (interleaved, k mod 3): k = 1 .. T_p * ``TOP_LINE_HZ``,
    the lines 1 / T_p .. 5 Hz every 1 / T_p."""
    return interleaved_lines(1, int(round(check_period(period) * TOP_LINE_HZ)), 3)


def excitation(adm_set: AdmittanceSet, seed: int, period: float = PERIOD) -> list[Multisine]:
    """The three axes' multisines of period ``period`` [s] (phases from ``seed``)."""
    rng = np.random.default_rng(seed)
    return [Multisine.random_phases(period, k, rms, rng)
            for k, rms in zip(axis_lines(period), adm_set.force_rms)]


def preload(adm_set: AdmittanceSet) -> float:
    """The constant downward push in contact [N]."""
    return CONTACT_PRELOAD * adm_set.force_rms[2] + 5.0


def run_condition(set_name: str, condition: str, source: str, seed: int, periods: int,
                  observer_model=None, rendering=DEFAULT_RENDERING,
                  configure=None, controller: str = DEFAULT_CONTROLLER,
                  robot: str = DEFAULT_ROBOT, period: float = PERIOD) -> dict[str, np.ndarray]:
    """One closed-loop run of law ``controller`` (``app.controllers``) on arm
    ``robot`` (``controller.robot.ROBOTS``), ``periods`` multisine periods of
    ``period`` [s] (``check_period``); returns the per-tick arrays the
    analysis needs.

    ``rendering`` is a name of ``app.rendering`` or a ``Rendering`` (a
    study's variant, ``vdc-lab study rendering``).

    ``configure(sim)``, if given, is called once on the built ``Simulation``
    before the run (a study's change to it, e.g. ``vdc-lab study robustness``).
    """
    from app.simulation import Simulation, SimulationConfig

    from ..common import plant_parameters, run_protocol

    adm_set = KNOWN_SETS[set_name]
    period = check_period(period)
    plant = plant_parameters(seed, robot=robot)
    scale = HELD_SCALE if condition == HELD else 1.0
    # Held, the admittance is far outside the measured envelope on purpose.
    base = VdcGains() if robot == DEFAULT_ROBOT else VdcGains.for_robot(robot)
    gains = (base.replace(torque_limit=np.array(plant.joints.torque_limit))
             if condition == HELD else None)
    sim = Simulation(SimulationConfig(plant=plant, admittance=adm_set.admittance(scale), gains=gains,
                                      force_source=source, rendering=rendering,
                                      controller=controller, robot=robot),
                     observer_model=observer_model)
    if configure is not None:
        configure(sim)
    sines = excitation(adm_set, seed, period)
    push = preload(adm_set) if condition == "contact" else 0.0
    if condition == "contact":
        sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - SURFACE_BELOW_TOOL)
    ramp = 0.5 * period

    def wrench(t: float) -> np.ndarray:
        w = np.zeros(6)
        for a, ms in enumerate(sines):
            w[a] = ms.value(t)
        if push:
            s = min(t / ramp, 1.0)
            w[2] -= push * (3 * s * s - 2 * s**3)
        return w

    logs = run_protocol(sim, periods * period, wrench,
                        f"frf/{sim.rendering.name}/{set_name}/{condition}/{source}")
    keep = ("t", "f_true", "f_human", "f_est", "f_sensor", "x", "contact")
    out = {k: logs[k] for k in keep}
    limit = np.asarray(plant.joints.torque_limit)
    out["saturated"] = np.any(np.abs(logs["tau_motor"]) >= limit - 1e-9, axis=1)
    return out
