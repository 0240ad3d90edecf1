"""Why the UR5's sensor-fed contact chatter grows: ``vdc-lab study contact_growth``.

The 60 s contact run (``app.experiments.contact``, 12 contacts, seed 0, the
arm's contact admittance, fed by the wrist F/T sensor) with one change at a
time from the arm as it was before its friction rule (its description with the
adaptation rates of ``AdaptationRates()``, the Gen3's: ``before_rule``): an
adaptation frozen (its rates zero: the
estimate stays at its prior), the F/T sensor made exact (no noise,
quantisation or bias), the admittance's wrench low-pass halved, and the
same run fed by the observer or by the ground truth. Recorded per case: the
chatter (the 20-80 Hz band RMS of the true contact force) and the largest y
error of each contact, and per adapted family its smallest margins to its
bounds over the run (fractions of the bound box, ``contact.AdaptationRecorder``)
and how many of its entries sit at a bound at the end.
"""

from __future__ import annotations

import logging

import numpy as np

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

FILENAME = "contact_growth.json"
ROBOT = "ur5"
#: Simulated length of each case [s]: 12 contacts, as the long contact run.
SECONDS = 60.0


def before_rule(p, g):
    """The gains with the adaptation rates the description changes (its ``adaptation``
    section) back at ``AdaptationRates()``' defaults."""
    from controller.gains import AdaptationRates
    from controller.robot import load_robot

    defaults = AdaptationRates()
    changed = {n: getattr(defaults, n) for n in load_robot(ROBOT).adaptation}
    return p, g.replace(adaptation=g.adaptation.replace(**changed))


def _frozen(*names):
    def change(p, g):
        ad = g.adaptation
        zero = {n: (0.0 if np.ndim(getattr(ad, n)) == 0 else np.zeros_like(getattr(ad, n)))
                for n in names}
        return p, g.replace(adaptation=ad.replace(**zero))
    return change


def _exact_ft(p, g):
    ft = p.ft_sensor.replace(force_noise=0.0, torque_noise=0.0, force_resolution=0.0,
                             torque_resolution=0.0, force_bias=0.0, torque_bias=0.0)
    return p.replace(ft_sensor=ft), g


def _wrench_cutoff(hz):
    return lambda p, g: (p, g.replace(filters=g.filters.replace(wrench_cutoff_hz=hz)))


RHO_ALL = ("rho_link", "rho_object", "rho_a", "rho_b", "rho_kf")

#: study name -> (what it changes, changes applied in order after ``before_rule``,
#: force source[, sensor-noise seed, 0 if not given]).
CASES = {
    "described": ("ur5 before its friction rule (the Gen3's adaptation rates)", (), "sensor"),
    "frozen_inertia": ("inertia adaptation frozen (rho_link, rho_object 0)",
                       (_frozen("rho_link", "rho_object"),), "sensor"),
    "frozen_motor": ("motor-side adaptation frozen (rho_b 0)", (_frozen("rho_b"),), "sensor"),
    "frozen_link_friction": ("link friction adaptation frozen (rho_a 0)", (_frozen("rho_a"),),
                             "sensor"),
    "frozen_all": ("every adaptation frozen", (_frozen(*RHO_ALL),), "sensor"),
    "exact_ft": ("F/T sensor exact (no noise, quantisation, bias)", (_exact_ft,), "sensor"),
    "wrench_5hz": ("wrench low-pass 5 Hz (10 Hz described)", (_wrench_cutoff(5.0),), "sensor"),
    "observer": ("observer-fed", (), "observer"),
    "frozen_motor_observer": ("observer-fed, motor-side adaptation frozen (rho_b 0)",
                              (_frozen("rho_b"),), "observer"),
    "truth": ("truth-fed", (), "truth"),
    "frozen_motor_seed1": ("motor-side adaptation frozen (rho_b 0), seed 1: the friction rule",
                           (_frozen("rho_b"),), "sensor", 1),
    "frozen_link_friction_seed1": ("link friction adaptation frozen (rho_a 0), seed 1",
                                   (_frozen("rho_a"),), "sensor", 1),
    "described_seed1": ("ur5 before its friction rule, seed 1", (), "sensor", 1),
}


def run_case(changes, force_source: str, seconds: float = SECONDS, robot: str = ROBOT,
             seed: int = 0) -> dict:
    """The contact run on ``robot`` with ``changes`` for ``seconds`` and sensor-noise
    ``seed``; see the module docstring."""
    from app.experiments.common import plant_parameters, run_protocol
    from app.experiments.contact import OBSTACLE_DEPTH, AdaptationRecorder, contact_admittance
    from app.experiments.contact_analysis import band_rms, contact_intervals
    from app.simulation import Simulation, SimulationConfig
    from controller.gains import AdmittanceLimits, VdcGains

    adm, _ = contact_admittance(robot)
    plant = plant_parameters(seed, None, robot)
    # The loop's own defaults (Simulation with gains None on an arm without a map).
    gains = VdcGains.for_robot(robot).replace(limits=AdmittanceLimits(envelope=None),
                                              torque_limit=np.array(plant.joints.torque_limit))
    for change in (before_rule, *changes):
        plant, gains = change(plant, gains)
    sim = Simulation(SimulationConfig(plant=plant, admittance=adm, force_source=force_source,
                                      scenario="trajectory", gains=gains, robot=robot))
    sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
    recorder = AdaptationRecorder(sim.controller)
    logs = run_protocol(sim, seconds, lambda t: None, f"contact_growth/{force_source}",
                        recorder.on_tick)
    # The long contact's chatter and y error per contact phase (``contact.analyse``; its
    # Table 3 fit is left out: a phase the tool bounced off may be too short to fit).
    intervals = contact_intervals(logs["contact"].astype(bool))
    y_err = np.abs(logs["x"][:, 1] - logs["x_d"][:, 1])
    chatter = band_rms(logs["f_true"][:, 2], intervals, sim.plant.dt) if intervals else []
    adaptation = recorder.summary()
    at_end = {}
    for entry in adaptation["at_bound_at_end"]:
        at_end[entry["family"]] = at_end.get(entry["family"], 0) + 1
    return {
        "force_source": force_source,
        "chatter_band_rms_per_contact_N": np.round(chatter, 3).tolist(),
        "max_y_error_per_contact_mm": [round(1e3 * float(y_err[a:b].max()), 3)
                                       for a, b in intervals],
        "families": {name: {k: f[k] for k in ("min_upper_margin_over_run",
                                              "min_lower_margin_over_run",
                                              "lower_margin_at_half_run")}
                     for name, f in adaptation["families"].items()},
        "at_bound_at_end": at_end,
    }


def _one(name: str) -> dict:
    what, changes, source, *seed = CASES[name]
    log.info("contact_growth: %s", what)
    extra = {"seed": seed[0]} if seed else {}
    return {"case": what, **extra, **run_case(changes, source, seed=seed[0] if seed else 0)}


STUDIES = {name: (lambda name=name: _one(name)) for name in CASES}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """The cases ``studies`` into ``out/contact_growth.json``."""
    from controller.errors import InvalidParameter

    if seed is not None:
        raise InvalidParameter("study contact_growth runs seed 0 (the long contact's; a "
                               "case named _seed1 runs seed 1): "
                               "it takes no --seed")
    header = {"robot": ROBOT, "seconds": SECONDS, "seed": 0, "force_source": "per case"}
    return run_named_studies(out, studies, tuple(STUDIES), lambda n: STUDIES[n](), FILENAME, header)


__all__ = ["CASES", "STUDIES", "before_rule", "run_case", "run_study"]
