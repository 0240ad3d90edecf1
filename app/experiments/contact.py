"""Section 5.3 (Figs. 10 and 11, Table 3): compliant motion against an obstacle.

The tool follows x_d(t) = x0 + [0, 0.1 sin(pi t/5), 0.08 sin(2 pi t/5)] m for
two periods with Lambda_a = diag(15, 15, 6), Lambda_b = 0.2 I,
Lambda_c = diag(0.001, 0.001, 0.005) and f_d = 0, so it is stiff in x-y and
compliant in z (M_d, D_d, K_d = 40, 200, 1200 in z).  A horizontal obstacle
5.45 cm below x0 stops it in z.  The run is made twice: with the admittance
fed by the wrist F/T sensor and by the observer.

Table 3: M, D and K in z identified by least squares from what a real robot
measures (encoder positions, differenced and filtered, and the F/T force),
over every contact interval and all of them at once, at trims of 25-200 ms
(``contact_analysis.table3_spread``), and over the single window of the
first version (last contact, 50 ms trim).  Each contact also gets the
chatter metric (20-80 Hz band RMS of the true contact force) and its max y
error; the adapted parameters' margins to their bounds are sampled every
10 ms.  ``--duration 60`` gives the long contact run (12 contacts).
"""

from __future__ import annotations

import os

import numpy as np

from controller.hierarchical import AdmittanceVdcController
from controller.identification import identify_admittance
from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT
from controller.validation import positive_number

from app.choices import DEFAULT_CONTROLLER, DEFAULT_OBSERVER_RECIPE, DEFAULT_RENDERING

from app.simulation import Simulation, SimulationConfig, section53_admittance
from .arm import arm_summary
from .common import plant_parameters, run_protocol, write_outputs
from .contact_plots import plot, plot_long_contact
from .contact_analysis import (CHATTER_BAND_HZ, OSCILLATION_BAND_HZ, adapted_parameters, band_rms,
                               bound_margins, contact_intervals, filtered_errors,
                               oscillation_peak_hz, oscillation_rms, table3_spread)

#: The start's transient [s] (whole seconds): the first contact run rings an 18 Hz
#: mode for up to 2 s (0.25 mm in 1-2 s, then under 0.05 mm, robot 0, paper rendering).
START_TRANSIENT_S = 2.0
OBSTACLE_DEPTH = 0.0545  # obstacle surface below x0 [m]
PAPER_TABLE3 = {
    "desired": {"M": 40.0, "D": 200.0, "K": 1200.0},
    "sensor": {"M": 47.4, "D": 187.6, "K": 1228.8},
    "observer": {"M": 54.5, "D": 180.2, "K": 1288.6},
}
PAPER_MAX_Y_ERROR = 0.0025  # [m]
PAPER_DEEPEST_FORCE = 30.60  # [N]
AT_BOUND = 1e-3  # a margin below this fraction of the bound box counts as at the bound


def run(out: str, seed: int = 0, time_scale: float = 1.0, observer_model=None,
        duration: float | None = None, model_error_seed: int | None = None,
        rendering: str = DEFAULT_RENDERING, controller: str = DEFAULT_CONTROLLER,
        robot: str = DEFAULT_ROBOT, observer_recipe: str = DEFAULT_OBSERVER_RECIPE) -> dict:
    """Both force sources over ``duration`` [s] (default 20 s x ``time_scale``: 4 contacts),
    with the admittance rendered as ``rendering`` (``app.rendering``) by law
    ``controller`` (``app.controllers``; a law that adapts nothing has no
    ``adaptation`` entry), on arm ``robot`` (``app.experiments.arm``; the
    surface is placed from that arm's home tool pose; the admittance is the
    arm's ``contact_preset``, the paper's section 5.3 set unless its
    description names another, recorded as ``admittance``), with the observer
    model in ``observer_recipe`` (``app.choices.OBSERVER_RECIPES``; a given
    ``observer_model`` must be of that recipe)."""
    adm, adm_name = contact_admittance(robot)
    base = plant_parameters(seed, model_error_seed, robot)
    duration = 20.0 * time_scale if duration is None else positive_number(duration, "duration")
    desired = (PAPER_TABLE3["desired"] if adm_name is None else
               {"M": float(adm.M_d[2]), "D": float(adm.D_d[2]), "K": float(adm.K_d[2])})
    summary = {"experiment": "contact", **arm_summary(robot, "contact", observer_recipe),
               "admittance": adm_name or "section 5.3 (the paper's)", "rendering": rendering, "controller": controller, "seed": seed, "time_scale": time_scale, "duration_s": duration,
               "runs": {}, "desired": desired, "paper_reported": PAPER_TABLE3}
    all_logs = {}
    for source in ("sensor", "observer"):
        sim = Simulation(
            SimulationConfig(plant=base, admittance=adm, force_source=source, scenario="trajectory",
                             rendering=rendering, controller=controller, robot=robot,
                             observer_recipe=observer_recipe),
            observer_model=observer_model,
        )
        if time_scale != 1.0:
            sim.trajectory = type(sim.trajectory)(x0=sim.trajectory.x0, period=10.0 * time_scale)
        sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
        adapts = isinstance(sim.controller, AdmittanceVdcController)
        recorder = AdaptationRecorder(sim.controller) if adapts else None
        logs = run_protocol(sim, duration, lambda t: None, f"contact/{source}",
                            recorder.on_tick if adapts else None)
        if adapts:
            logs.update(recorder.arrays())
        result = analyse(logs, sim.plant.dt, adm)
        if adapts:
            result["adaptation"] = recorder.summary()
        summary["runs"][source] = result
        write_outputs(os.path.join(out, source), result, logs)
        plot(os.path.join(out, source), logs, source)
        if adapts:  # the chatter figure plots the adaptation beside it
            plot_long_contact(os.path.join(out, source), logs, result, source)
        all_logs[source] = logs
    write_outputs(out, summary, all_logs["observer"])
    return summary


def contact_admittance(robot: str = DEFAULT_ROBOT):
    """The admittance of the contact run on ``robot`` and its preset's name
    (None: the paper's section 5.3 set, ``section53_admittance``)."""
    from controller.robot import load_robot

    name = load_robot(robot).contact_preset
    if name is None:
        return section53_admittance(), None
    from app.dashboard.presets import load_presets

    by_name = {p.name: p for p in load_presets()}
    if name not in by_name:
        raise InvalidParameter(f"contact_preset {name!r} of the {robot} is not in "
                               f"assets/presets.json; the presets are {', '.join(by_name)}")
    return by_name[name].params, name


class AdaptationRecorder:
    """Samples the adapted parameters' margins to their bounds every ``every`` ticks.

    Margins are fractions of each parameter's bound box (``bound_margins``),
    kept per family and per side: a drift toward the upper bound (what the
    limit cycle of the paper rendering does to the Coulomb friction) and sitting on the
    lower one (the Coulomb friction estimates start at their physical floor,
    0, and must leave it) are different findings.
    """

    def __init__(self, controller, every: int = 10) -> None:
        self.controller = controller
        self.every = every
        self._k = 0
        self.start = {k: np.array(v[0]) for k, v in adapted_parameters(controller).items()}
        self.t, self.lower, self.upper, self.link_coulomb = [], {}, {}, []

    def on_tick(self, t: float) -> None:
        self._k += 1
        if self._k % self.every:
            return
        self.t.append(t)
        for name, (value, lo, hi) in adapted_parameters(self.controller).items():
            to_lower, to_upper = bound_margins(value, lo, hi)
            self.lower.setdefault(name, []).append(np.nanmin(to_lower))
            self.upper.setdefault(name, []).append(np.nanmin(to_upper))
        self.link_coulomb.append(np.array(self.controller.joints.theta_a_hat[:, 1]))

    def arrays(self) -> dict[str, np.ndarray]:
        out = {"adapt_t": np.asarray(self.t), "adapt_link_coulomb": np.asarray(self.link_coulomb)}
        out.update({f"adapt_upper_margin_{k}": np.asarray(v) for k, v in self.upper.items()})
        out.update({f"adapt_lower_margin_{k}": np.asarray(v) for k, v in self.lower.items()})
        return out

    def summary(self) -> dict:
        """Per family: smallest margins over the run; entries at a bound at the end."""
        result = {"families": {}, "at_bound_at_end": []}
        for name, (value, lo, hi) in adapted_parameters(self.controller).items():
            to_lower, to_upper = bound_margins(value, lo, hi)
            at = np.minimum(self.lower[name], self.upper[name]) < AT_BOUND if self.t else []
            result["families"][name] = {
                "min_upper_margin_over_run": float(np.min(self.upper[name])) if self.t else None,
                "min_lower_margin_over_run": float(np.min(self.lower[name])) if self.t else None,
                # the last sample with an entry at a bound [s] (None: never)
                "last_at_bound_s": float(np.asarray(self.t)[at][-1]) if np.any(at) else None,
                "upper_margin_at_end": float(np.nanmin(to_upper)),
                "lower_margin_at_end": float(np.nanmin(to_lower)),
                # halfway through the run: an estimate near its lower bound at
                # the end whose margin grew since is leaving it, not held there
                "lower_margin_at_half_run": (float(self.lower[name][len(self.t) // 2])
                                             if self.t else None),
            }
            for side, margin in (("lower", to_lower), ("upper", to_upper)):
                for index in zip(*np.nonzero(margin < AT_BOUND)):
                    result["at_bound_at_end"].append({
                        "family": name, "index": [int(i) for i in index], "side": side,
                        "value": float(np.asarray(value)[index]),
                        "start": float(self.start[name][index]),
                    })
        joints = self.controller.joints
        result["link_coulomb_at_end"] = np.asarray(joints.theta_a_hat[:, 1]).tolist()
        result["link_coulomb_upper"] = np.asarray(joints.theta_a_bounds.upper[:, 1]).tolist()
        result["any_at_upper_bound_over_run"] = bool(
            self.t and min(np.min(v) for v in self.upper.values()) < AT_BOUND)
        return result


def identify_in_contact(logs: dict, sl: slice, dt: float):
    """M, D, K in z over ``sl`` (Table 3) from the encoders and the F/T sensor."""
    z = filtered_errors(logs, dt)
    return identify_admittance(z[sl, 0], z[sl, 1], z[sl, 2], z[sl, 3])


def _tool_oscillation(logs: dict, osc: np.ndarray, dt: float) -> dict:
    """The tool error's 10-40 Hz oscillation (``contact_analysis.oscillation_rms``
    1 s windows ``osc``) [m], after ``START_TRANSIENT_S``."""
    skip = int(START_TRANSIENT_S)
    after = osc[skip:]
    worst = int(np.argmax(after.max(axis=0)))
    return {
        "band_hz": list(OSCILLATION_BAND_HZ),
        "rms_per_s_max_axis": after.max(axis=1).tolist(),
        "after_s": START_TRANSIENT_S,
        "max_rms_after_start": float(after.max()),
        "last_s_rms": dict(zip("xyz", osc[-1].tolist())),
        "worst_axis": "xyz"[worst],
        "peak_hz": oscillation_peak_hz((logs["x"] - logs["x_d"])[int(round(START_TRANSIENT_S / dt)):, worst], dt),
    }


def analyse(logs: dict, dt: float, adm) -> dict:
    contact = logs["contact"].astype(bool)
    intervals = contact_intervals(contact)
    result: dict = {"contact_intervals_s": [(float(logs["t"][a]), float(logs["t"][b - 1]))
                                            for a, b in intervals]}
    if not intervals:
        result["error"] = "no contact happened"
        return result
    y_err = logs["x"][:, 1] - logs["x_d"][:, 1]
    result["max_y_error_in_contact"] = float(np.max(np.abs(y_err[contact])))
    result["max_y_error_per_contact"] = [float(np.max(np.abs(y_err[a:b]))) for a, b in intervals]
    result["paper_max_y_error"] = PAPER_MAX_Y_ERROR
    result["chatter_band_rms_per_contact"] = band_rms(logs["f_true"][:, 2], intervals, dt).tolist()
    result["chatter_band_hz"] = list(CHATTER_BAND_HZ)
    osc = oscillation_rms(logs["x"] - logs["x_d"], dt)
    if len(osc) > START_TRANSIENT_S:
        result["tool_oscillation"] = _tool_oscillation(logs, osc, dt)
    desired_mdk = {"M": float(adm.M_d[2]), "D": float(adm.D_d[2]), "K": float(adm.K_d[2])}
    # The single window of the first version of this table: the last
    # interval, trimmed by 50 ms at each end (kept to compare with).
    a, b = intervals[-1]
    trim = int(0.05 / dt)
    sl = slice(a + trim, b - trim)
    m, d, k = identify_in_contact(logs, sl, dt)
    result["table3"] = {
        "identified": {"M": m, "D": d, "K": k},
        "error_pct": {
            "M": 100 * abs(m - desired_mdk["M"]) / desired_mdk["M"],
            "D": 100 * abs(d - desired_mdk["D"]) / desired_mdk["D"],
            "K": 100 * abs(k - desired_mdk["K"]) / desired_mdk["K"],
        },
        "interval_s": [float(logs["t"][sl.start]), float(logs["t"][sl.stop - 1])],
    }
    result["table3_spread"] = table3_spread(logs, dt, desired_mdk)
    f_meas = logs["f_sensor"][:, 2]
    # The paper's 30.60 N check at the deepest desired point of that interval.
    i = a + int(np.argmin(logs["x_d"][a:b, 2]))
    predicted = desired_mdk["K"] * (logs["x"][i, 2] - logs["x_d"][i, 2])
    # The full eq. (18) at that instant also has the M_d term: x_d accelerates there.
    acc_d = (logs["x_d"][i + 1, 2] - 2 * logs["x_d"][i, 2] + logs["x_d"][i - 1, 2]) / dt**2
    predicted_full = predicted - desired_mdk["M"] * acc_d
    result["deepest_point"] = {
        "t": float(logs["t"][i]),
        "x_d_z": float(logs["x_d"][i, 2]),
        "x_z": float(logs["x"][i, 2]),
        "predicted_force_eq18": float(predicted),
        "predicted_force_eq18_with_inertia": float(predicted_full),
        "measured_force": float(f_meas[i]),
        "paper_predicted": PAPER_DEEPEST_FORCE,
    }
    return result
