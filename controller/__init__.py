"""vdc-lab controller: VDC-based admittance control of a flexible-joint arm.

Pure numpy + pinocchio: no threads, no UI, no simulator.
"""

from .errors import InvalidParameter, RefusedCommand, SimulationDiverged, StaleResults, VdcError
from .model import ArmModel, build_arm_model, nominal_arm_model
from .robot import ROBOTS, RobotDescription, load_robot

__all__ = ["ROBOTS", "ArmModel", "RobotDescription", "load_robot", "InvalidParameter", "RefusedCommand", "SimulationDiverged", "StaleResults", "VdcError", "build_arm_model", "nominal_arm_model"]
