"""The identification's experiment on the plant: the excitation and a held-out one,
recorded at 1 kHz (``q, dq, tau_t``) and processed (``fit.process``) for the fits."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT, load_robot
from controller.validation import finite_number

from .excitation import ZEROING_S, ExcitationTrajectory, record_excitation
from .fit import process, velocity_quantum

log = logging.getLogger(__name__)


#: The held-out validation excitation: its seed offset and its share of the
#: fitted excitation's length (at least ``VALIDATION_MIN_S`` [s]).
VALIDATION_SEED_OFFSET = 1000
VALIDATION_SHARE = 1.0 / 3.0
VALIDATION_MIN_S = 5.0


def _record(plant, trajectory, zeroing_s: float, progress: bool = False):
    q, dq, tau = record_excitation(plant, trajectory, progress=progress, zeroing_s=zeroing_s)
    if np.abs(dq).max() > 1.2:
        log.warning("excitation reached %.2f rad/s", np.abs(dq).max())
    return q, process(q, dq, tau, plant.dt)


@dataclass(frozen=True, eq=False)
class IdentificationData:
    """The recorded excitation of ``record_identification_data``, processed.

    Attributes:
        plant: the plant it was recorded on (for the gravity validation only).
        description: the arm (``controller.robot.RobotDescription``).
        params: the plant's parameters as run (noise seed, no obstacle).
        trajectory: the fitted excitation.
        held_out: the validation excitation (seed ``+ VALIDATION_SEED_OFFSET``).
        fit_data: processed ``q, dq, ddq, tau`` of ``trajectory`` (``process``).
        validation_data: the same of ``held_out``, which no fit sees.
        quantum: the encoders' velocity quantum [rad/s] (``velocity_quantum``).
        zeroing_s: the torque sensors' zeroing hold [s] (0 on ideal sensors).
    """

    plant: object
    description: object
    params: object
    trajectory: ExcitationTrajectory
    held_out: ExcitationTrajectory
    fit_data: tuple
    validation_data: tuple
    quantum: float
    zeroing_s: float


def record_identification_data(
    duration_s: float = 60.0, seed: int = 0, plant_parameters=None, progress: bool = False,
    robot: str = DEFAULT_ROBOT,
) -> IdentificationData:
    """Run the excitation and the held-out one on the plant (arguments as
    ``run_identification``'s) and process both."""
    from app.plant import Gen3Plant, PlantParameters, load_default_plant_parameters

    duration_s = finite_number(duration_s, "duration_s [s]", 10.0)
    description = load_robot(robot)
    if plant_parameters is not None:
        params = plant_parameters
    elif description.name == DEFAULT_ROBOT:
        params = load_default_plant_parameters()
    else:
        params = PlantParameters.for_robot(description)
    if params.n_joints != description.n_joints:
        raise InvalidParameter(f"plant_parameters are of a {params.n_joints}-joint arm, not the "
                               f"{description.n_joints}-joint {description.name}: use "
                               f"PlantParameters.for_robot({description.name!r})")
    params = params.replace(simulation=params.simulation.replace(noise_seed=int(seed)),
                            obstacle=params.obstacle.replace(enabled=False))
    trajectory = ExcitationTrajectory.random(duration_s, seed, description)
    plant = Gen3Plant(params, q0=trajectory.sample(0.0)[0], robot=description)
    log.info("excitation on the %s: %.0f s on the plant (model_error=%s, torque noise %.3g N m)",
             description.name, duration_s, params.model_error.enabled, params.torque_sensors.noise)
    # Ideal sensors have no bias to zero (and the zeroing would only move the
    # nominal model's gravity error at q_c into the data).
    zeroing_s = 0.0 if params.simulation.ideal_sensors else ZEROING_S
    q, fit_data = _record(plant, trajectory, zeroing_s, progress)
    quantum = velocity_quantum(q, plant.dt)
    log.info("encoder velocity quantum %.3g rad/s (smallest v_s tried)", quantum)
    held_out = ExcitationTrajectory.random(max(VALIDATION_MIN_S, VALIDATION_SHARE * duration_s),
                                           seed + VALIDATION_SEED_OFFSET, description)
    _, validation_data = _record(plant, held_out, zeroing_s)
    return IdentificationData(plant, description, params, trajectory, held_out, fit_data,
                              validation_data, quantum, zeroing_s)



__all__ = ["IdentificationData", "VALIDATION_SEED_OFFSET", "record_identification_data"]
