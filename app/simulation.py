"""One closed loop of plant, observer and controller, advanced tick by tick.

This is the data flow of one 1 ms tick, shared by the dashboard's real-time
thread (``app.loop``), the experiments and the benchmark::

    plant.step(tau_motor, human_wrench)       -> sensors          (app.plant)
    observer.update(q, dq, tau_t)             -> F_e_hat at {E}   (eqs. 11-17)
    f_e from the chosen source (observer, F/T sensor or ground truth)
    x_d(t) from the scenario
    controller.update(...)                    -> tau_motor        (eqs. 18-41)

The torque computed in tick k is applied by the plant in tick k+1, as on a
real robot whose controller reads the sensors and then writes the motors.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.envelope import AdmittanceEnvelope, load_envelope
from controller.errors import InvalidParameter
from controller.hierarchical import AdmittanceVdcController, VdcGains
from controller.model import GEN3_HOME, N_JOINTS, ArmModel, nominal_arm_model
from controller.observer import JointFriction, MomentumObserver, ObserverParameters
from controller.validation import choice, finite_vector, positive_number

from app.observer_model import load_observer_model
from app.paths import asset_path
from app.plant import (
    CONTROL_PERIOD,
    Gen3Plant,
    Measurement,
    PlantParameters,
    load_default_plant_parameters,
)
from app.trajectory import SineTrajectory

FORCE_SOURCES = ("observer", "sensor", "truth")
SCENARIOS = ("free_drag", "trajectory")
#: Deprecated alias of ``app.plant.CONTROL_PERIOD`` [s], kept while other
#: modules still import it; use CONTROL_PERIOD.
TICK = CONTROL_PERIOD


@functools.lru_cache(maxsize=1)
def measured_envelope() -> AdmittanceEnvelope | None:
    """``assets/envelope.json`` (made by ``vdc-lab sweep envelope``), None if absent."""
    path = asset_path("envelope.json")
    return load_envelope(path) if path.exists() else None


def table1_admittance() -> AdmittanceParameters:
    """Table 1 of the paper: free drag with K_d = 0 (section 5.2)."""
    return AdmittanceParameters(
        M_d=np.array([25.0, 25.0, 12.5]),
        D_d=np.array([250.0, 250.0, 125.0]),
        K_d=np.zeros(3),
        M_rot=np.full(3, 0.15),
        D_rot=np.full(3, 1.5),
        K_rot=np.zeros(3),
    )


def section53_admittance() -> AdmittanceParameters:
    """Section 5.3: Lambda_a = diag(15, 15, 6), Lambda_b = 0.2, Lambda_c = diag(1e-3, 1e-3, 5e-3)."""
    d = 1.0 / np.array([0.001, 0.001, 0.005])
    return AdmittanceParameters(
        M_d=0.2 * d,
        D_d=d,
        K_d=np.array([15.0, 15.0, 6.0]) * d,
        M_rot=np.full(3, 0.15),
        D_rot=np.full(3, 1.5),
        K_rot=np.zeros(3),
    )


@dataclass(frozen=True)
class SimulationConfig:
    """What one closed loop is made of.

    Attributes:
        plant: plant parameters (model error and noise included).
        admittance: initial admittance parameters.
        gains: low-level VDC gains (None: the controller's defaults with the
            measured envelope, ``measured_envelope``).
        flexible: use the flexible-joint layer of the VDC (eqs. 38-41).
        observer_gain: K_I of the momentum observer [1/s].
        force_source: where the admittance reads f_e: "observer", "sensor" or "truth".
        scenario: "free_drag" (hold x_d where the tool is) or "trajectory" (section 5.3 path).
        q0: initial configuration [rad].
    """

    plant: PlantParameters = field(default_factory=load_default_plant_parameters)
    admittance: AdmittanceParameters = field(default_factory=table1_admittance)
    gains: VdcGains | None = None
    flexible: bool = True
    observer_gain: float = 100.0
    force_source: str = "observer"
    scenario: str = "free_drag"
    q0: tuple[float, ...] = tuple(GEN3_HOME)

    def __post_init__(self) -> None:
        if not isinstance(self.plant, PlantParameters):
            raise InvalidParameter(
                f"plant must be PlantParameters, got {type(self.plant).__name__}")
        choice(self.force_source, "force_source", FORCE_SOURCES)
        choice(self.scenario, "scenario", SCENARIOS)
        object.__setattr__(self, "observer_gain",
                           positive_number(self.observer_gain, "observer_gain [1/s]"))
        q0 = finite_vector(self.q0, "q0 [rad] (one angle per joint)", N_JOINTS)
        object.__setattr__(self, "q0", tuple(float(v) for v in q0))


class Simulation:
    """Plant + observer + controller; ``step`` advances one 1 ms tick."""

    def __init__(
        self,
        config: SimulationConfig | None = None,
        observer_model: tuple[ArmModel, JointFriction] | None = None,
    ) -> None:
        self.config = config = config or SimulationConfig()
        self.arm = nominal_arm_model()
        self.plant = Gen3Plant(config.plant, q0=np.asarray(config.q0))
        obs_arm, friction = observer_model or load_observer_model()
        self.observer = MomentumObserver(
            obs_arm, ObserverParameters(gain=config.observer_gain, dt=CONTROL_PERIOD), friction
        )
        gains = config.gains if config.gains is not None else VdcGains(envelope=measured_envelope())
        self.controller = AdmittanceVdcController(
            self.arm, gains, config.admittance, flexible=config.flexible
        )
        self.admittance = config.admittance
        self.force_source = config.force_source
        self.scenario = config.scenario
        self._zero3 = np.zeros(3)
        self.reset()

    def reset(self) -> Measurement:
        """Back to rest at q0; the desired point is the tool position there."""
        meas = self.plant.reset(np.asarray(self.config.q0))
        self.meas = meas
        self.observer.reset(meas.q, meas.dq)
        self.x_home = meas.tool_position.copy()
        self.trajectory = SineTrajectory(x0=tuple(self.x_home))
        self.scenario_t0 = meas.t
        self.x_d = self.x_home.copy()
        self.v_d = self.a_d = self._zero3
        self.controller.reset(meas.q, meas.dq, meas.phi, meas.dphi, x_d=self.x_d)
        self.tau = self.plant.gravity_torque()
        self.f_est = np.zeros(6)
        self.f_e = np.zeros(6)
        self.human = np.zeros(6)
        return meas

    def set_scenario(self, scenario: str) -> None:
        """Switch to ``scenario`` (one of ``SCENARIOS``) from now on."""
        choice(scenario, "scenario", SCENARIOS)
        self.scenario = scenario
        self.scenario_t0 = self.meas.t
        if scenario == "free_drag":
            self.x_d = self.meas.tool_position.copy()

    def set_force_source(self, source: str) -> None:
        """Feed the admittance from ``source`` (one of ``FORCE_SOURCES``)."""
        choice(source, "force source", FORCE_SOURCES)
        self.force_source = source

    def set_admittance(self, params: AdmittanceParameters) -> None:
        self.controller.set_admittance(params)
        self.admittance = params

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.scenario == "trajectory":
            return self.trajectory.sample(t - self.scenario_t0)
        return self.x_d, self._zero3, self._zero3

    def step(self, human_wrench: np.ndarray | None = None) -> Measurement:
        """One tick: apply the last torque, sense, estimate, control."""
        human = self.human = np.zeros(6) if human_wrench is None else human_wrench
        meas = self.meas = self.plant.step(self.tau, human)
        self.control(meas)
        return meas

    def control(self, meas: Measurement) -> np.ndarray:
        """Estimate and control from one tick's measurement; returns the next torque.

        ``step`` calls it right after the plant; the dashboard's loop calls it
        after its fault monitor has looked at ``meas``.
        """
        self.observer.update(meas.q, meas.dq, meas.tau_t)
        self.f_est = self.observer.wrench(meas.q)
        source = self.force_source
        if source == "observer":
            self.f_e = self.f_est
        elif source == "sensor":
            self.f_e = meas.ft_wrench
        else:
            self.f_e = meas.f_ext_true
        x_d, v_d, a_d = self.desired(meas.t)
        self.x_d, self.v_d, self.a_d = x_d, v_d, a_d
        self.tau = self.controller.update(
            meas.q, meas.dq, meas.phi, meas.dphi, self.f_e, x_d, v_d, a_d, tau_t=meas.tau_t
        )
        return self.tau
