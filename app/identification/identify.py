"""Identify the observer's model on the plant: friction and inertia.

``vdc-lab identify`` runs the excitation of ``app.identification.excitation`` on the
plant (model error and sensor noise as configured, by default on), records
``q, dq, tau_t`` at 1 kHz, filters them offline (zero-phase low-pass,
Savitzky-Golay ``ddq``) and fits the inertial and friction parameters in one
regularised least squares (``app.identification.fit``, ``controller.identification``),
for each friction model class (eq. 8 and the load-dependent Coulomb level of
``JointFriction``). The friction *structure* (per-joint sign smoothing ``v_s``
and its shape, tanh or saturated-linear) is chosen by the fit residual over a
grid. A second excitation (another seed) that no fit sees validates each model.
The result is written with ``app.observer_model.save_observer_model`` (format
described there). The plant is the robot the data come from; its true
parameters are used only to *report* how close the identified gravity is.
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from app.observer_model import FORMAT, PARAMETER_ORDER, observer_model_path, save_observer_model
from controller.identification import (
    DynamicsFit,
    model_with_parameters,
    nominal_parameters,
    physically_consistent,
)
from controller.model import ArmModel, nominal_arm_model
from controller.robot import DEFAULT_ROBOT, ROBOTS
from controller.observer import FRICTION_MODELS, JointFriction

from .excitation import RAMP_S
from .fit import (DECIMATE, PROCESS_CUTOFF_HZ, SAVGOL_WINDOW_S,
                  SMOOTHING_CANDIDATES, fit_friction_on_nominal, fit_observer_model,
                  load_joints, process)
from .residual import held_out_residual
from .recording import (VALIDATION_SEED_OFFSET, IdentificationData,
                        record_identification_data)

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """What ``run_identification`` found.

    Attributes:
        fit: the least-squares result (inertial parameters, friction, RMS).
        arm: the nominal model with the identified inertial parameters.
        document: the JSON document written by ``save_observer_model``.
    """

    fit: DynamicsFit
    arm: ArmModel
    document: dict

    @property
    def friction(self) -> JointFriction:
        return self.fit.friction



def _gravity_validation(plant, arm: ArmModel, nominal: ArmModel, seed: int, n: int = 40,
                        zeroed: bool = False) -> dict:
    """RMS gravity-torque error [N m] vs the plant's truth at random poses.

    ``zeroed``: the torque sensors were zeroed at the arm's home pose
    (``record_excitation``), so a model's gravity is only defined up to its
    value there, and what is graded is the change ``G(q) - G(home)``
    against the truth's.
    """
    rng = np.random.default_rng(seed + 1)
    d_id, d_nom = arm.model.createData(), nominal.model.createData()

    def gravities(q):
        plant.reset(q)
        return (pin.computeGeneralizedGravity(arm.model, d_id, q).copy(),
                pin.computeGeneralizedGravity(nominal.model, d_nom, q).copy(),
                plant.gravity_torque())

    home = plant.robot.home
    g_id0, g_nom0, truth0 = gravities(home) if zeroed else (0.0, 0.0, 0.0)
    err_id, err_nom = [], []
    for _ in range(n):
        g_id, g_nom, truth = gravities(home + rng.uniform(-0.6, 0.6, len(home)))
        err_id.append((g_id - g_id0) - (truth - truth0))
        err_nom.append((g_nom - g_nom0) - (truth - truth0))
    rms = lambda e: np.sqrt(np.mean(np.square(e), axis=0)).tolist()  # noqa: E731
    return {
        "poses": n,
        "relative_to": "home (the torque-sensor zeroing pose)" if zeroed else "absolute",
        "gravity_error_rms_identified_Nm": rms(err_id),
        "gravity_error_rms_nominal_Nm": rms(err_nom),
    }


def run_identification(
    duration_s: float = 60.0,
    seed: int = 0,
    plant_parameters=None,
    command: str | None = None,
    progress: bool = False,
    robot: str = DEFAULT_ROBOT,
    torque_noise_std: float | None = None,
) -> IdentificationResult:
    """Run the excitation on the plant and fit the observer's model.

    Both friction model classes (``FRICTION_MODELS``) are fitted for both
    recipes; ``friction`` and ``friction_nominal_inertia`` of the document
    hold the load-dependent one, ``*_eq8`` the eq. 8 one, and
    ``held_out_validation`` the residual of each on an excitation of seed
    ``seed + VALIDATION_SEED_OFFSET`` that no fit saw.

    Args:
        duration_s: excitation length [s] (>= 10).
        seed: seed of the excitation trajectory and of the sensor noise
            (``simulation.noise_seed``); the plant's model error keeps its own seed.
        plant_parameters: ``PlantParameters`` of ``robot``; its defaults (model
            error and noise on; ``PlantParameters.for_robot`` on another arm
            than the Gen3) if None.
        command: the command line to record as provenance.
        progress: show a progress bar (tqdm).
        robot: the arm (``controller.robot.ROBOTS``): its plant, nominal
            model, excitation and tracker gains (its description's
            ``identification`` entries). The fit never reads the plant's
            friction or inertia.
        torque_noise_std: the identified recipe's sigma_tau [N m], the data's
            weight against the nominal prior (``fit_observer_model``); None:
            from the data, the multiple of their misfit per independent sample
            that the one-standard-error rule picks by cross-validation
            (``prior_weight.cross_validated_prior_weight``).
            The nominal_inertia recipe does not use it.
    """
    data = record_identification_data(duration_s, seed, plant_parameters, progress, robot)
    description, params, trajectory = data.description, data.params, data.trajectory
    nominal = nominal_arm_model(description)
    qs, dqs, ddqs, taus = data.fit_data
    fits, paper, validation = {}, {}, {}
    for model in FRICTION_MODELS:  # eq. 8 first: its structure seeds the selection
        load = False if model == "eq8" else load_joints(nominal, qs, dqs, ddqs, taus,
                                                         paper["eq8"][0])
        # The joint fit keeps the full grid: with v_s held above the quantum the
        # inertial block absorbed the friction misfit (a negative link-3 mass on
        # the default plant); only the paper recipe's friction gets the floor.
        fits[model] = fit_observer_model(nominal, qs, dqs, ddqs, taus, load_dependent=load,
                                         torque_noise_std=torque_noise_std)
        paper[model] = fit_friction_on_nominal(nominal, qs, dqs, ddqs, taus,
                                               min_smoothing=data.quantum, load_dependent=load)
        arm = model_with_parameters(nominal, fits[model][0].inertial)
        validation[model] = {
            "identified": held_out_residual(arm, fits[model][0].friction, *data.validation_data),
            "nominal_inertia": held_out_residual(nominal, paper[model][0],
                                                 *data.validation_data),
        }
    best, selection = fits["load"]
    arm = model_with_parameters(nominal, best.inertial)
    document = _document(best, nominal, params, trajectory, duration_s, seed, command,
                         description)
    document["friction_eq8"] = fits["eq8"][0].friction.to_dict()
    document["friction_nominal_inertia"] = paper["load"][0].to_dict()
    document["friction_nominal_inertia_eq8"] = paper["eq8"][0].to_dict()
    document["inertial_parameters_eq8"] = fits["eq8"][0].inertial.tolist()
    document["fit"]["torque_noise_std_Nm"] = selection["torque_noise_std_Nm"]
    document["fit"]["torque_noise_std_eq8_Nm"] = fits["eq8"][1]["torque_noise_std_Nm"]
    document["fit"]["friction_structure_selection"] = selection
    document["fit"]["friction_nominal_inertia_selection"] = paper["load"][1]
    document["fit"]["residual_rms_identified_eq8"] = fits["eq8"][0].residual_rms.tolist()
    document["fit"]["load_joints"] = (np.flatnonzero(load) + 1).tolist()
    document["held_out_validation"] = {
        "excitation_seed": seed + VALIDATION_SEED_OFFSET, "duration_s": data.held_out.duration,
        "residual_rms_Nm": validation}
    document["validation"] = _gravity_validation(data.plant, arm, nominal, seed,
                                                 zeroed=data.zeroing_s > 0)
    document["provenance"]["torque_zeroing_s"] = data.zeroing_s
    document["provenance"]["processing"]["velocity_quantum_rad_s"] = data.quantum
    return IdentificationResult(fit=best, arm=arm, document=document)


def _document(fit: DynamicsFit, nominal: ArmModel, params, trajectory, duration_s, seed, command,
              robot):
    plant_settings = params.to_dict()
    # The observer must not know the plant's friction or inertia: record only
    # the settings that define the experiment, not the true values.
    provenance_plant = {
        "model_error": {k: plant_settings["model_error"][k] for k in ("enabled", "seed")},
        "simulation": plant_settings["simulation"],
        "torque_sensors": {"noise": plant_settings["torque_sensors"]["noise"]},
    }
    gen3 = robot.name == DEFAULT_ROBOT
    return {
        "format": FORMAT,
        "robot": robot.name,
        "about": (
            "Fixed model of the generalized-momentum observer (eqs. 8, 14-17): link-side "
            "friction (load-dependent Coulomb level; *_eq8: eq. 8) and inertial parameters "
            "identified by least squares on plant data "
            "(section 5.1, footnote 2). See app/observer_model.py for the fields."
        ),
        "units": {
            "friction.viscous": "N m s/rad",
            "friction.coulomb": "N m",
            "friction.load": "-, the Coulomb level is coulomb + load |tau_t|",
            "friction.smoothing_velocity": "rad/s, per joint (sign(dq) ~ tanh(dq / v_s) or "
            "clip(dq / v_s, -1, 1), per friction.sign_shape)",
            "inertial_parameters": "per joint body, pinocchio order "
            + ", ".join(PARAMETER_ORDER)
            + " in the joint frame, inertia about the joint origin [kg, kg m, kg m^2]",
            "residual_rms": "N m",
        },
        "friction": fit.friction.to_dict(),
        "inertial_parameters": fit.inertial.tolist(),
        "nominal_inertial_parameters": nominal_parameters(nominal).tolist(),
        "fit": {
            "residual_rms_identified": fit.residual_rms.tolist(),
            "residual_rms_nominal_no_friction": fit.nominal_residual_rms.tolist(),
            "regressor_rank": fit.rank,
            "physically_consistent": physically_consistent(fit.inertial).tolist(),
        },
        "provenance": {
            "command": command or (f"vdc-lab identify --seed {seed}"
                                   + ("" if gen3 else f" --robot {robot.name}")),
            "function": ("app.identification.run_identification("
                         f"duration_s={duration_s}, seed={seed}"
                         + (")" if gen3 else f", robot={robot.name!r})")),
            "seed": seed,
            "duration_s": duration_s,
            "plant": provenance_plant,
            "controller": {
                "pd_stiffness_Nm_rad": robot.identification["pd_stiffness"].tolist(),
                "pd_damping_Nms_rad": robot.identification["pd_damping"].tolist(),
            },
            "processing": {
                "lowpass_hz": PROCESS_CUTOFF_HZ,
                "savgol_window_s": SAVGOL_WINDOW_S,
                "decimate": DECIMATE,
                "trim_s": RAMP_S,
                "smoothing_candidates_rad_s": [SMOOTHING_CANDIDATES[0], SMOOTHING_CANDIDATES[-1],
                                               len(SMOOTHING_CANDIDATES)],
            },
            "excitation": trajectory.to_dict(),
        },
    }


def main(argv: list[str] | None = None) -> int:
    """``vdc-lab identify [--out FILE] [--seed N] [--duration S] [--robot NAME]``."""
    parser = argparse.ArgumentParser(prog="vdc-lab identify", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None,
                        help="JSON file (default assets/observer_model.json)")
    parser.add_argument("--seed", type=int, default=0, help="excitation and noise seed (default 0)")
    parser.add_argument("--duration", type=float, default=60.0,
                        help="excitation length [s] (default 60)")
    parser.add_argument("--robot", choices=ROBOTS, default=DEFAULT_ROBOT,
                        help=f"the arm (default {DEFAULT_ROBOT}; the file: "
                        "app.observer_model.observer_model_path)")
    args = parser.parse_args(argv)
    parts = ["vdc-lab identify", f"--seed {args.seed}"]
    if args.robot != DEFAULT_ROBOT:
        parts.append(f"--robot {args.robot}")
    if args.duration != 60.0:
        parts.append(f"--duration {args.duration:g}")
    if args.out is not None:
        parts.append(f"--out {args.out}")
    result = run_identification(args.duration, args.seed, command=" ".join(parts), progress=True,
                                robot=args.robot)
    path = save_observer_model(result, args.out if args.out is not None
                               else observer_model_path(args.robot))
    fr = result.friction
    print(f"wrote {path}")
    print("viscous [N m s/rad]:", np.round(fr.viscous, 3).tolist())
    print("coulomb [N m]:      ", np.round(fr.coulomb, 3).tolist())
    print("load [-]:           ", np.round(fr.load, 4).tolist())
    print(f"sign: {fr.sign_shape}, v_s [rad/s]:", np.round(fr.smoothing_velocity, 6).tolist())
    print("residual RMS [N m]: ", np.round(result.fit.residual_rms, 3).tolist())
    held = result.document["held_out_validation"]["residual_rms_Nm"]
    for model in FRICTION_MODELS:
        print(f"held-out residual RMS [N m] {model}:",
              np.round(held[model]["nominal_inertia"], 3).tolist())
    val = result.document["validation"]
    for which in ("identified", "nominal"):
        rms = np.round(val[f"gravity_error_rms_{which}_Nm"], 3).tolist()
        print(f"gravity error RMS [N m] {which}:", rms)
    return 0


__all__ = ["IdentificationData", "IdentificationResult", "fit_observer_model", "main", "process", "record_identification_data",
           "run_identification"]
