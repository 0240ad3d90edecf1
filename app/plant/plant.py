"""``Gen3Plant``: a simulated flexible-joint arm (the Kinova Gen3 by default), one 1 ms tick at a time.

Contract: ``step(tau_motor, human_wrench)`` holds the saturated motor torques
and the human wrench at {E} over one control tick (``simulation.physics_substeps``
MuJoCo steps in one ``mj_step`` call), then samples every sensor into a
``Measurement``. Bad input raises ``InvalidParameter`` and leaves the state
untouched; a non-finite state raises ``SimulationDiverged``. Sensor noise is
seeded (``simulation.noise_seed``) and depends only on the tick index, so ``reset``
reproduces a run exactly. Ground-truth queries (``gravity_torque``,
``rigid_mass_matrix``) use a scratch ``MjData`` and never touch the state.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import mujoco
import numpy as np

from controller.bound_arrays import ArrayTable
from controller.errors import InvalidParameter, SimulationDiverged
from controller.model import build_arm_model, nominal_arm_model
from controller.robot import DEFAULT_ROBOT, RobotDescription, load_robot
from controller.robot_urdf import rigid_urdf
from controller.validation import finite_vector

from .build import (
    OBSTACLE_HALF_SIZE,
    build_plant_model,
    sample_model_error,
    sample_stiffness_error,
    stiffest_mode,
)
from .contact import ObstacleSettings
from .friction import (StribeckLoadFriction, dof_friction_sticking, dof_friction_torque,
                       sample_friction)
from .kernels import all_finite, apply_inputs, read_sensors_bound
from .parameters import CONTROL_PERIOD, PlantParameters, load_default_plant_parameters
from .sensor_models import RealisticSensors
from .sensors import BUFFER_SIZE, MAX_JOINTS, SLICES, Measurement, vector_fields
from .snapshots import MeasurementPool

#: Limit on ``omega_max * h`` accepted at construction (explicit stiffness is
#: unstable above 2; the factor 2 covers the configuration dependence).
MAX_OMEGA_H = 1.0
#: Noise rows drawn at once (one row = n torque + 6 F/T values per tick).
NOISE_BLOCK = 1000


def _is_vector(value, size: int) -> bool:
    """Already a float64 vector of ``size`` (the fast path of the tick)."""
    return type(value) is np.ndarray and value.shape == (size,) and value.dtype.char == "d"


def _input_vector(value, size: int, name: str) -> np.ndarray:
    return finite_vector(value, name, size)


class Gen3Plant:
    """A flexible-joint arm in MuJoCo (the Gen3 by default), stepped one 1 ms control tick at a time.

    Args:
        params: plant parameters; ``load_default_plant_parameters()`` if None
            (for another robot, ``PlantParameters.for_robot(robot)``).
        q0: initial link configuration [rad] (n,), also the default of
            ``reset``; None: the robot's home.
        robot: a name of ``controller.robot.ROBOTS`` or a description (at most
            ``MAX_JOINTS`` joints).

    Attributes:
        dt: control period [s] (1e-3).
        params: the construction parameters (the obstacle may since have been
            changed with ``set_obstacle``; see ``obstacle``).
        perturbation: applied model error, URDF link name ->
            ``InertialPerturbation`` (empty when ``model_error.enabled`` is False).
        joint_stiffness: the true ``k_f`` [N m/rad] (n,): the nominal
            ``params.joints.joint_stiffness`` times the seeded stiffness error.
        sensors: the ``RealisticSensors`` (None with ``simulation.ideal_sensors``).
        true_friction: this robot's friction coefficients
            (``friction.sample_friction``: the nominal ``params.friction``
            spread by ``model_error.friction_spread``); ground truth, for
            grading only.
        friction: the ``StribeckLoadFriction`` (None if eq. 8 alone).
        model, data: the MuJoCo model and data (treat as read-only).
        omega_max: stiffest mode at ``q0`` [rad/s] (``build.stiffest_mode``).
        q_qposadr, phi_qposadr, q_dofadr, phi_dofadr: MuJoCo indices of the
            link and motor joints, ordered joint 1..n.
        tool_site_id, flange_site_id, tool_body_id: MuJoCo ids.
        robot: the robot's description; ``n_joints`` its joints.
    """

    dt = CONTROL_PERIOD

    def __init__(self, params: PlantParameters | None = None, q0=None,
                 robot: str | RobotDescription = DEFAULT_ROBOT) -> None:
        robot = self.robot = load_robot(robot)
        n = self.n_joints = robot.n_joints
        if n > MAX_JOINTS:
            raise InvalidParameter(f"robot {robot.name!r} has {n} joints; the plant takes at "
                                   f"most {MAX_JOINTS}")
        if params is None:
            params = (load_default_plant_parameters() if robot.name == DEFAULT_ROBOT
                      else PlantParameters.for_robot(robot))
        if not isinstance(params, PlantParameters):
            raise InvalidParameter(f"params must be PlantParameters, got {type(params).__name__}")
        self.params = params
        self.perturbation = MappingProxyType(
            sample_model_error(params.model_error.seed, robot) if params.model_error.enabled else {}
        )
        error = params.model_error
        scale = (sample_stiffness_error(error.seed, error.stiffness_error, n)
                 if error.enabled and error.stiffness_error > 0 else np.ones(n))
        self.joint_stiffness = np.array(params.joints.joint_stiffness) * scale
        self.joint_stiffness.flags.writeable = False
        true_friction = self.true_friction = sample_friction(params)
        m = self.model = build_plant_model(true_friction.parameters(params), self.perturbation,
                                           self.joint_stiffness, robot)
        self._tool_offset = float(robot.tool_offset)
        self._measurements = MeasurementPool(vector_fields(n))
        d = self.data = mujoco.MjData(m)
        self._scratch = mujoco.MjData(m)
        self._substeps = params.simulation.physics_substeps

        joint = m.joint
        self.q_qposadr = np.array([joint(k).qposadr[0] for k in robot.joint_names])
        self.q_dofadr = np.array([joint(k).dofadr[0] for k in robot.joint_names])
        motors = [f"motor_{i}" for i in range(1, n + 1)]
        self.phi_qposadr = np.array([joint(k).qposadr[0] for k in motors])
        self.phi_dofadr = np.array([joint(k).dofadr[0] for k in motors])
        self._actuator_ids = np.array([m.actuator(f"tau_{i}").id for i in range(1, n + 1)])
        if not np.array_equal(self._actuator_ids, np.arange(n)):
            raise RuntimeError("actuators are expected in joint order")
        self.tool_site_id = m.site("tool_point").id
        self.flange_site_id = m.site("flange").id
        self.tool_body_id = int(m.site_bodyid[self.tool_site_id])
        self._obstacle_geom = m.geom("obstacle").id
        if m.site_bodyid[self.flange_site_id] != self.tool_body_id:
            raise RuntimeError("flange and tool sites must sit on one body")

        # Preallocated per-tick storage (no allocation in step() but a Measurement
        # made when the pool has none free); the kernels address it by sensors.SLICES offsets.
        self._buf = np.zeros(BUFFER_SIZE)
        b, sl = self._buf, SLICES
        self._b_tool_pos = b[sl["tool_position"]]
        fext = b[sl["f_ext_true"]]
        self._fext_f, self._fext_n = fext[:3], fext[3:]
        # MuJoCo addresses of q, phi (qpos) and dq, dphi (qvel), joint order.
        self._adr = np.array(
            [self.q_qposadr, self.phi_qposadr, self.q_dofadr, self.phi_dofadr], dtype=np.int64
        )
        self._jac = np.zeros((6, m.nv))
        self._jacp, self._jacr = self._jac[:3], self._jac[3:]
        self._zero6 = np.zeros(6)
        self._stiffness = np.array(self.joint_stiffness)
        self._limit = np.array(params.joints.torque_limit)
        self._noise_scale = np.concatenate(
            [
                np.full(n, params.torque_sensors.noise),
                np.full(3, params.ft_sensor.force_noise),
                np.full(3, params.ft_sensor.torque_noise),
            ]
        )
        self._ctrl = d.ctrl
        self._qpos, self._qvel = d.qpos, d.qvel
        self._qfrc_applied = d.qfrc_applied
        self._site_xpos, self._site_xmat = d.site_xpos, d.site_xmat

        self._obstacle = params.obstacle
        self._in_contact = False
        self.friction = (StribeckLoadFriction(true_friction, m, self._adr)
                         if StribeckLoadFriction.needed(true_friction) else None)
        if self.friction is not None:
            self.friction.bind(self._qpos, self._qvel, self._buf)
        self.sensors = None
        if not params.simulation.ideal_sensors:
            nominal = nominal_arm_model(robot).obj
            true = (build_arm_model(rigid_urdf(robot, dict(self.perturbation), keep_geometry=False),
                                    robot=robot).obj
                    if self.perturbation else nominal)
            self.sensors = RealisticSensors(params, true, nominal, CONTROL_PERIOD, robot.tool_offset)
            self.sensors.bind(self._buf)
        self._q0 = self._check_configuration(robot.home if q0 is None else q0)
        self.reset()
        self.omega_max = stiffest_mode(m, self._scratch_at(self._q0))
        omega_h = self.omega_max * m.opt.timestep
        if omega_h > MAX_OMEGA_H:
            raise InvalidParameter(
                f"simulation.physics_substeps={self._substeps} gives h={m.opt.timestep * 1e3:.3g} ms; "
                f"the stiffest mode is {self.omega_max:.0f} rad/s, omega*h={omega_h:.2f} "
                f"> {MAX_OMEGA_H} (explicit springs diverge at 2): use at least "
                f"{math.ceil(self.omega_max * CONTROL_PERIOD / MAX_OMEGA_H)} sub-steps"
            )

    # -- state ------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated time [s] (ticks since ``reset`` times ``dt``)."""
        return self._tick * CONTROL_PERIOD

    @property
    def obstacle(self) -> ObstacleSettings:
        """The obstacle as it is now."""
        return self._obstacle

    @property
    def obstacle_enabled(self) -> bool:
        """Whether the obstacle exists now."""
        return self._obstacle.enabled

    @property
    def obstacle_height(self) -> float:
        """World z of the obstacle surface now [m]."""
        return self._obstacle.height

    @property
    def obstacle_stiffness(self) -> float:
        """Obstacle penalty stiffness now [N/m]."""
        return self._obstacle.stiffness

    def reset(self, q0=None) -> Measurement:
        """Put the arm at rest at ``q0`` [rad] with the springs pre-loaded.

        ``phi0 = q0 + G_true(q0) / k_f`` with the plant's true gravity (from
        MuJoCo, model error included), so that ``tau_motor = G_true(q0)``
        holds the arm still. Restarts time, the sensor noise sequence and the
        human wrench (zero).
        """
        q0 = self._q0 if q0 is None else self._check_configuration(q0)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self.q_qposadr] = q0
        d.qpos[self.phi_qposadr] = q0
        mujoco.mj_forward(m, d)
        gravity = d.qfrc_bias[self.q_dofadr].copy()
        d.qpos[self.phi_qposadr] = q0 + gravity / self._stiffness
        mujoco.mj_forward(m, d)
        self._tick = 0
        self._wrench_applied = False  # qfrc_applied is zero after mj_resetData
        self._rng = np.random.default_rng(self.params.simulation.noise_seed)
        self._noise_block_index = -1
        self._buf[:] = 0.0
        if self.friction is not None:
            self.friction.reset()
        if self.sensors is not None:
            self.sensors.reset()
        self._sense()
        return self._snapshot()

    def _check_configuration(self, q) -> np.ndarray:
        q = _input_vector(q, self.n_joints, "q0")
        m = self.model
        for i, name in enumerate(self.robot.joint_names):
            jid = m.joint(name).id
            if m.jnt_limited[jid]:
                low, high = m.jnt_range[jid]
                if not low <= q[i] <= high:
                    raise InvalidParameter(
                        f"q0[{i}] = {q[i]:.4g} rad is outside {name}'s range [{low:.4g}, {high:.4g}]"
                    )
        return q.copy()

    def _scratch_at(self, q: np.ndarray | None = None) -> mujoco.MjData:
        """The scratch data at the current state (or at link angles ``q``),
        at rest and unloaded: ground-truth queries never touch ``data``."""
        s = self._scratch
        s.qpos[:] = self.data.qpos
        if q is not None:
            s.qpos[self.q_qposadr] = q
        s.qvel[:] = 0.0
        s.ctrl[:] = 0.0
        s.qfrc_applied[:] = 0.0
        return s

    # -- the tick ---------------------------------------------------------

    def step(self, tau_motor, human_wrench=None) -> Measurement:
        """Advance one control tick (``dt`` = 1 ms, ``simulation.physics_substeps`` steps).

        Args:
            tau_motor: motor torques [N m] (n,), saturated at ``joints.torque_limit``
                and held over the tick (eq. 6, ``tau_i``).
            human_wrench: force [N] and moment [N m] at {E}, world axes (6,),
                held over the tick; None means zero.

        Returns:
            The measurement at the end of the tick.

        Raises:
            VdcError: wrong shape or non-finite input (the state is unchanged).
            SimulationDiverged: the physics produced a non-finite state.
        """
        tau = tau_motor if _is_vector(tau_motor, self.n_joints) else _input_vector(
            tau_motor, self.n_joints, "tau_motor"
        )
        if human_wrench is None:
            wrench = self._zero6
        elif _is_vector(human_wrench, 6):
            wrench = human_wrench
        else:
            wrench = _input_vector(human_wrench, 6, "human_wrench")
        m, d = self.model, self.data
        # The contact wrench was evaluated from the current state (end of the
        # previous tick): both are applied at {E} and held for this tick.
        if not apply_inputs(tau, wrench, self._limit, self._ctrl, self._buf):
            # Not finite: raise the message of the checked path.
            _input_vector(tau, self.n_joints, "tau_motor")
            _input_vector(wrench, 6, "human_wrench")
        if human_wrench is not None or self._in_contact or self._wrench_applied:
            self._qfrc_applied[:] = 0.0
            mujoco.mj_applyFT(
                m, d, self._fext_f, self._fext_n, self._b_tool_pos, self.tool_body_id,
                self._qfrc_applied,
            )
            self._wrench_applied = human_wrench is not None or self._in_contact
        if self.friction is not None:
            self.friction.update_bound()  # update(qpos, qvel, buf), bound at construction
        mujoco.mj_step(m, d, self._substeps)
        self._tick += 1
        if not all_finite(self._qvel):
            raise SimulationDiverged(
                f"non-finite state at t={self.time:.3f} s; call reset()"
            )
        self._sense(advance=True)
        return self._snapshot()

    def measure(self) -> Measurement:
        """The measurement of the current state (same noise sample as the
        last tick's, so it repeats ``step``'s return value)."""
        self._sense()
        return self._snapshot()

    def _sense(self, advance: bool = False) -> None:
        """Refresh kinematics, contact and sensors from ``data`` into the buffer.

        ``advance``: a new tick (the realistic sensors' filters and drift move
        on); otherwise the last tick's sample is re-read.
        """
        m, d = self.model, self.data
        # mj_step leaves xpos/site_xpos at the start of its last sub-step;
        # mj_jacSite needs mj_comPos's cdof and subtree_com.
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        site = self.tool_site_id
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, site)
        row = self._noise_row()
        obs = self._obstacle
        self._in_contact = read_sensors_bound(
            self._sensor_arrays.table, site, row, obs.enabled, obs.height, obs.stiffness,
            obs.damping, obs.friction, self._tool_offset,
        )
        if self.sensors is not None:
            self.sensors.read_bound(self._tick, advance)  # read(buf, ...), bound at construction

    def _noise_row(self) -> int:
        block, row = divmod(self._tick, NOISE_BLOCK)
        while self._noise_block_index < block:
            # Blocks are drawn in order, so the noise of tick k depends only
            # on simulation.noise_seed and k (measure() never consumes noise).
            n = self.n_joints
            raw = self._rng.standard_normal((NOISE_BLOCK, n + 6)) * self._noise_scale
            self._noise_tau = raw[:, :n].copy()
            self._noise_flange = raw[:, n:].copy()
            # Noise [e_f; e_n] (flange axes, moment about the flange) seen at
            # {E}: moment e_n - [0, 0, L] x e_f = e_n + [L e_fy, -L e_fx, 0].
            tool = raw[:, n:].reshape(NOISE_BLOCK, 2, 3).copy()
            tool[:, 1, 0] += self._tool_offset * tool[:, 0, 1]
            tool[:, 1, 1] -= self._tool_offset * tool[:, 0, 0]
            self._noise_tool = tool
            self._noise_block_index += 1
            # The kernel's arrays, bound again for each block of noise.
            self._sensor_arrays = ArrayTable(
                self._qpos, self._qvel, self._adr, self._stiffness, self._site_xpos,
                self._site_xmat, self._jac, self._noise_tau, self._noise_flange,
                self._noise_tool, self._buf)
        return row

    def _snapshot(self) -> Measurement:
        return self._measurements.snapshot(self._tick * CONTROL_PERIOD, self._buf,
                                           self._in_contact)

    # -- settings and ground truth ------------------------------------------

    def set_obstacle(
        self,
        enabled: bool | None = None,
        height: float | None = None,
        stiffness: float | None = None,
        damping: float | None = None,
        friction: float | None = None,
    ) -> ObstacleSettings:
        """Change the obstacle between ticks (None keeps a setting).

        Validated as ``ObstacleSettings`` (stiffness in (0, 2e5] N/m,
        damping in [0, 300] N s/m: the penalty force is explicit and held for
        1 ms). The contact wrench is
        re-evaluated at once, so ``measure()`` and the next tick see it.
        """
        o = self._obstacle
        self._obstacle = o.replace(**{name: value for name, value in (
            ("enabled", enabled), ("height", height), ("stiffness", stiffness),
            ("damping", damping), ("friction", friction)) if value is not None})
        g = self._obstacle_geom
        self.model.geom_pos[g, 2] = self._obstacle.height - OBSTACLE_HALF_SIZE[2]
        self.model.geom_rgba[g, 3] = 0.6 if self._obstacle.enabled else 0.0
        self._sense()
        return self._obstacle

    def zero_ft_sensor(self, offset) -> None:
        """Take ``offset`` (6,) [N, N m] (flange axes, moment about the flange)
        off the F/T sensor's raw reading from now on, as its bias command does
        (``app.tare``); ``RefusedCommand`` with ideal sensors (nothing to zero)."""
        from controller.errors import RefusedCommand

        if self.sensors is None:
            raise RefusedCommand("the ideal F/T sensor (simulation.ideal_sensors) has no bias "
                                 "or tool-load error to zero")
        self.sensors.zero_ft(_input_vector(offset, 6, "F/T offset [N, N m]"))
        self._sense()

    def gravity_torque(self) -> np.ndarray:
        """The plant's true link-side gravity torque ``G(q)`` [N m] at the
        current ``q`` (MuJoCo, model error included; rotor DOFs excluded)."""
        s = self._scratch_at()
        mujoco.mj_forward(self.model, s)
        return s.qfrc_bias[self.q_dofadr].copy()

    def link_friction_torque(self) -> np.ndarray:
        """The true link-side friction torque (n,) [N m] of the last physics
        step, against positive motion as in eq. (8): what the observer's model
        of eq. 8 stands for, static friction included. Ground truth for
        studies (``vdc-lab study robustness``); no sensor reports it."""
        return dof_friction_torque(self.model, self.data, self.q_dofadr)

    def link_friction_sticking(self) -> np.ndarray:
        """Whether each joint's link-side friction held it still in the last
        physics step (n,) bool: static friction carrying part of the torque,
        which no joint torque sensor tells apart from an external one. Ground
        truth for studies (``vdc-lab study sensing``)."""
        return dof_friction_sticking(self.data, self.q_dofadr)

    def rigid_mass_matrix(self) -> np.ndarray:
        """The n x n link block of the plant's full mass matrix [kg m^2] at the
        current ``q`` (rotor armature lives in the excluded motor block)."""
        s = self._scratch_at()
        mujoco.mj_fwdPosition(self.model, s)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, s, full)
        return full[np.ix_(self.q_dofadr, self.q_dofadr)]
