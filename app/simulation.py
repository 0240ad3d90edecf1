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

import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter, RefusedCommand, SimulationDiverged
from controller.gains import AdmittanceLimits, VdcGains
from controller.model import ArmModel, nominal_arm_model
from controller.robot import DEFAULT_ROBOT, ROBOTS, load_robot
from controller.observer import DEFAULT_OBSERVER_GAIN, JointFriction, MomentumObserver, ObserverParameters
from controller.validation import choice, finite_number, finite_vector, positive_number
from controller.wrench_dead_band import WrenchDeadBand, WrenchDeadBandParameters

from app.controller_switch import start_from_current_state
from app.choices import (CONTROLLER_NAMES, DEFAULT_CONTROLLER, DEFAULT_FORCE_SOURCE,
                         DEFAULT_OBSERVER_RECIPE, DEFAULT_RENDERING, FORCE_SOURCES, OBSERVER_RECIPES)
from app.controllers import build_controller
from app.envelope_assets import envelope_measured_for, measured_envelope, warn_no_envelope
from app.observer_model import load_observer_model
from app.rendering import Rendering, rendering
from app.plant import (
    CONTROL_PERIOD,
    Gen3Plant,
    Measurement,
    PlantParameters,
    load_default_plant_parameters,
)
from app.trajectory import SineTrajectory

SCENARIOS = ("free_drag", "trajectory")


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


#: Fade-in of the section 5.3 path when the scenario is switched to it [s].
SCENARIO_RAMP_S = 1.0


@dataclass(frozen=True)
class SimulationConfig:
    """What one closed loop is made of.

    Attributes:
        plant: plant parameters (model error and noise included); None: the
            robot's default (``assets/plant.json`` for the Gen3,
            ``PlantParameters.for_robot`` for another arm).
        admittance: initial admittance parameters.
        observer_dead_band: a dead band on the observer's wrench before the
            control law reads it (``controller.wrench_dead_band``), applied
            while the observer feeds the admittance; None: none (the
            experiments'). The dashboard's compensated loop sets one
            (``app.rendering.COMPENSATED_OBSERVER_DEAD_BAND``).
        gains: low-level VDC gains (None: the controller's defaults with the
            measured envelope, ``measured_envelope``, and the plant's torque
            limit).
        controller: the control law, one of ``app.choices.CONTROLLER_NAMES``:
            ``"vdc"`` (eqs. 24-41, the default), ``"vdc_rigid"`` (the same
            VDC without the flexible-joint layer, eqs. 38-41) or a baseline
            (``app.controllers.CONTROLLERS``, docs/controllers.md).
        observer_gain: K_I of the momentum observer [1/s]; None: the
            rendering's (100 for the paper's, 200 compensated).
        force_source: where the admittance reads f_e, one of
            ``app.choices.FORCE_SOURCES`` ("observer", "sensor", "truth").
        scenario: "free_drag" (hold x_d where the tool is) or "trajectory" (section 5.3 path).
        q0: initial configuration [rad]; None: the robot's home.
        observer_recipe: the observer's model, one of
            ``app.choices.OBSERVER_RECIPES``: ``"nominal_inertia"`` (nominal
            inertia + identified friction) or ``"identified"`` (identified
            inertia + friction); used when ``Simulation`` is given no
            ``observer_model``.
        observer_model_path: the observer model file (``vdc-lab identify``
            writes it), identified on ``robot``; None: the one identified on
            the robot's default plant (``app.observer_model.observer_model_path``). ``ideal_config`` pairs the ideal plant with its own.
        rendering: how the admittance is rendered, one of
            ``app.choices.RENDERING_NAMES``: ``"paper"`` (eqs. 19, 28, the
            default) or ``"compensated"`` (``app.rendering``), or a
            ``Rendering`` (a study's variant of one; its ``name`` picks the
            envelope).
        torque_tare_s: length [s] of the torque-sensor zeroing at ``reset``,
            >= 0: the arm is held at rest at q0 for this long and the mean of
            ``tau_t - G_obs(q0)`` (the observer model's gravity) becomes an
            offset taken off every later torque reading, as an integrator
            zeroes the sensors at a known pose. 0: no zeroing, no ticks.
        rendering_limits: apply the rendering's own refusals
            (``Rendering.refusal``). False only for the envelope sweep, which
            measures what such a limit would refuse.
        robot: the arm, one of ``controller.robot.ROBOTS`` (``"gen3"``, the
            default, ``"fr3"``, ``"ur5"``); each has its identified observer
            model (``vdc-lab identify --robot NAME``). Each arm refuses
            admittances by its own measured envelope (``app.envelope_assets``;
            none: the hand-set limits, logged). ``plant=None`` takes the
            robot's plant; a plant given (or kept by ``dataclasses.replace``)
            is used as it is, so change the robot with ``plant=None``.

    Precedence: a rendering's settings are defaults. A setting the
    configuration gives explicitly wins over the rendering's, one it leaves
    unset takes the rendering's value, then the controller's default. The
    settings a rendering has are ``observer_gain`` (unset: None),
    ``gains.feedback.wrench_feedforward`` and ``gains.filters.wrench_cutoff_hz``
    (unset: None, as in ``VdcGains()``). For example, ``rendering="compensated"``
    with ``gains=VdcGains(filters=FilterSettings(wrench_cutoff_hz=20.0))``
    low-passes the wrench at 20 Hz and still compensates it (feed-forward 1).
    """

    plant: PlantParameters | None = None
    admittance: AdmittanceParameters = field(default_factory=table1_admittance)
    gains: VdcGains | None = None
    controller: str = DEFAULT_CONTROLLER
    observer_gain: float | None = None
    force_source: str = DEFAULT_FORCE_SOURCE
    scenario: str = "free_drag"
    q0: tuple[float, ...] | None = None
    observer_recipe: str = DEFAULT_OBSERVER_RECIPE
    observer_model_path: str | None = None
    torque_tare_s: float = 0.2
    rendering: str | Rendering = DEFAULT_RENDERING
    rendering_limits: bool = True
    robot: str = DEFAULT_ROBOT
    observer_dead_band: WrenchDeadBandParameters | None = None

    def __post_init__(self) -> None:
        choice(self.robot, "robot", ROBOTS)
        robot = load_robot(self.robot)
        if self.plant is None:
            object.__setattr__(self, "plant", load_default_plant_parameters()
                               if self.robot == DEFAULT_ROBOT else PlantParameters.for_robot(robot))
        if not isinstance(self.plant, PlantParameters):
            raise InvalidParameter(
                f"plant must be PlantParameters, got {type(self.plant).__name__}")
        if self.plant.n_joints != robot.n_joints:
            raise InvalidParameter(f"plant parameters for {self.plant.n_joints} joints on the "
                                   f"{robot.n_joints}-joint {robot.name}: use "
                                   f"PlantParameters.for_robot({robot.name!r})")
        choice(self.force_source, "force_source", FORCE_SOURCES)
        choice(self.controller, "controller", CONTROLLER_NAMES)
        choice(self.scenario, "scenario", SCENARIOS)
        choice(self.observer_recipe, "observer_recipe", OBSERVER_RECIPES)
        object.__setattr__(self, "torque_tare_s",
                           finite_number(self.torque_tare_s, "torque_tare_s [s]", 0.0, 10.0))
        rendering(self.rendering)
        if self.observer_dead_band is not None and not isinstance(
                self.observer_dead_band, WrenchDeadBandParameters):
            raise InvalidParameter(f"observer_dead_band must be WrenchDeadBandParameters or None, "
                                   f"got {type(self.observer_dead_band).__name__}")
        if not isinstance(self.rendering_limits, bool):
            raise InvalidParameter(f"rendering_limits must be True or False, got {self.rendering_limits!r}")
        if self.observer_gain is not None:
            object.__setattr__(self, "observer_gain",
                               positive_number(self.observer_gain, "observer_gain [1/s]"))
        q0 = finite_vector(robot.home if self.q0 is None else self.q0,
                           "q0 [rad] (one angle per joint)", robot.n_joints)
        object.__setattr__(self, "q0", tuple(float(v) for v in q0))
        if self.observer_model_path is not None and not isinstance(self.observer_model_path,
                                                                   (str, os.PathLike)):
            raise InvalidParameter(f"observer_model_path must be a file path or None, "
                                   f"got {self.observer_model_path!r}")


def ideal_config(**changes) -> SimulationConfig:
    """A configuration on the ideal plant (``assets/plant_ideal.json``: exact
    encoders, eq. 8 friction) with the observer model identified on it; for
    tests and comparisons that need exact readings. ``changes`` override fields."""
    from app.observer_model import IDEAL_MODEL_PATH
    from app.plant import load_ideal_plant_parameters

    values = {"plant": load_ideal_plant_parameters(), "observer_model_path": str(IDEAL_MODEL_PATH)}
    values.update(changes)
    return SimulationConfig(**values)


def observer_parameters(plant: PlantParameters,
                        gain: float = DEFAULT_OBSERVER_GAIN) -> ObserverParameters:
    """The observer's settings for ``plant``: gain ``K_I`` [1/s], and how the
    drive forms the velocity it reads (the sensor spec an integrator knows: a
    backward difference low-passed at ``encoders.velocity_cutoff_hz`` unless the plant
    has ideal sensors, ``controller.observer`` "Velocity from a drive")."""
    drive = {} if plant.simulation.ideal_sensors else {
        "velocity_differenced": True,
        "velocity_cutoff_hz": float(plant.encoders.velocity_cutoff_hz)}
    return ObserverParameters(gain=gain, dt=CONTROL_PERIOD, **drive)


class Simulation:
    """Plant + observer + controller; ``step`` advances one 1 ms tick, ``run`` many."""

    def __init__(
        self,
        config: SimulationConfig | None = None,
        observer_model: tuple[ArmModel, JointFriction] | None = None,
    ) -> None:
        self.config = config = config or SimulationConfig()
        #: The robot's description (``controller.robot``).
        self.robot = robot = load_robot(config.robot)
        self.arm = nominal_arm_model(robot)
        self.plant = Gen3Plant(config.plant, q0=np.asarray(config.q0), robot=robot)
        obs_arm, friction = observer_model or load_observer_model(
            config.observer_model_path, recipe=config.observer_recipe, robot=robot.name)
        self._obs_data = obs_arm.model.createData()
        self._obs_model = obs_arm.model
        self.rendering = rendering(config.rendering)
        # Precedence (SimulationConfig): the configuration's settings, then the rendering's.
        gain = config.observer_gain
        self._observer_gain = gain = self.rendering.observer_gain if gain is None else gain
        self.observer = MomentumObserver(obs_arm, observer_parameters(config.plant, gain), friction)
        # By default the controller saturates where the plant's actuators do
        # (56.7 / 29.4 N m peak), not at VdcGains' 105 / 52 N m reading thresholds.
        # The arm's own measured envelope; an arm without one gets the hand-set limits.
        envelope = measured_envelope(self.rendering.name, self._envelope_source(), robot.name)
        if envelope is None and config.gains is None:
            warn_no_envelope(self.rendering.name, self._envelope_source(), robot.name)
        gains = (config.gains if config.gains is not None
                 else VdcGains.for_robot(robot).replace(
                     limits=AdmittanceLimits(envelope=envelope),
                     torque_limit=np.array(config.plant.joints.torque_limit)))
        gains = self.rendering.gains(gains, config.force_source)
        self._wrench_cutoff_hz = gains.filters.effective_wrench_cutoff_hz
        self._refuse(config.admittance, config.force_source)
        admittance = self.rendering.admittance(config.admittance, self._lead(config.force_source))
        #: The shared limits every law is built with (``app.controllers.shared_gains``).
        self.gains = gains
        self.controller = self.build_controller(config.controller, admittance)
        #: The name of the law in ``controller`` (``app.choices.CONTROLLER_NAMES``); the
        #: tick record logs it, so whatever swaps ``controller`` sets it too.
        self.controller_name = config.controller
        self.admittance = admittance
        self.force_source = config.force_source
        self.scenario = config.scenario
        self._zero3 = np.zeros(3)
        self._dead_band = (None if config.observer_dead_band is None
                           else WrenchDeadBand(config.observer_dead_band, CONTROL_PERIOD))
        self.reset()

    def reset(self) -> Measurement:
        """Back to rest at q0 (torque sensors zeroed, see ``torque_tare_s``);
        the desired point is the tool position there."""
        meas = self._tare(self.plant.reset(np.asarray(self.config.q0)))
        self.meas = meas
        #: When each sensor was last zeroed [s of simulated time], None: not since reset.
        self.tared_at = {"ft": None, "torque": meas.t if self.config.torque_tare_s > 0 else None}
        self.observer.reset(meas.q, meas.dq)
        self.x_home = meas.tool_position.copy()
        self.trajectory = SineTrajectory(x0=tuple(self.x_home))
        self.scenario_t0 = meas.t
        self.x_d = self.x_home.copy()
        self.v_d = self.a_d = self._zero3
        self.controller.reset(meas.q, meas.dq, meas.phi, meas.dphi, x_d=self.x_d)
        self.controller_started_at = meas.t  # simulated time [s] the running law started at
        self.tau = self.plant.gravity_torque()
        self.f_est = np.zeros(6)
        self.f_e = np.zeros(6)
        self.human = np.zeros(6)
        if self._dead_band is not None:
            self._dead_band.reset()
        return meas

    def _tare(self, meas: Measurement) -> Measurement:
        """Hold still for ``torque_tare_s`` and set ``torque_offset``; the last sample."""
        n = int(round(self.config.torque_tare_s / CONTROL_PERIOD))
        self.torque_offset = np.zeros(self.arm.nv)
        if n == 0:
            return meas
        hold = self.plant.gravity_torque()
        readings = np.empty((n, self.arm.nv))
        for k in range(n):
            meas = self.plant.step(hold)
            readings[k] = meas.tau_t
        gravity = pin.computeGeneralizedGravity(self._obs_model, self._obs_data, meas.q)
        self.torque_offset = readings.mean(axis=0) - gravity
        return meas

    def build_controller(self, name: str, admittance: AdmittanceParameters | None = None):
        """A new control law ``name`` (one of ``app.choices.CONTROLLER_NAMES``;
        ``app.controllers.build_controller``) on this loop's model and shared
        gains, rendering ``admittance`` (default: the current one, in this
        loop's rendering), not yet started (``reset``).
        Changes nothing here; raises ``InvalidParameter`` for a name that is
        not a law, ``RefusedCommand`` if the law cannot render the admittance."""
        admittance = self.admittance if admittance is None else admittance
        return build_controller(name, self.arm, self.gains, admittance)

    def set_controller(self, name: str, law=None) -> None:
        """Run the control law ``name`` from the next tick on, started from
        the current state (``app.controller_switch.start_from_current_state``).

        ``law`` is one ``build_controller(name)`` made for the current
        admittance (the dashboard builds it outside the 1 kHz thread); None
        builds it here. Refused (``InvalidParameter``, ``RefusedCommand``)
        before anything changes: the running law keeps running.
        """
        if law is None:
            if name == self.controller_name:
                return  # already running: its estimates stay
            law = self.build_controller(name)
        start_from_current_state(law, self.controller, self.meas, self.x_d)
        self.controller = law
        self.controller_name = name
        self.controller_started_at = self.meas.t

    def observer_gravity(self, q) -> np.ndarray:
        """The observer model's gravity torque ``G_obs(q)`` [N m] (n,)."""
        q = finite_vector(q, "q [rad]", self.arm.nv)
        return pin.computeGeneralizedGravity(self._obs_model, self._obs_data, q).copy()

    def tare(self, kind: str, seconds: float = 0.1) -> str:
        """Zero the F/T sensor (``"ft"``: bias and tool load) or the joint
        torque sensors (``"torque"``) at the current pose (``app.tare``),
        averaging ``seconds`` [s] of ticks under control at rest; returns what
        was done. ``RefusedCommand`` (nothing changes) while the arm moves or
        is pushed, when the motion starts during the window, or when the torque
        readings still change over it (``app.tare``)."""
        from app.tare import TareAverage, apply_tare, refuse_tare

        refuse_tare(self, kind)
        average = TareAverage(kind, seconds, n_joints=self.arm.nv)
        while not average.done:
            reason = average.add(self, self.step())
            if reason is not None:
                raise RefusedCommand(reason)
        return apply_tare(self, average)

    def set_scenario(self, scenario: str) -> None:
        """Switch to ``scenario`` (one of ``SCENARIOS``) from now on."""
        choice(scenario, "scenario", SCENARIOS)
        self.scenario = scenario
        self.scenario_t0 = self.meas.t
        if scenario == "free_drag":
            self.x_d = self.meas.tool_position.copy()
        else:
            # Start the section 5.3 path where the tool is, fading in over a
            # second: from x_home a dragged-away tool stepped x_d by up to
            # tens of cm, which saturated the motors at speed (README, "Robustness").
            self.trajectory = SineTrajectory(x0=tuple(self.meas.tool_position),
                                             ramp=SCENARIO_RAMP_S)

    def set_force_source(self, source: str) -> None:
        """Feed the admittance from ``source`` (one of ``FORCE_SOURCES``)."""
        self.check_force_source(source)
        changed = source != self.force_source
        self.force_source = source
        if changed and self._dead_band is not None:
            self._dead_band.reset()  # the level of the source it read before is not this one's
        if changed and self.rendering.lead_force_delay:  # the lead follows the force path
            self.set_admittance(self.admittance)

    def _lead(self, source: str) -> float:
        """How far ahead the virtual model is tracked for ``source`` [s] (``app.rendering``)."""
        return self.rendering.force_delay(source, self._observer_gain, self._wrench_cutoff_hz)

    def check_force_source(self, source: str) -> None:
        """Raise (``InvalidParameter``, ``RefusedCommand``) unless ``source`` can feed this loop."""
        choice(source, "force source", FORCE_SOURCES)
        built = self.config.force_source
        if self.rendering.pins_force_source and source != built and "sensor" in (source, built):
            raise RefusedCommand(
                f"the {self.rendering.name} rendering filters the F/T sensor's wrench apart "
                f"(app.rendering): this loop was built for {built!r}; start it with "
                f"force_source={source!r} to use {source!r}")

    def check_admittance(self, params: AdmittanceParameters) -> None:
        """Raise ``VdcError`` unless ``params`` can be rendered here: the
        rendering's own limits (``Rendering.refusal``), then the controller's
        (``AdmittanceVdcController.check_admittance``). Changes nothing."""
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
        self._refuse(params, self.force_source)
        self.controller.check_admittance(self.rendering.admittance(params))

    def _envelope_source(self) -> str:
        """The force source whose envelope applies: the one the loop is built
        for when the rendering keeps it for the loop's life (``check_force_source``),
        else the observer's (a source switched at run time keeps the envelope)."""
        return self.config.force_source if self.rendering.pins_force_source else DEFAULT_FORCE_SOURCE

    def _sensor_measured_axes(self, source: str) -> tuple[str, ...]:
        """The axes a sensor-fed envelope sweep measured for this loop (() if none)."""
        if source != "sensor" or self._envelope_source() != "sensor":
            return ()
        envelope = envelope_measured_for(self.rendering.name, "sensor", self.robot.name)
        return envelope.covers if envelope is not None else ()

    def _refuse(self, params: AdmittanceParameters, source: str) -> None:
        """``RefusedCommand`` if the rendering cannot render ``params`` fed by ``source``."""
        if not self.config.rendering_limits:
            return
        reason = self.rendering.refusal(params, source, self._sensor_measured_axes(source))
        if reason is not None:
            raise RefusedCommand(reason)

    def set_admittance(self, params: AdmittanceParameters) -> None:
        """New admittance parameters, in this simulation's rendering (``app.rendering``)."""
        self._refuse(params, self.force_source)
        params = self.rendering.admittance(params, self._lead(self.force_source))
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
        # The zeroed reading feeds the observer only: the offset also holds the
        # observer model's gravity error at q0, which the controller's stiffness
        # adaptation (tau_t against kf_hat (phi - q)) must not see.
        self.observer.update(meas.q, meas.dq, meas.tau_t - self.torque_offset)
        self.f_est = self.observer.wrench(meas.q)
        source = self.force_source
        if source == "observer":
            band = self._dead_band
            self.f_e = self.f_est if band is None else band.apply(self.f_est)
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

    def run(self, seconds: float,
            wrench: np.ndarray | Callable[[float], np.ndarray] | None = None) -> Measurement:
        """Advance ``seconds`` [s] (rounded to whole 1 ms ticks) and return the last measurement.

        ``wrench`` is the human wrench at {E}, world axes [N, N m]
        (fx, fy, fz, nx, ny, nz): None (no push), one 6-vector held throughout,
        or a function ``wrench(t)`` of the time since this call [s] returning
        one for each tick. A bad duration or held wrench raises
        ``InvalidParameter`` before any tick, a function's bad value at the tick
        it is asked for; a state that stops being finite raises ``SimulationDiverged``.
        """
        what = "wrench [N, N m] (fx, fy, fz, nx, ny, nz)"
        n = int(round(finite_number(seconds, "seconds [s]", 0.0, 3600.0) / CONTROL_PERIOD))
        if callable(wrench):
            def wrench_at(t: float) -> np.ndarray:
                return finite_vector(wrench(t), f"{what} returned at t = {t:.3f} s", 6)
        else:
            constant = None if wrench is None else finite_vector(wrench, what, 6)

            def wrench_at(t: float) -> np.ndarray | None:
                return constant
        t0 = self.meas.t
        meas = self.meas
        for _ in range(n):
            meas = self.step(wrench_at(meas.t - t0))
            if not np.all(np.isfinite(meas.q)):
                raise SimulationDiverged(f"the simulation diverged at t = {meas.t:.3f} s")
        return meas
