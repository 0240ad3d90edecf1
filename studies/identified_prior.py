"""The identified recipe's prior weight: ``vdc-lab study identified_prior``.

The joint inertial + friction fit (``app.identification.fit.fit_observer_model``)
is a MAP estimate: the data rows weigh ``1 / sigma_tau``, the nominal URDF's
rows ``1 / sigma_j``. Per arm, the shipped identification's excitation
(``record_identification_data``: 60 s, seed 0, and the held-out excitation of
seed 1000 that no fit sees) is recorded once and fitted for each
``sigma_tau`` of ``SIGMAS``: fixed values, the one the one-standard-error rule
picks by cross-validation (``RULE``, the default of ``fit_observer_model`` and so
what ``vdc-lab identify`` ships) and the misfit per independent sample that fit
measures (``MISFIT``, the rule before it); recorded per value:

- the held-out torque residual of the fitted model (``held_out_residual``,
  per joint and its RMS over the joints) [N m], beside the fit's own residual;
- the joint-space inertia's deviation from the nominal URDF: the largest
  ``|M_id,ii / M_nom,ii - 1|`` at home and over the held-out excitation's poses,
  and the study's model check at home (``inertia_against_nominal``);
- the share of ticks with a motor at its peak torque in the first
  ``SECONDS`` of the six-axis protocol with that model as the observer's
  (``identified_saturation.run_case``, the "identified" case).

And per arm, what a principled sigma_tau reads from the data: the torque the
``nominal_inertia`` recipe (the same friction class on the nominal URDF)
leaves on the fitted excitation, per joint its RMS and its integrated
autocorrelation time in samples (the fit's rows are that many times fewer
independent ones), and the noise of the torque sensors after the processing.
"""

from __future__ import annotations

import json
import logging

import numpy as np

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

FILENAME = "identified_prior.json"
ARMS = ("gen3", "fr3", "ur5")
#: The rows that are not a fixed sigma_tau: the one-standard-error rule's choice
#: (``app.identification.prior_weight``, the shipped models' weight) and the misfit
#: per independent sample that fit measured
#: (``app.identification.fit.misfit_per_independent_sample``) taken as sigma_tau.
RULE, MISFIT = "one_standard_error", "misfit"
#: The sigma_tau [N m] swept, after the two measured rows (``RULE`` first: it
#: measures the misfit ``MISFIT`` uses).
SIGMAS = (RULE, MISFIT, 0.1, 0.3, 1.0, 3.0)
#: Excitation length [s] (the shipped identification's) and the saturation run's [s].
DURATION_S = 60.0
SECONDS = 1.0
#: Every this many processed samples of the held-out excitation, a pose for the
#: inertia's deviation.
POSE_STRIDE = 25


def diagonal_deviation(ident, nominal, poses: np.ndarray) -> float:
    """The largest ``|M_id,ii(q) / M_nom,ii(q) - 1|`` over ``poses`` (k, n) [-]."""
    import pinocchio as pin

    d_id, d_nom = ident.model.createData(), nominal.model.createData()
    worst = 0.0
    for q in poses:
        ratio = (np.diag(pin.crba(ident.model, d_id, q)) /
                 np.diag(pin.crba(nominal.model, d_nom, q)))
        worst = max(worst, float(np.abs(ratio - 1.0).max()))
    return worst


def _rms(per_joint) -> float:
    return float(np.sqrt(np.mean(np.square(per_joint))))


def sweep_arm(robot: str, sigmas=SIGMAS, duration_s: float = DURATION_S,
              seconds: float = SECONDS) -> dict:
    """The sweep on ``robot``; see the module docstring."""
    from app.identification.fit import (DECIMATE, PROCESS_CUTOFF_HZ, autocorrelation_time,
                                        fit_friction_on_nominal, fit_observer_model,
                                        load_joints)
    from app.identification.residual import held_out_residual, rigid_body_torque
    from app.identification.recording import record_identification_data
    from controller.errors import InvalidParameter
    from controller.identification import model_with_parameters
    from controller.model import nominal_arm_model

    from .identified_saturation import CASES, inertia_against_nominal, run_case

    sigmas = tuple(sigmas)
    if MISFIT in sigmas and (RULE not in sigmas or sigmas.index(RULE) > sigmas.index(MISFIT)):
        raise InvalidParameter(f"the {MISFIT!r} row takes the misfit the {RULE!r} row measures: "
                               f"list {RULE!r} before it, got {sigmas}")
    data = record_identification_data(duration_s, 0, robot=robot)
    nominal = nominal_arm_model(robot)
    qs, dqs, ddqs, taus = data.fit_data
    eq8, _ = fit_friction_on_nominal(nominal, qs, dqs, ddqs, taus, min_smoothing=data.quantum)
    load = load_joints(nominal, qs, dqs, ddqs, taus, eq8)
    paper, _ = fit_friction_on_nominal(nominal, qs, dqs, ddqs, taus, min_smoothing=data.quantum,
                                       load_dependent=load)
    left = taus - rigid_body_torque(nominal, qs, dqs, ddqs) - paper.torque(dqs, taus)
    rms = np.sqrt(np.mean(left ** 2, axis=0))
    corr = autocorrelation_time(left)
    poses = data.validation_data[0][::POSE_STRIDE]
    held_paper = held_out_residual(nominal, paper, *data.validation_data)
    # The sensors' white noise through the processing's low-pass (about its cut-off's
    # noise bandwidth).
    noise = data.params.torque_sensors.noise * np.sqrt(2.0 * PROCESS_CUTOFF_HZ * data.plant.dt)
    out = {
        "nominal_inertia": {
            "fit_residual_rms_Nm": np.round(rms, 4).tolist(),
            "fit_residual_autocorrelation_samples": np.round(corr, 1).tolist(),
            "sample_period_s": data.plant.dt * DECIMATE,
            "effective_sigma_Nm": np.round(rms * np.sqrt(corr), 3).tolist(),
            "held_out_residual_rms_Nm": np.round(held_paper, 4).tolist(),
            "held_out_rms_over_joints_Nm": round(_rms(held_paper), 4),
        },
        "sensor_noise_processed_Nm": round(float(noise), 4),
        "load_joints": (np.flatnonzero(load) + 1).tolist(),
        "sigmas": {},
    }
    _, *case = CASES["identified"]
    misfit = None
    for sigma in sigmas:
        log.info("identified_prior: %s, sigma_tau %s", robot, sigma)
        weight = {RULE: None, MISFIT: misfit}.get(sigma, sigma)
        fit, selection = fit_observer_model(nominal, qs, dqs, ddqs, taus, torque_noise_std=weight,
                                            load_dependent=load)
        if sigma == RULE:
            misfit = selection["misfit_per_independent_sample_Nm"]
        arm = model_with_parameters(nominal, fit.inertial)
        held = held_out_residual(arm, fit.friction, *data.validation_data)
        run = run_case(robot, *case, seconds=seconds, model=(arm, fit.friction))
        check = inertia_against_nominal(arm, robot)
        home = check["mass_matrix_diagonal_identified_over_nominal"]
        out["sigmas"][sigma if isinstance(sigma, str) else f"{sigma:g}"] = {
            "torque_noise_std_Nm": round(selection["torque_noise_std_Nm"], 4),
            "times_misfit": round(selection["torque_noise_std_Nm"] / misfit, 3) if misfit else None,
            "fit_residual_rms_Nm": np.round(fit.residual_rms, 4).tolist(),
            "held_out_residual_rms_Nm": np.round(held, 4).tolist(),
            "held_out_rms_over_joints_Nm": round(_rms(held), 4),
            "diagonal_deviation_at_home": round(float(np.abs(np.array(home) - 1.0).max()), 3),
            "diagonal_deviation_held_out_poses": round(diagonal_deviation(arm, nominal, poses), 3),
            "model": check,
            "saturated_tick_fraction": run["saturated_tick_fraction"],
            "max_force_error_N": run["max_force_error_N"],
            "max_moment_error_Nm": run["max_moment_error_Nm"],
        }
    out["chosen"] = choose(out["sigmas"])
    # What ``vdc-lab identify`` shipped: the ``RULE`` row refits it from the same data.
    from app.observer_model import observer_model_path

    out["shipped_torque_noise_std_Nm"] = round(json.loads(
        observer_model_path(robot).read_text())["fit"]["torque_noise_std_Nm"], 4)
    return out


def choose(rows: dict) -> str | None:
    """The sigma_tau (key of ``rows``) with no tick at a peak torque and the least
    held-out residual (RMS over the joints); None if every value saturates."""
    free = [k for k, r in rows.items() if r["saturated_tick_fraction"] == 0.0]
    return min(free, key=lambda k: rows[k]["held_out_rms_over_joints_Nm"]) if free else None


STUDIES = {robot: (lambda robot=robot: sweep_arm(robot)) for robot in ARMS}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """The arms ``studies`` into ``out/identified_prior.json``."""
    from controller.errors import InvalidParameter

    if seed is not None:
        raise InvalidParameter("study identified_prior runs seed 0 (the shipped "
                               "identification's): it takes no --seed")
    header = {"sigmas_Nm": list(SIGMAS), "duration_s": DURATION_S, "seconds": SECONDS,
              "seed": 0, "held_out_seed": 1000, "protocol": "estimation6"}
    return run_named_studies(out, studies, tuple(STUDIES), lambda n: STUDIES[n](), FILENAME, header)


__all__ = ["MISFIT", "RULE", "SIGMAS", "STUDIES", "choose", "diagonal_deviation", "run_study", "sweep_arm"]
