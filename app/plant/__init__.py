"""The simulated flexible-joint Kinova Gen3 (MuJoCo): parameters, model build, sensors, the plant."""

from .plant import (
    CONTROL_PERIOD,
    DEFAULT_PARAMETERS_PATH,
    MODEL_ERROR_COM,
    MODEL_ERROR_MASS,
    OBSTACLE_CENTER_XY,
    OBSTACLE_HALF_SIZE,
    Gen3Plant,
    Measurement,
    PlantParameters,
    describe_plant,
    load_default_plant_parameters,
)
from controller.errors import SimulationDiverged

__all__ = [
    "CONTROL_PERIOD", "DEFAULT_PARAMETERS_PATH", "MODEL_ERROR_COM", "MODEL_ERROR_MASS",
    "OBSTACLE_CENTER_XY", "OBSTACLE_HALF_SIZE", "Gen3Plant", "Measurement", "PlantParameters",
    "SimulationDiverged", "describe_plant", "load_default_plant_parameters",
]
