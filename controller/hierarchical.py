"""The whole controller of Fig. 2: admittance on top of the VDC of object, links and joints.

One tick (``AdmittanceVdcController.update``)::

    kinematics at q: {B_i} transforms, tool pose x, R, Jacobian J (eq. 3)
    x_ddot: finite difference of the tool twist, Butterworth low-pass 5 Hz (5.1)
    admittance (19): required tool twist [xr_dot; w_r] (world) -> E V_r (26)
    redundancy (35): dq_r = J# E V_r + null-space posture term, soft joint limits
    recursions (36), (2): V_r, V and their derivatives for links and object
    object/link control (29), (34), (37): F_r* = Y theta_hat + K (V_r - V)
    joints (38)-(41): tau_motor (saturated), then every adaptation
    virtual power flows (42) at B_1..B_7, T_2..T_7, T_O, E

Wrench convention: ``f_e`` and ``f_d`` are wrenches applied **to the robot**
at {E}, world axes (see ``controller.admittance``).  The VDC object works
with the paper's sign, ``E F = -f_e`` and ``E F_r = -f_d`` (the wrench the
object exerts on the environment, eqs. 5, 28).

Redundancy and singularities (eq. 35)
-------------------------------------
``dq_r = J# E V_r + (I - J# J) k_p (q_ref - q)`` with the damped
pseudo-inverse ``J# = J^T (J J^T + lambda^2 I)^-1``.  The damping is zero in
the normal workspace and grows as the smallest singular value ``s_min`` of
``J`` (J in {E}, metres and radians mixed as they are) drops below
``singular_threshold``: ``lambda^2 = pinv_damping^2 (1 - (s_min /
threshold)^2)`` (Nakamura / Maciejewski).  Near a singularity the required
joint velocity therefore stays bounded (``|dq_r| <= |V_r| / (2 lambda)``
along the lost direction) at the price of not following the lost task
direction.  The null-space term pulls the elbow toward ``q_ref`` (the posture
at reset unless set) without disturbing the tool.  The object's required
velocity is taken from the chain (36), not from (27), so that the object and
link 7 agree on ``T_O V_r`` even where the damping makes ``J dq_r`` differ
from ``E V_r``.

Task-space acceleration
-----------------------
``x_ddot`` is the finite difference of the measured tool twist, low-passed
as in section 5.1 at 5 Hz, with a 3rd-order Butterworth by default instead
of the paper's 4th order (``filters.task_acceleration_filter_order``; why: README,
"Where we depart from the paper").

Cost of a tick
--------------
Every step above is a compiled kernel (numba) on preallocated arrays:
``VdcChain`` (kinematics, recursions, power flows), ``_measured_twist``,
``_required_motion`` (orientation error, eq. 19 through
``admittance.required_twist``, eqs. 26, 35 and the wrenches at {E}), the
filters, ``FlexibleJointController`` and ``adaptation.project_step``.  The
Jacobian is the chain's own (eq. 3): no pinocchio call per tick
(``vdc-lab bench`` reports the cost).

Gains (``VdcGains``, ``controller.gains``)
------------------------------------------
Link-side feedback acts on the links through the springs (non-collocated),
so ``K_Bi`` and ``K_O`` default to ``feedback.velocity_bandwidth * diag(M_A)``
and the collocated motor-side gains ``feedback.k_vphi``, ``feedback.k_pphi``
do most of the work.
Each link/object inertial parameter gets ``rho_g = rate * h_g^2`` with
``h_g`` the half-width of its box: in coordinates normalised by the bounds
the gradient law is isotropic, so one ``rate`` per body type is enough.
How they were tuned: README, "Where we depart from the paper".
"""

from __future__ import annotations

import numpy as np

from .adaptation import ParameterBounds, project_step
from .admittance import AdmittanceLaw, AdmittanceParameters
from .errors import InvalidParameter, RefusedCommand
from .filters import ButterworthLowPass, LowPassParameters, sos_step
from .flexible_joint import FlexibleJointController
from .gains import THETA_FLOOR, VdcGains  # noqa: F401  (VdcGains is public here too)
from .bound_arrays import ArrayTable
from .hierarchical_kernels import (_measured_twist_bound, _required_motion_bound, _saturate,
                                   _vectors_ok)
from .joint_limits import JointLimitParameters
from .limit_anti_windup import hold_virtual_model
from .posture import PostureGains
from .model import GRAVITY_UP, ArmModel
from .rigid_body import mass_matrix
from .state_filter import StateVariableFilter
from .inputs import checked_inputs, checked_state, readonly
from .realizable import check_realizable
from .vdc import VdcChain, power_flow_names


def _update_inputs(n: int) -> tuple[tuple[str, int], ...]:
    """Names and sizes of ``update``'s vector inputs for ``n`` joints, in argument order."""
    return (("q", n), ("dq", n), ("phi", n), ("dphi", n), ("f_e", 6), ("f_d", 6),
            ("x_d", 3), ("xd_dot", 3), ("xd_ddot", 3))



class AdmittanceVdcController:
    """VDC-based admittance control of a flexible-joint arm of n joints (Fig. 2).

    Args:
        arm: the controller's nominal model (link/object theta start there).
        gains: low-level gains, initial estimates and bounds.
        admittance: initial admittance parameters.
        flexible: use the flexible-joint layer (eqs. 38-41); False gives the
            rigid-joint VDC (the motor commanded as if ``phi = q``).
        dt: control period [s].
        gravity: upward gravity in world axes [m/s^2].
        joint_limits: soft joint limits in (35) (``controller.joint_limits``);
            None takes the defaults.
    """

    def __init__(self, arm: ArmModel, gains: VdcGains, admittance: AdmittanceParameters,
                 flexible: bool = True, dt: float = 1e-3,
                 gravity: np.ndarray = GRAVITY_UP,
                 joint_limits: JointLimitParameters | None = None) -> None:
        if not isinstance(gains, VdcGains):
            raise InvalidParameter(f"gains must be VdcGains, got {type(gains).__name__}")
        if not isinstance(admittance, AdmittanceParameters):
            raise InvalidParameter(f"admittance must be AdmittanceParameters, got {type(admittance).__name__}")
        if not (np.isfinite(dt) and 0 < dt <= 0.01):
            raise InvalidParameter(f"dt must be in (0, 0.01] s, got {dt}")
        N = len(arm.links)
        if gains.n_joints != N:
            raise InvalidParameter(f"gains for {gains.n_joints} joints on a {N}-joint arm "
                                   f"({arm.robot.name}); use VdcGains.for_robot("
                                   f"{arm.robot.name!r})")
        self.n_joints = N
        self._update_inputs = _update_inputs(N)
        self._update_sizes = tuple(k for _, k in self._update_inputs)
        self.arm = arm
        self.gains = gains
        fb, ad, pr, fl = gains.feedback, gains.adaptation, gains.priors, gains.filters
        self.flexible = bool(flexible)
        self.dt = float(dt)
        self.chain = VdcChain.from_arm(arm, gravity)
        bodies = list(arm.links) + [arm.obj]
        diag_m = np.stack([np.diag(mass_matrix(b)) for b in bodies])
        self.K_B = (fb.K_B if fb.K_B is not None else fb.velocity_bandwidth * diag_m[:N]).copy()
        self.K_O = (fb.K_O if fb.K_O is not None else fb.velocity_bandwidth * diag_m[N]).copy()
        self.check_admittance(admittance)
        self.admittance = AdmittanceLaw(admittance, dt, fl.admittance_blend_time)
        # Low-pass of the wrench the admittance reads (FilterSettings.wrench_cutoff_hz).
        cutoff = fl.effective_wrench_cutoff_hz
        self._wrench_filter = (None if cutoff == 0.0 else ButterworthLowPass(
            LowPassParameters(cutoff, 1.0 / dt, order=2), 6))
        self._wrench_primed = False
        # The filter runs on its compiled state into one persistent output (no allocation).
        self._wrench_sos = None if self._wrench_filter is None else self._wrench_filter.compiled_state()
        self._f_e_filtered = np.zeros(6)
        self._wrench_feedforward = fb.effective_wrench_feedforward
        # Inertial parameters of links 1..7 and the object (row 7), eq. (33).
        nominal = np.vstack([np.stack([lk.theta() for lk in arm.links]), arm.obj.theta()])
        self.theta_nominal = nominal
        self.theta_bounds = ParameterBounds.around(nominal, pr.inertial_bound_fraction,
                                                   THETA_FLOOR)
        half = 0.5 * (self.theta_bounds.upper - self.theta_bounds.lower)
        rates = np.array([ad.rho_link] * N + [ad.rho_object])[:, None]
        self.rho_theta = rates * half * half
        self._theta = nominal.copy()
        # Joints (38)-(41).
        a_bounds = ParameterBounds(np.zeros((N, 2)), pr.theta_a_max)
        b_lower = np.zeros((N, 3))
        b_lower[:, 0] = pr.rotor_inertia_min
        b_bounds = ParameterBounds(b_lower, pr.theta_b_max)
        kf_bounds = ParameterBounds(pr.kf_nominal * (1 - pr.kf_bound_fraction),
                                    pr.kf_nominal * (1 + pr.kf_bound_fraction))
        self.joints = FlexibleJointController(
            k_vq=fb.k_vq, k_vphi=fb.k_vphi, k_pphi=fb.k_pphi,
            theta_a0=pr.theta_a0, theta_a_bounds=a_bounds, rho_a=np.broadcast_to(ad.rho_a, (N, 2)),
            theta_b0=pr.theta_b0, theta_b_bounds=b_bounds, rho_b=np.broadcast_to(ad.rho_b, (N, 3)),
            kf0=pr.kf_initial, kf_bounds=kf_bounds, rho_kf=np.full(N, ad.rho_kf), dt=dt,
            flexible=flexible, sign_velocity_scale=fl.sign_velocity_scale,
            derivative_cutoff_hz=fl.tau_derivative_cutoff_hz, q_r_limit=fb.q_r_limit,
            kf_position_weight=ad.kf_position_weight, kf_velocity_weight=ad.kf_velocity_weight,
            kf_dead_zone=ad.kf_dead_zone, kf_filter_hz=fl.kf_deflection_cutoff_hz,
            leakage_a=np.broadcast_to(ad.leakage_a, (N, 2)),
            leakage_b=np.broadcast_to(ad.leakage_b, (N, 3)),
            dead_zone_q=ad.dead_zone_q, dead_zone_phi=ad.dead_zone_phi,
            friction_regressor=ad.friction_regressor,
            coulomb_adaptation_speed=ad.coulomb_adaptation_speed,
        )
        # One differentiator for [dq_r, dq] (ddq_r for the control, ddq for
        # the "actual" wrenches of the power flows).
        self._acc_joint_filter = StateVariableFilter(
            2 * N, [fl.required_acceleration_cutoff_hz] * N + [fl.measured_acceleration_cutoff_hz] * N,
            dt)
        self._dq_pair = np.zeros(2 * N)
        self._acc_filter = ButterworthLowPass(
            LowPassParameters(cutoff_hz=fl.task_acceleration_cutoff_hz, sample_rate_hz=1.0 / dt,
                              order=fl.task_acceleration_filter_order), 6
        )
        # Both filters run inside the tick's kernels on these (persistent) arrays.
        self._acc_sos = self._acc_filter.compiled_state()
        self._acc_joint_state = self._acc_joint_filter.compiled_state()
        dpair = self._acc_joint_state[5]  # filtered d/dt [dq_r, dq]
        self._ddq_r, self._ddq = dpair[:N], dpair[N:]
        self.power_flow_names = power_flow_names(N)
        self._power = np.zeros(len(self.power_flow_names))
        # Per-tick state.
        self._q_ref = np.zeros(N)
        self._dq_r = np.zeros(N)
        self._twist = np.zeros(6)
        self._twist_prev = np.zeros(6)
        self._twist_r = np.zeros(6)
        self._acc = np.zeros(6)
        self._acc_raw = np.zeros(6)
        self._EV_r = np.zeros(6)
        self._EF_r = np.zeros(6)
        self._EF = np.zeros(6)
        self._post = np.zeros(N)
        self._work = np.zeros((5, 6, 6))
        self._thr2 = fb.singular_threshold ** 2
        self._max_damping2 = fb.pinv_damping ** 2
        # Null-space posture term (35), blended on change (controller.posture).
        self.posture = PostureGains(fb.posture_gain, fb.posture_damping, fl.admittance_blend_time, dt)
        self._torque_limit = gains.torque_limit
        # Soft joint limits in (35) (controller.joint_limits).
        self.joint_limits = JointLimitParameters() if joint_limits is None else joint_limits
        if not isinstance(self.joint_limits, JointLimitParameters):
            raise InvalidParameter(f"joint_limits must be JointLimitParameters, "
                                   f"got {type(joint_limits).__name__}")
        self._lim_stops = self.joint_limits.stops(arm.model)
        self._lim_params = self.joint_limits.kernel_parameters()
        self._blocked = np.zeros(3)  # world linear velocity the held joints refused [m/s]
        self._theta_links = self._theta[:N]  # views: adapted in place
        self._theta_obj = self._theta[N]
        self._tau = np.zeros(N)
        self._zero6 = np.zeros(6)
        self._force_error = np.zeros(3)
        self.x_d = np.zeros(3)
        self.R_d = np.eye(3)
        self._ticks = 0
        self._reset_done = False
        # The tick's kernels take these arrays bound once (controller.bound_arrays):
        # all of them are only ever written in place.
        ch = self.chain
        ch.bind_step(self._ddq, self._dq_r, self._ddq_r, self._theta_links, self._theta_obj,
                     self.K_B, self.K_O, self._EF_r, self._EF, self._EV_r, self._power)
        self._twist_arrays = ArrayTable(ch.J, ch.tool_rotation, self._twist, self._twist_prev,
                                        self._acc_raw, *self._acc_sos, self._acc)
        svf_coef, _, *svf_arrays = self._acc_joint_state
        self._motion_arrays = ArrayTable(
            ch.J, ch.tool_rotation, ch.tool_position, self._acc, self._q_ref, self._work,
            self._post, self._twist_r, self._EV_r, self._dq_r, self._EF_r, self._EF,
            self._dq_pair, svf_coef, *svf_arrays, self._lim_stops, self._lim_params,
            np.zeros((6, N)), self._blocked)

    # ------------------------------------------------------------------ setup
    def reset(self, q, dq, phi, dphi, x_d=None, keep_estimates: bool = False,
              keep_kf: bool | None = None) -> None:
        """Start at the measured state; ``x_d`` defaults to the tool position there.

        The desired orientation becomes the tool orientation at ``q``; the
        reference posture of the null-space term becomes ``q``. The adapted
        estimates restart from their initial values unless ``keep_estimates``;
        ``keep_kf`` (None: as ``keep_estimates``) decides for ``kf_hat`` alone.
        """
        q = checked_state("q", q, self.n_joints)
        dq = checked_state("dq", dq, self.n_joints)
        checked_state("phi", phi, self.n_joints)
        checked_state("dphi", dphi, self.n_joints)
        ch = self.chain
        ch.kinematics(q)
        self._wrench_primed = False
        self.R_d = ch.tool_rotation.copy()
        self.x_d = ch.tool_position.copy() if x_d is None else checked_state("x_d", x_d, 3).copy()
        self._q_ref[:] = q
        self._dq_r[:] = 0.0
        if not keep_estimates:
            self._theta[:] = self.theta_nominal
        ev = ch.J @ dq
        r = ch.tool_rotation
        self._twist[:3] = r @ ev[:3]
        self._twist[3:] = r @ ev[3:]
        self._twist_prev[:] = self._twist
        self.admittance.reset_virtual_model(ch.tool_position, self._twist[:3])
        self._acc_filter.reset(0.0)
        self._dq_pair[:self.n_joints] = 0.0
        self._dq_pair[self.n_joints:] = dq
        self._acc_joint_filter.reset(self._dq_pair)
        # Start the tau_tid differentiator at the static torque (gravity of
        # the model) so the first tick does not see a step from zero.
        zero = np.zeros(self.n_joints)
        ch.forward(zero, zero, zero, zero)
        ch.backward(self._theta[:self.n_joints], self._theta[self.n_joints], self.K_B, self.K_O,
                    self._zero6, self._zero6)
        self.joints.reset(q, ch.tau_required.copy(), keep_estimates, keep_kf)
        self._power[:] = 0.0
        self._ticks = 0
        self._reset_done = True

    def check_admittance(self, params: AdmittanceParameters) -> None:
        """Refuse an admittance this inner loop cannot realize
        (``controller.realizable.check_realizable``); changes nothing."""
        check_realizable(params, self.gains.limits)

    def set_admittance(self, params: AdmittanceParameters) -> None:
        """New M_d, D_d, K_d (and orientation settings), blended bumplessly.

        Refused with ``VdcError`` (nothing changes) outside the realizable
        envelope of ``check_admittance``.
        """
        self.check_admittance(params)
        if params.form == "virtual_model" and self.admittance.params.form != "virtual_model":
            # Start the virtual model where the tool is, moving as it moves.
            self.admittance.reset_virtual_model(self.chain.tool_position, self._twist[:3])
        self.admittance.set_parameters(params)

    def set_posture_gains(self, stiffness: float, damping: float) -> None:
        """New null-space posture stiffness k_p [1/s] and damping k_v [-]
        (eq. 35, ``controller.posture``), blended bumplessly; ``InvalidParameter``
        outside their ranges (nothing changes)."""
        self.posture.set(stiffness, damping)

    def set_posture_reference(self, q_ref: np.ndarray) -> None:
        """Reference posture of the null-space term [rad] (n,)."""
        self._q_ref[:] = checked_state("q_ref", q_ref, self.n_joints)

    # ------------------------------------------------------------------ tick
    def update(self, q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d=None,
               tau_t=None) -> np.ndarray:
        """One control tick; returns the motor torques (n,) [N m], saturated.

        Args:
            q, dq: link positions [rad] and velocities [rad/s] (n,).
            phi, dphi: motor positions [rad] and velocities [rad/s] (n,).
            f_e: external wrench applied to the robot at {E}, world axes (6,)
                [N, N m] (observer, F/T sensor or ground truth).
            x_d, xd_dot, xd_ddot: desired tool position [m], velocity [m/s]
                and acceleration [m/s^2] in world (3,).
            f_d: desired wrench applied to the robot at {E} (6,), default 0.
            tau_t: measured joint torques [N m] (n,), optional; when given,
                the stiffness adaptation compares them with kf_hat (phi - q)
                (``controller.flexible_joint``), otherwise it uses tau_tid.
        """
        if not self._reset_done:
            raise RefusedCommand("call reset() before update()")
        dt = self.dt
        if f_d is None:
            f_d = self._zero6
        arrays = (q, dq, phi, dphi, f_e, f_d, x_d, xd_dot, xd_ddot)
        nd = np.ndarray
        if not (type(q) is nd and type(dq) is nd and type(phi) is nd and type(dphi) is nd
                and type(f_e) is nd and type(f_d) is nd and type(x_d) is nd
                and type(xd_dot) is nd and type(xd_ddot) is nd
                and _vectors_ok(arrays, self._update_sizes)):
            # Not plain finite vectors: convert, and raise naming the bad one.
            q, dq, phi, dphi, f_e, f_d, x_d, xd_dot, xd_ddot = checked_inputs(
                [(name, a, n) for (name, n), a in zip(self._update_inputs, arrays)])
        self.x_d = x_d
        if self._wrench_filter is not None:
            if not self._wrench_primed:  # start in steady state at the first reading
                self._wrench_filter.reset(f_e)
                self._wrench_primed = True
            sos_step(*self._wrench_sos, f_e, self._f_e_filtered)
            f_e = self._f_e_filtered
        ch = self.chain
        # Kinematics: {B_i} transforms, tool pose and the Jacobian (3).
        ch.kinematics(q)
        # Measured tool twist in world axes and its filtered derivative (5.1).
        _measured_twist_bound(self._twist_arrays.table, dq, 1.0 / dt)
        # Admittance (19), E V_r (26), redundancy (35), wrenches at {E}.
        adm = self.admittance
        if adm.params.form == "virtual_model":
            # Track the integrated mass-spring-damper instead (controller.admittance).
            np.subtract(f_e[:3], f_d[:3], out=self._force_error)
            x_d, xd_dot, xd_ddot = adm.virtual_target(x_d, xd_dot, xd_ddot, self._force_error)
        posture = self.posture
        if posture.blending:
            posture.advance()
        _required_motion_bound(
            self._motion_arrays.table, x_d, self.R_d, xd_dot, xd_ddot, f_e, f_d, q, dq,
            adm.current, posture.stiffness, posture.damping, self._thr2, self._max_damping2,
            self._acc_joint_state[1],
        )
        blocked = self._blocked
        if adm.params.form == "virtual_model" and (blocked[0] or blocked[1] or blocked[2]):
            # No windup along what a held joint blocks (controller.limit_anti_windup).
            hold_virtual_model(adm.virtual_state, ch.tool_position, blocked)
        adm.advance()
        if self._wrench_feedforward:
            # E F_r = -(f_d + c (f_e - f_d)) instead of -f_d (eq. 28; FeedbackGains.wrench_feedforward).
            self._EF_r += self._wrench_feedforward * (self._EF - self._EF_r)
        dq_r, ddq_r, ddq = self._dq_r, self._ddq_r, self._ddq
        # Recursions (2), (36), object/link control (29), (34), (37), (5) and
        # the power flows (42), in one compiled call.
        ch.step_bound(dq)  # the arrays of step(dq, ddq, dq_r, ddq_r, ...), bound in __init__
        # Joints (38)-(41).
        tau = self.joints.torques(q, dq, phi, dphi, dq_r, ddq_r, ch.tau_required, tau_t=tau_t)
        # Adaptation of links and object (32), (33).
        theta = self._theta
        project_step(theta, ch.s, self.rho_theta, self.theta_bounds.lower,
                     self.theta_bounds.upper, dt, theta)
        out = self._tau
        _saturate(tau, self._torque_limit, out)
        self._ticks += 1
        return out.copy()

    # ------------------------------------------------------------------ state
    @property
    def power_flows(self) -> dict[str, float]:
        """Virtual power flows (42) of the last tick [W], by cutting point."""
        return dict(zip(self.power_flow_names, self._power.tolist()))

    @property
    def power_flow_array(self) -> np.ndarray:
        """The same as an array, ordered as ``power_flow_names``."""
        return readonly(self._power)

    @property
    def kf_hat(self) -> np.ndarray:
        """Adapted joint stiffness (n,) [N m/rad]."""
        return readonly(self.joints.kf_hat)

    @property
    def theta_a_hat(self) -> np.ndarray:
        """Adapted link-side friction ``[f_vq, f_cq]`` (n, 2)."""
        return readonly(self.joints.theta_a_hat)

    @property
    def theta_b_hat(self) -> np.ndarray:
        """Adapted motor-side ``[I_m, f_vphi, f_cphi]`` (n, 3)."""
        return readonly(self.joints.theta_b_hat)

    @property
    def theta_links_hat(self) -> np.ndarray:
        """Adapted inertial parameters of links 1..n (n, 13) (eq. 29 order)."""
        return readonly(self._theta[:self.n_joints])

    @property
    def theta_object_hat(self) -> np.ndarray:
        """Adapted inertial parameters of the object (13,)."""
        return readonly(self._theta[self.n_joints])

    @property
    def required_tool_velocity(self) -> np.ndarray:
        """Required tool twist ``[xr_dot; w_r]`` of eq. (19), world axes (6,)."""
        return readonly(self._twist_r)

    @property
    def tool_position(self) -> np.ndarray:
        """Tool position x in world [m] (3,), from the controller's kinematics."""
        return readonly(self.chain.tool_position)

    @property
    def tool_rotation(self) -> np.ndarray:
        """World rotation of {E} (3, 3)."""
        return readonly(self.chain.tool_rotation)

    @property
    def tool_acceleration(self) -> np.ndarray:
        """Filtered measured ``[x_ddot; al]`` (6,) used by (19)."""
        return readonly(self._acc)

    @property
    def required_joint_velocity(self) -> np.ndarray:
        """``dq_r`` of the last tick (n,) [rad/s]."""
        return readonly(self._dq_r)

    @property
    def tau_tid(self) -> np.ndarray:
        """Desired joint (spring) torque of eq. (38) (n,) [N m]."""
        return readonly(self.joints.tau_tid)

    def parameters_within_bounds(self) -> bool:
        """True if every adapted parameter is inside its bounds."""
        return self.theta_bounds.contains(self._theta) and self.joints.within_bounds()
