"""``vdc-lab experiment frf``: the rendered admittance's frequency response, per axis.

Protocol (``/work/shared/notes/measuring-admittance.md``): the human applies
a periodic multisine force at {E}, on the lines 1 / T_p .. 5 Hz every 1 / T_p
(T_p = ``PERIOD`` = 10 s unless ``run`` is given another ``period``), each
axis on its own interleaved lines (k mod 3) with random phases, for several
periods; the first period (start-up, and in contact the preload ramp) is dropped.  The FRF is ``X / F`` per axis, X the true tool
position and F the true external force (human + contact), by the H1 estimate
of ``app.frf_analysis``, compared line by line with ``1 / (K_d - M_d w^2 + j D_d w)``.

Conditions: in free space, and in contact: the obstacle's surface just
under the tool, and a constant human push down (``CONTACT_PRELOAD`` times the
z multisine's RMS, ramped in during the first period) that keeps the tool
on it.  Every admittance set of ``ADMITTANCE_SETS`` runs with the admittance
fed by the observer, the F/T sensor and the ground truth.  The runs are
independent and go to Ray workers (one per core).
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter
from controller.gains import VdcGains
from controller.robot import DEFAULT_ROBOT
from controller.validation import finite_number

from app.choices import DEFAULT_CONTROLLER, DEFAULT_RENDERING, FORCE_SOURCES

from app.frf_analysis import (Multisine, admittance_response, compare, estimate_frf, fit_mdk,
                           interleaved_lines, response_to_force_error, valid_up_to)

log = logging.getLogger(__name__)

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


@dataclass(frozen=True)
class AdmittanceSet:
    """One admittance to measure, and the multisine RMS per axis that drives it [N]."""

    name: str
    note: str
    M_d: tuple[float, float, float]
    D_d: tuple[float, float, float]
    K_d: tuple[float, float, float]
    force_rms: tuple[float, float, float]

    def admittance(self, scale: float = 1.0) -> AdmittanceParameters:
        """M_d, D_d, K_d, all times ``scale`` (``HELD_SCALE`` for the held condition)."""
        return AdmittanceParameters(M_d=np.multiply(self.M_d, scale), D_d=np.multiply(self.D_d, scale),
                                    K_d=np.multiply(self.K_d, scale))


#: Across the realizable range (``assets/envelope.json`` and
#: ``assets/envelope_compensated.json``: the light set's K_d/D_d of 5 1/s at
#: D_d = 50 N s/m limit-cycled against the 20 kN/m surface, 2 1/s is stable;
#: its M_d/D_d of 0.05 s is the smallest the compensated rendering's sweep measured).
#: The force RMS moves the tool by a few mm where the set is soft and a few
#: tenths of a mm where it is stiff, and keeps the peak force under ~60 N.
ADMITTANCE_SETS = {
    s.name: s for s in (
        AdmittanceSet("table1", "Table 1, free drag (K_d = 0)",
                      (25.0, 25.0, 12.5), (250.0, 250.0, 125.0), (0.0, 0.0, 0.0), (3.0, 3.0, 2.0)),
        AdmittanceSet("section53", "section 5.3: stiff in x-y, compliant in z",
                      (200.0, 200.0, 40.0), (1000.0, 1000.0, 200.0), (15000.0, 15000.0, 1200.0),
                      (15.0, 15.0, 3.0)),
        AdmittanceSet("stiff", "stiff: Lambda_a = 40 1/s, Lambda_b = 0.1 s",
                      (40.0, 40.0, 40.0), (400.0, 400.0, 400.0), (16000.0, 16000.0, 16000.0),
                      (15.0, 15.0, 10.0)),
        AdmittanceSet("light", "light: D_d = 50 N s/m, Lambda_b = 0.05 s, Lambda_a = 2 1/s",
                      (2.5, 2.5, 2.5), (50.0, 50.0, 50.0), (100.0, 100.0, 100.0), (1.5, 1.5, 1.5)),
    )
}

#: Sets run only when named (``--sets``): a set that suits another arm than the
#: Gen3 (``assets/presets.json``; the arm's description lists the preset).
MORE_SETS = {
    s.name: s for s in (
        AdmittanceSet("section53_lb01", "section 5.3 at Lambda_b = 0.1 s: half its M_d, the FR3's "
                      "preset", (100.0, 100.0, 20.0), (1000.0, 1000.0, 200.0),
                      (15000.0, 15000.0, 1200.0), (15.0, 15.0, 3.0)),
    )
}
#: Every set ``run`` knows by name.
KNOWN_SETS = {**ADMITTANCE_SETS, **MORE_SETS}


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

    from .common import plant_parameters, run_protocol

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


def applied_force(logs: dict) -> np.ndarray:
    """The force that acted over each tick, aligned with the position at its end (N, 3).

    The human wrench logged at tick k acted over the tick that ends there; the
    plant's contact wrench is evaluated at the state of tick k and acts over
    the *next* tick, so it is shifted by one.
    """
    human = logs["f_human"][:, :3]
    contact = logs["f_true"][:, :3] - human
    shifted = np.vstack([contact[:1], contact[:-1]])
    return human + shifted


def used_force(logs: dict, source: str) -> np.ndarray:
    """The force the admittance read, per tick (N, 3): observer, sensor or truth."""
    return logs[{"observer": "f_est", "sensor": "f_sensor", "truth": "f_true"}[source]][:, :3]


def analyse(logs: dict, adm_set: AdmittanceSet, dt: float, condition: str = "free",
            source: str = "truth", lead_s: float | None = None, period: float = PERIOD) -> dict:
    """Per axis: lines, rendered and desired H, errors, coherence, fitted M/D/K,
    of a run of multisine period ``period`` [s] (``run_condition``'s).

    Also, per axis, the FRF of the force the admittance read over the true
    force (``force_read_*``: the estimate's lag and gain). In the ``held``
    condition the desired admittance is the set's own (not scaled): the
    ``limit_ratio`` per line is |X/F| / |H_d|, and ``limit_up_to_hz`` the
    frequency up to which it stays below ``LIMIT_RATIO``. With ``lead_s``
    (the virtual model's lead over the force path [s], a rendering that has
    one), observer-fed, ``given_force_read`` is the rendering with the force
    estimate's error taken out (``_given_force_read``).
    """
    force = applied_force(logs)
    read = used_force(logs, source) if "f_est" in logs else None
    result = {}
    for a, lines in enumerate(axis_lines(period)):
        frf = estimate_frf(force[:, a], logs["x"][:, a], dt, period, lines)
        m, d, k = adm_set.M_d[a], adm_set.D_d[a], adm_set.K_d[a]
        cmp = compare(frf, m, d, k)
        fit = fit_mdk(frf, FIT_BAND_HZ)
        band = (frf.frequency >= TARGET_BAND_HZ[0]) & (frf.frequency <= TARGET_BAND_HZ[1] + 1e-9)
        axis = result[AXES[a]] = {
            "frequency_hz": frf.frequency,
            "response_re": frf.response.real,
            "response_im": frf.response.imag,
            "magnitude_error_db": cmp.magnitude_error_db,
            "phase_error_deg": cmp.phase_error_deg,
            "coherence": frf.coherence,
            "valid_up_to_hz": cmp.valid_up_to_hz,
            "max_abs_db_to_3hz": float(np.max(np.abs(cmp.magnitude_error_db[band]))),
            "max_abs_deg_to_3hz": float(np.max(np.abs(cmp.phase_error_deg[band]))),
            "min_coherence_to_3hz": float(np.min(frf.coherence[band])),
            "fit": {"M": fit.M, "D": fit.D, "K": fit.K, "band_hz": list(fit.band_hz)},
            "desired": {"M": m, "D": d, "K": k},
            "periods_averaged": frf.periods,
        }
        if read is not None:
            est = estimate_frf(force[:, a], read[:, a], dt, period, lines)
            axis["force_read_db"] = 20 * np.log10(np.abs(est.response))
            axis["force_read_deg"] = np.degrees(np.angle(est.response))
            # Observer-fed only: the F/T reading carries the gripper's inertial
            # force, itself a response of the motion, so its "error" is not an input.
            if lead_s is not None and source == "observer" and condition != HELD:
                axis["given_force_read"] = _given_force_read(
                    force[:, a], read[:, a], logs["x"][:, a], dt, lines, (m, d, k), band, lead_s,
                    period)
        if condition == HELD:
            ratio = np.abs(frf.response) / np.abs(admittance_response(frf.frequency, m, d, k))
            axis["limit_ratio"] = ratio
            axis["limit_up_to_hz"] = valid_up_to(frf.frequency, ratio < LIMIT_RATIO)
    result["contact_fraction"] = float(np.mean(logs["contact"][int(period / dt):]))
    if "saturated" in logs:  # ticks with a motor at its peak torque
        result["saturated_tick_fraction"] = float(np.mean(logs["saturated"]))
    return result


def _given_force_read(force, read, x, dt, lines, mdk, band, lead_s: float,
                      period: float = PERIOD) -> dict:
    """The rendering with the force estimate's error taken out: ``x`` less the
    desired admittance's response to ``read`` advanced by ``lead_s`` (the
    virtual model is tracked that far ahead, so that is the force it renders)
    minus ``force`` (``response_to_force_error``), against the true force,
    compared with the desired admittance. Exact where the arm's own yield to
    the part of the push the estimate missed (the ``held`` condition) is
    small next to |H_d|."""
    n = int(round(lead_s / dt))
    led = np.concatenate([read[n:], np.repeat(read[-1:], n)]) if n > 0 else read
    error = led - force
    m, d, k = mdk
    frf = estimate_frf(force, x - response_to_force_error(error, dt, m, d, k), dt, period, lines)
    cmp = compare(frf, m, d, k)
    return {"magnitude_error_db": cmp.magnitude_error_db, "phase_error_deg": cmp.phase_error_deg,
            "valid_up_to_hz": cmp.valid_up_to_hz,
            "max_abs_db_to_3hz": float(np.max(np.abs(cmp.magnitude_error_db[band]))),
            "max_abs_deg_to_3hz": float(np.max(np.abs(cmp.phase_error_deg[band])))}


def _jobs(sets, conditions, sources):
    # Source by source (the observer first: the target is observer-fed).
    for src in sources:
        for s in sets:
            for c in conditions:
                if c != HELD or src in HELD_SOURCES:
                    yield s, c, src


def _check(name, values, options):
    bad = [v for v in values if v not in options]
    if bad:
        raise InvalidParameter(f"unknown {name} {bad}; valid: {', '.join(options)}")


def run(out: str, seed: int = 0, periods: int = DEFAULT_PERIODS, observer_model=None, sets=None,
        conditions=CONDITIONS + (HELD,), sources=FORCE_SOURCES, workers: int | None = None,
        reuse_logs: bool = False, rendering: str = DEFAULT_RENDERING,
        controller: str = DEFAULT_CONTROLLER, robot: str = DEFAULT_ROBOT,
        period: float = PERIOD) -> dict:
    """Every (set, condition, source) run, analysed, plotted, summarised in ``out``.

    The ``held`` condition runs only with the ``HELD_SOURCES``; ``rendering``
    is ``app.rendering``'s (``"paper"`` or ``"compensated"``), ``controller``
    the law (``app.controllers``), ``robot`` the arm (``app.experiments.arm``:
    each runs the observer model identified on it; another than the Gen3 has
    no envelope check; the summary says so).

    Each run's log goes to ``out/runs/<set>_<condition>_<source>.npz``
    (generated data, not in git).

    Args:
        periods: periods per run (the first is dropped); at least 3.
        period: the multisine's period T_p [s] (``check_period``): the lines
            are 1 / T_p .. 5 Hz every 1 / T_p, a run lasts ``periods * period``.
        sets, conditions, sources: subsets (default: all).
        workers: Ray workers (default: one per core; 1 runs in this process).
        reuse_logs: analyse the logs already in ``out/runs`` (same seed,
            periods and period) instead of simulating them again.
    """
    sets = list(ADMITTANCE_SETS) if sets is None else list(sets)
    _check("admittance set", sets, list(KNOWN_SETS))
    _check("condition", conditions, CONDITIONS + (HELD,))
    from app.rendering import rendering as check_rendering

    check_rendering(rendering)
    _check("force source", sources, FORCE_SOURCES)
    if not (isinstance(periods, int) and periods >= 3):
        raise InvalidParameter(f"periods must be an integer >= 3 (one is dropped), got {periods!r}")
    period = check_period(period)
    from controller.robot import load_robot

    load_robot(robot)
    jobs, refused = refused_jobs(list(_jobs(sets, conditions, sources)), rendering)
    results = _cached_runs(out, jobs, seed, periods, observer_model, workers, reuse_logs, rendering,
                           controller, robot, period)
    return summarise(out, jobs, results, seed, periods, rendering, refused, controller, robot,
                     period)


def refused_jobs(jobs, rendering: str):
    """``jobs`` split into the runnable ones and ``{"set/condition/source": reason}``
    for those the rendering refuses (``Rendering.refusal``): not run, reported."""
    from app.rendering import rendering as named_rendering

    r = named_rendering(rendering)
    keep, refused = [], {}
    for s, c, src in jobs:
        reason = r.refusal(KNOWN_SETS[s].admittance(), src)
        if reason is None:
            keep.append((s, c, src))
        else:
            refused[f"{s}/{c}/{src}"] = reason
    return keep, refused


def summarise_logs(out: str, robot: str | None = None) -> dict:
    """Analyse every run log already in ``out/runs`` (one seed, period count and period) into ``out``.

    For a report assembled from runs made by several ``run`` calls (copied
    into one ``runs`` folder): nothing is simulated. ``robot``, if given,
    must be the arm the logs were run on (a log without one is the Gen3's).
    """
    folder = os.path.join(out, "runs")
    names = sorted(f for f in os.listdir(folder) if f.endswith(".npz")) if os.path.isdir(folder) else []
    if not names:
        raise InvalidParameter(f"no run logs in {folder!r}; run 'vdc-lab experiment frf' first")
    jobs, results, meta, renderings = [], [], set(), set()
    for name in names:
        s, c, src = name[:-4].rsplit("_", 2)
        with np.load(os.path.join(folder, name)) as data:
            results.append({k: data[k] for k in data.files})
        meta.add((int(results[-1]["seed"]), int(results[-1]["periods"]),
                  float(results[-1].get("period", PERIOD))))
        renderings.add((str(results[-1].get("rendering", DEFAULT_RENDERING)),
                        str(results[-1].get("controller", DEFAULT_CONTROLLER)),
                        str(results[-1].get("robot", DEFAULT_ROBOT))))
        jobs.append((s, c, src))
    if len(meta) != 1 or len(renderings) != 1:
        raise InvalidParameter(f"the logs in {folder!r} mix seeds/periods/renderings/controllers/"
                               f"robots: "
                               f"{sorted(meta)}, {sorted(renderings)}")
    (seed, periods, period), = meta
    order = {j: i for i, j in enumerate(_jobs(KNOWN_SETS, CONDITIONS + (HELD,), FORCE_SOURCES))}
    ranked = sorted(zip(jobs, results), key=lambda jr: order[jr[0]])
    name, controller, logged_robot = renderings.pop()
    if robot is not None and robot != logged_robot:
        raise InvalidParameter(f"the logs in {folder!r} were run on the {logged_robot}, not the "
                               f"{robot}: pass --robot {logged_robot}")
    _, refused = refused_jobs(list(_jobs(ADMITTANCE_SETS, CONDITIONS + (HELD,), FORCE_SOURCES)), name)
    return summarise(out, [j for j, _ in ranked], [r for _, r in ranked], seed, periods, name,
                     refused, controller, logged_robot, period)


def virtual_lead(rendering_name, source: str) -> float | None:
    """The lead [s] ``rendering_name`` (a name or a ``Rendering``) tracks its
    virtual model with, fed by ``source`` (as ``Simulation`` sets it), or None
    for a rendering without one."""
    from app.rendering import rendering

    r = rendering(rendering_name)
    if not r.lead_force_delay:
        return None
    return r.force_delay(source, r.observer_gain, r.wrench_cutoff(VdcGains(), source)) if source != "truth" else 0.0


def summarise(out: str, jobs, results, seed: int, periods: int, rendering: str = DEFAULT_RENDERING,
              refused: dict | None = None, controller: str = DEFAULT_CONTROLLER,
              robot: str = DEFAULT_ROBOT, period: float = PERIOD) -> dict:
    """Analyse, write ``summary.json`` and the Bode plots of the given runs
    (of multisine period ``period`` [s])."""
    from .arm import arm_summary
    from .common import savefig, write_summary
    from .frf_plots import plot_bode

    dt = 1e-3
    sets = list(dict.fromkeys(s for s, _, _ in jobs))
    summary = {"experiment": "frf", **arm_summary(robot, "frf"), "rendering": rendering, "controller": controller, "seed": seed, "periods": periods, "period_s": period,
               "target_band_hz": list(TARGET_BAND_HZ), "fit_band_hz": list(FIT_BAND_HZ),
               "sets": {s: {"note": KNOWN_SETS[s].note,
                            "force_rms": list(KNOWN_SETS[s].force_rms),
                            "preload_in_contact": preload(KNOWN_SETS[s])} for s in sets},
               "runs": {}, "refused": dict(refused or {})}
    for (s, c, src), logs in zip(jobs, results):
        summary["runs"].setdefault(s, {}).setdefault(c, {})[src] = analyse(
            logs, KNOWN_SETS[s], dt, c, src, virtual_lead(rendering, src), period)
    write_summary(out, summary)
    for s, conditions in summary["runs"].items():
        for c, runs in conditions.items():
            if c == HELD:
                continue
            savefig(plot_bode(KNOWN_SETS[s], c, runs), out, f"frf_{s}_{c}.png")
    return summary


def _cached_runs(out, jobs, seed, periods, observer_model, workers, reuse_logs, rendering,
                 controller=DEFAULT_CONTROLLER, robot=DEFAULT_ROBOT, period=PERIOD):
    """The runs' logs, from ``out/runs`` where allowed, else simulated and saved as each ends."""
    folder = os.path.join(out, "runs")
    os.makedirs(folder, exist_ok=True)
    paths = [os.path.join(folder, f"{s}_{c}_{src}.npz") for s, c, src in jobs]
    results: list = [None] * len(jobs)
    if reuse_logs:
        for i, path in enumerate(paths):
            if os.path.exists(path):
                with np.load(path) as data:
                    same = (int(data["seed"]) == seed and int(data["periods"]) == periods
                            and str(data["rendering"]) == rendering if "rendering" in data.files
                            else False) and str(data["controller"] if "controller" in data.files
                                                else DEFAULT_CONTROLLER) == controller
                    same = same and str(data["robot"] if "robot" in data.files
                                        else DEFAULT_ROBOT) == robot
                    same = same and float(data["period"] if "period" in data.files
                                          else PERIOD) == period
                    if same:
                        results[i] = {k: data[k] for k in data.files}
    todo = [i for i, r in enumerate(results) if r is None]

    def done(k: int, logs: dict) -> None:
        i = todo[k]
        np.savez_compressed(paths[i], seed=seed, periods=periods, period=period,
                            rendering=rendering, controller=controller, robot=robot, **logs)
        results[i] = logs

    _run_jobs([jobs[i] for i in todo], seed, periods, observer_model, workers, done, rendering,
              controller, robot, period)
    return results


def _run_jobs(jobs, seed, periods, observer_model, workers, done, rendering=DEFAULT_RENDERING,
              controller=DEFAULT_CONTROLLER, robot=DEFAULT_ROBOT, period=PERIOD) -> None:
    """Run every job, calling ``done(index, logs)`` as each finishes."""
    if not jobs:
        return
    if workers is None:
        workers = os.cpu_count() or 1
    if workers <= 1 or len(jobs) <= 1:
        if observer_model is None:
            from .arm import observer_model_for

            observer_model = observer_model_for(robot)
        for k, (s, c, src) in enumerate(jobs):
            done(k, run_condition(s, c, src, seed, periods, observer_model, rendering,
                                  controller=controller, robot=robot, period=period))
        return
    # Under ``uv run`` Ray would otherwise package the tree and build a fresh
    # environment for its workers (slow enough to time out on a loaded
    # machine); Ray reads this when it is imported.  Its workers are niced to
    # 15 by default, which on a shared machine starves a compute-bound run.
    os.environ.setdefault("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")
    os.environ.setdefault("RAY_worker_niceness", "0")
    import ray

    started = not ray.is_initialized()
    if started and not _start_ray(ray, workers):
        log.warning("frf: Ray did not start; running the %d runs in this process", len(jobs))
        _run_jobs(jobs, seed, periods, observer_model, 1, done, rendering, controller, robot,
                  period)
        return
    try:
        remote = ray.remote(num_cpus=1)(run_condition)
        pending = {remote.remote(s, c, src, seed, periods, None, rendering, None, controller,
                                 robot, period): k
                   for k, (s, c, src) in enumerate(jobs)}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            k = pending.pop(ready[0])
            done(k, ray.get(ready[0]))
            log.info("frf: %s finished (%d to go)", "/".join(jobs[k]), len(pending))
    finally:
        if started:
            ray.shutdown()


def _start_ray(ray, workers: int, attempts: int = 3) -> bool:
    """A local Ray with ``workers`` CPUs; False if its raylet keeps timing out (a loaded machine)."""
    for _ in range(attempts):
        try:
            # address="local": a cluster of its own, never another process's
            # (Ray otherwise joins the one /tmp/ray/ray_current_cluster names).
            ray.init(address="local", num_cpus=workers, include_dashboard=False,
                     log_to_driver=False,
                     logging_level=logging.WARNING, configure_logging=False)
            return True
        except Exception as exc:  # Ray raises a bare Exception when its raylet starts too slowly
            if "timed out during startup" not in str(exc):
                raise
            log.warning("frf: Ray did not start in time; trying again")
            ray.shutdown()
    return False
