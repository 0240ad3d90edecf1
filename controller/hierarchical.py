"""The whole controller of Fig. 2: admittance on top of the VDC of object, links and joints.

One tick (``AdmittanceVdcController.update``)::

    kinematics at q: {B_i} transforms, tool pose x, R, Jacobian J (eq. 3)
    x_ddot: finite difference of the tool twist, Butterworth low-pass 5 Hz (5.1)
    admittance (19): required tool twist [xr_dot; w_r] (world) -> E V_r (26)
    redundancy (35): dq_r = J# E V_r + null-space posture term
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
as in section 5.1 at 5 Hz, but with a **3rd-order** Butterworth by default
instead of the paper's 4th order: the ``Lambda_b (xd_ddot - x_ddot)`` term
is a feedback of the filtered acceleration, and with the 4th-order filter's
phase lag the loop ``s + Lambda_a + Lambda_b s^2 H(s)`` closed through an
inner loop of 30-100 rad/s bandwidth has poles at about +5 1/s for
``Lambda_b = 0.2`` (section 5.3); the arm diverged in this simulation.  The
2nd order is stable at low frequency but passes too much of the 30-40 Hz
spring modes; the 3rd order is stable on both ends
(``task_acceleration_filter_order`` selects it).

Cost of a tick
--------------
Every step above is a compiled kernel (numba) on preallocated arrays:
``VdcChain`` (kinematics, recursions, power flows), ``_measured_twist``,
``_required_motion`` (orientation error, eq. 19 through
``admittance.required_twist``, eqs. 26, 35 and the wrenches at {E}), the
filters, ``FlexibleJointController`` and ``adaptation.project_step``.  The
Jacobian is the chain's own (eq. 3): no pinocchio call per tick
(``vdc-lab bench`` reports the cost).

Gains (``VdcGains``), tuned on the flexible MuJoCo plant
--------------------------------------------------------
Link-side feedback acts on the links through the springs (non-collocated):
a link gain far above the link's inertia times ~40 1/s makes a light link
(joint 7: 0.0014 kg m^2 behind 7.1 kN m/rad) oscillate.  Hence ``K_Bi``
and ``K_O`` default to ``velocity_bandwidth * diag(M_A)`` (30 1/s) and
``k_vq`` is small on the wrist, while the collocated motor-side gains
``k_vphi``, ``k_pphi`` do most of the work.  Each link/object inertial
parameter gets ``rho_g = rate * h_g^2`` with ``h_g`` the half-width of its
box: in coordinates normalised by the bounds the gradient law is isotropic,
so one ``rate`` per body type is enough.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
from numba import literal_unroll, njit

from .adaptation import ParameterBounds, project_step
from .admittance import AdmittanceLaw, AdmittanceParameters, required_twist
from .envelope import AdmittanceEnvelope
from .errors import InvalidParameter, RefusedCommand, VdcError
from .filters import ButterworthLowPass, LowPassParameters, sos_step
from .flexible_joint import FRICTION_REGRESSORS, FlexibleJointController
from .model import GEN3_JOINT_STIFFNESS, GEN3_TORQUE_LIMIT, GRAVITY_UP, ArmModel
from .rigid_body import mass_matrix
from .small_linalg import cholesky_factor, cholesky_solve, gram
from .vdc import StateVariableFilter, VdcChain, power_flow_names, state_filter_step

N = 7

#: Absolute half-width floor of the inertial bounds per theta entry
#: [kg, kg m x3, kg m^2 x9]: lets entries whose nominal value is ~0 adapt.
THETA_FLOOR = np.array([0.05, 5e-3, 5e-3, 5e-3] + [5e-4] * 9)


def _default(values) -> np.ndarray:
    return field(default_factory=lambda: np.array(values, dtype=float))


_LARGE_SMALL = lambda large, small: [large] * 4 + [small] * 3  # noqa: E731

#: (field, shape, minimum, strict) of every array-valued gain.
_ARRAY_SPECS = {
    "k_vq": ((N,), 0.0, False),
    "k_vphi": ((N,), 0.0, False),
    "k_pphi": ((N,), 0.0, False),
    "rho_a": ((2,), 0.0, False),
    "rho_b": ((3,), 0.0, False),
    "leakage_a": ((2,), 0.0, False),
    "leakage_b": ((3,), 0.0, False),
    "dead_zone_q": ((N,), 0.0, False),
    "dead_zone_phi": ((N,), 0.0, False),
    "theta_a0": ((N, 2), 0.0, False),
    "theta_a_max": ((N, 2), 0.0, False),
    "theta_b0": ((N, 3), 0.0, False),
    "theta_b_max": ((N, 3), 0.0, False),
    "kf_nominal": ((N,), 0.0, True),
    "kf_initial": ((N,), 0.0, True),
    "torque_limit": ((N,), 0.0, True),
}
_SCALAR_SPECS = {
    "velocity_bandwidth": (0.0, False),
    "rho_link": (0.0, False),
    "rho_object": (0.0, False),
    "rho_kf": (0.0, False),
    "kf_position_weight": (0.0, False),
    "contact_pause_force": (0.0, False),
    "contact_pause_hold": (0.0, False),
    "inertial_bound_fraction": (0.0, False),
    "kf_bound_fraction": (0.0, False),
    "rotor_inertia_min": (0.0, True),
    "posture_gain": (0.0, False),
    "q_r_limit": (0.0, True),
    "pinv_damping": (0.0, False),
    "singular_threshold": (0.0, True),
    "sign_velocity_scale": (0.0, True),
    "tau_derivative_cutoff_hz": (0.0, True),
    "required_acceleration_cutoff_hz": (0.0, True),
    "measured_acceleration_cutoff_hz": (0.0, True),
    "task_acceleration_cutoff_hz": (0.0, True),
    "task_acceleration_filter_order": (0.0, True),
    "admittance_blend_time": (0.0, False),
    "max_lambda_a": (0.0, True),
    "max_lambda_b": (0.0, True),
    "min_damping": (0.0, True),
    "min_rotational_damping": (0.0, True),
}


@dataclass(frozen=True, eq=False)
class VdcGains:
    """Gains, initial estimates and bounds of the low-level VDC (tuned on the plant).

    Arrays may be given as scalars (broadcast) or in the shape shown.

    Attributes:
        K_O: object velocity feedback ``K_O`` (6,) [N s/m x3, N m s/rad x3]
            (eq. 29); None: ``velocity_bandwidth`` times the diagonal of the
            object's nominal mass matrix ``M_O`` (eq. 4).
        K_B: link velocity feedback ``K_Bi`` (7, 6), same units; None:
            ``velocity_bandwidth`` times the diagonals of the ``M_Bi``.
        velocity_bandwidth: ``beta`` [1/s] of the default ``K = beta diag(M)``.
            Gains proportional to inertia give every joint the same
            link-side velocity bandwidth: a link-side gain much larger than
            the link's inertia times ~40 1/s destabilises a light link behind
            its spring (the non-collocated feedback of a flexible joint).
        k_vq: link-side joint velocity gain (7,) [N m s/rad] (eq. 38).
        k_vphi: motor-side joint velocity gain (7,) [N m s/rad] (eq. 38).
        k_pphi: motor-side position gain on ``phi_r - phi`` (7,) [N m/rad]
            (an addition to eq. 38, see ``controller.flexible_joint``).
        q_r_limit: clamp of ``|q_ir - q|`` [rad] (anti wind-up).
        rho_link, rho_object: adaptation rates of the 13 inertial parameters
            (``rho = rate * half_width^2``) [1/(J s)]-like, >= 0.
        inertial_bound_fraction: bounds ``theta_nom -/+ (f |theta_nom| +
            THETA_FLOOR)`` [-].
        rho_a: gains of ``theta_a = [f_vq, f_cq]`` (2,) (eq. 41).
        rho_b: gains of ``theta_b = [I_m, f_vphi, f_cphi]`` (3,).
        rho_kf: gain of ``kf_hat`` (eq. 41) [N m/rad per s and unit of s_kf].
        kf_position_weight: ``lambda`` [1/s] of the deflection-error term
            of ``s_kf`` (``controller.flexible_joint``; 0 = eq. 40).
        leakage_a, leakage_b: sigma-modification rates pulling theta_a (2,)
            and theta_b (3,) toward theta_a0, theta_b0 [1/s] (0 = eq. 41).
        dead_zone_q, dead_zone_phi: dead zones of the link and motor velocity
            errors in the friction adaptation (7,) [rad/s].
        contact_pause_force: the friction adaptation (theta_a, theta_b)
            pauses while ``|f_e - f_d|`` (force part) exceeds this [N]; 0
            never pauses.
        contact_pause_hold: and for this long after it drops below [s].
        theta_a0: initial link-side friction estimates (7, 2) [N m s/rad, N m].
        theta_a_max: upper bounds of theta_a (lower bound 0) (7, 2).
        theta_b0: initial motor-side estimates (7, 3) [kg m^2, N m s/rad, N m].
        theta_b_max: upper bounds of theta_b (7, 3).
        rotor_inertia_min: lower bound of the adapted rotor inertia [kg m^2].
        kf_nominal: nominal joint stiffness (7,) [N m/rad] (bounds are
            ``kf_nominal (1 -/+ kf_bound_fraction)``).
        kf_initial: initial ``kf_hat`` (7,) [N m/rad].
        kf_bound_fraction: relative half-width of the kf bounds [-], < 1.
        posture_gain: null-space pull toward the reference posture [1/s].
        pinv_damping: maximum damping ``lambda`` of the pseudo-inverse [-].
        singular_threshold: ``s_min`` below which damping starts [-].
        sign_velocity_scale: velocity scale of the smooth sign [rad/s].
        tau_derivative_cutoff_hz: cut-off of the tau_tid differentiator [Hz].
        required_acceleration_cutoff_hz: cut-off of the ddq_r differentiator [Hz].
        measured_acceleration_cutoff_hz: cut-off of the measured ddq
            differentiator (power flows only) [Hz].
        task_acceleration_cutoff_hz: Butterworth cut-off for x_ddot [Hz] (5.1: 5 Hz).
        task_acceleration_filter_order: its order [-] (module docstring; paper: 4).
        admittance_blend_time: duration of bumpless admittance changes [s].
        max_lambda_a: largest ``K_d / D_d`` the inner loop realizes [1/s]
            (translation and rotation); measured on the flexible plant with
            these gains: 60 held a 20 N push, 80 saturated the motors.
        max_lambda_b: largest ``M_d / D_d`` [s]: the ``Lambda_b x_ddot``
            feedback runs through the 5 Hz acceleration filter; 0.2 s
            (section 5.3) is stable, 0.3 s diverged.
        min_damping: smallest translational ``D_d`` [N s/m]: 20 N s/m let a
            20 N push drive the arm to 1 m/s and diverge, 50 was fine.
        min_rotational_damping: smallest ``D_rot`` [N m s/rad].
        torque_limit: motor torque saturation (7,) [N m].
        envelope: the measured envelope (``controller.envelope``,
            ``assets/envelope.json``); on the axes it covers it replaces
            ``max_lambda_a``, ``max_lambda_b`` and ``min_damping``. None: those
            hand-set limits everywhere.
    """

    K_O: np.ndarray | None = None
    K_B: np.ndarray | None = None
    velocity_bandwidth: float = 30.0
    k_vq: np.ndarray = _default([5.0, 5.0, 5.0, 5.0, 0.5, 0.5, 0.02])
    k_vphi: np.ndarray = _default([60.0, 60.0, 60.0, 60.0, 30.0, 30.0, 20.0])
    k_pphi: np.ndarray = _default(_LARGE_SMALL(1500.0, 900.0))
    q_r_limit: float = 0.05
    rho_link: float = 0.5
    rho_object: float = 0.5
    inertial_bound_fraction: float = 0.3
    rho_a: np.ndarray = _default([200.0, 100.0])
    # Slow on purpose: with 10x these rates the motor-side estimates chased
    # the spring transients in contact and the arm chattered at ~40 Hz.
    rho_b: np.ndarray = _default([0.2, 20.0, 10.0])
    rho_kf: float = 3e8
    # sigma-modification of the link-side friction: the README ("Where we
    # depart from the paper") has the measurement that chose it.
    leakage_a: np.ndarray = _default([0.2, 0.2])
    leakage_b: np.ndarray = _default([0.0, 0.0, 0.0])
    dead_zone_q: np.ndarray = _default([0.0] * N)
    dead_zone_phi: np.ndarray = _default([0.0] * N)
    contact_pause_force: float = 0.0
    contact_pause_hold: float = 0.2
    friction_regressor: str = "required"
    kf_position_weight: float = 5.0
    theta_a0: np.ndarray = _default([[0.0, 0.0]] * N)
    theta_a_max: np.ndarray = _default([[10.0, 5.0]] * N)
    theta_b0: np.ndarray = _default([[0.25, 0.0, 0.0]] * 4 + [[0.15, 0.0, 0.0]] * 3)
    theta_b_max: np.ndarray = _default([[0.6, 15.0, 5.0]] * 4 + [[0.4, 10.0, 3.0]] * 3)
    rotor_inertia_min: float = 0.1
    kf_nominal: np.ndarray = _default(GEN3_JOINT_STIFFNESS)
    kf_initial: np.ndarray = _default(GEN3_JOINT_STIFFNESS)
    kf_bound_fraction: float = 0.5
    posture_gain: float = 2.0
    pinv_damping: float = 0.05
    singular_threshold: float = 0.05
    # Trade-off: at 0.01 rad/s the adapted Coulomb feed-forward switches like
    # a relay on joints held still in long contacts (a ~40 Hz chatter that
    # grows with f_c_hat, see the README); 0.05 removes it but leaves a 3.5 %
    # error in the static f/K_d under a push.
    sign_velocity_scale: float = 0.01
    tau_derivative_cutoff_hz: float = 25.0
    required_acceleration_cutoff_hz: float = 40.0
    measured_acceleration_cutoff_hz: float = 40.0
    task_acceleration_cutoff_hz: float = 5.0
    task_acceleration_filter_order: int = 3
    admittance_blend_time: float = 0.08
    max_lambda_a: float = 60.0
    max_lambda_b: float = 0.2
    min_damping: float = 50.0
    min_rotational_damping: float = 0.3
    torque_limit: np.ndarray = _default(GEN3_TORQUE_LIMIT)
    envelope: AdmittanceEnvelope | None = None

    def __post_init__(self) -> None:
        if self.envelope is not None and not isinstance(self.envelope, AdmittanceEnvelope):
            raise InvalidParameter(f"envelope must be an AdmittanceEnvelope or None, "
                                   f"got {type(self.envelope).__name__}")
        specs = dict(_ARRAY_SPECS)
        for name, shape in (("K_O", (6,)), ("K_B", (N, 6))):
            if getattr(self, name) is not None:
                specs[name] = (shape, 0.0, False)
        for name, (shape, low, strict) in specs.items():
            raw = getattr(self, name)
            try:
                arr = np.array(np.broadcast_to(np.asarray(raw, dtype=float), shape))
            except (TypeError, ValueError) as exc:
                raise InvalidParameter(f"{name} must be a number or an array of shape {shape}, "
                               f"got {np.shape(raw)}") from exc
            if not np.all(np.isfinite(arr)):
                raise InvalidParameter(f"{name} must be finite, got {arr}")
            if (np.any(arr <= low) if strict else np.any(arr < low)):
                raise InvalidParameter(f"{name} must be {'>' if strict else '>='} {low}, got {arr}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name, (low, strict) in _SCALAR_SPECS.items():
            raw = getattr(self, name)
            try:
                val = float(raw)
            except (TypeError, ValueError) as exc:
                raise InvalidParameter(f"{name} must be a number, got {raw!r}") from exc
            if not np.isfinite(val) or (val <= low if strict else val < low):
                raise InvalidParameter(f"{name} must be finite and {'>' if strict else '>='} {low}, "
                               f"got {raw}")
            object.__setattr__(self, name, val)
        if self.friction_regressor not in FRICTION_REGRESSORS:
            raise InvalidParameter(f"friction_regressor must be one of {FRICTION_REGRESSORS}, "
                                   f"got {self.friction_regressor!r}")
        if self.kf_bound_fraction >= 1.0:
            raise InvalidParameter(f"kf_bound_fraction must be < 1, got {self.kf_bound_fraction}")
        if np.any(self.theta_b_max[:, 0] < self.rotor_inertia_min):
            raise InvalidParameter("theta_b_max[:, 0] (rotor inertia) must be >= rotor_inertia_min")
        for name in ("tau_derivative_cutoff_hz", "required_acceleration_cutoff_hz",
                     "measured_acceleration_cutoff_hz", "task_acceleration_cutoff_hz"):
            if getattr(self, name) >= 500.0:
                raise InvalidParameter(f"{name} must be below the 500 Hz Nyquist frequency")

    def replace(self, **changes) -> "VdcGains":
        """A copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return VdcGains(**values)


def _state(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise InvalidParameter(f"{name} must have shape ({n},), got {arr.shape}")
    # One reduction instead of isfinite + all: NaN and inf propagate into the sum.
    if not math.isfinite(arr.sum()):
        raise InvalidParameter(f"{name} must be finite, got {arr}")
    return arr


def _inputs(specs) -> list[np.ndarray]:
    """Shape-check every ``(name, value, n)`` and test finiteness once for all."""
    arrays = []
    for name, value, n in specs:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (n,):
            raise InvalidParameter(f"{name} must have shape ({n},), got {arr.shape}")
        arrays.append(arr)
    if not math.isfinite(np.concatenate(arrays).sum()):
        for (name, _, n), arr in zip(specs, arrays):
            _state(name, arr, n)
    return arrays


#: Names and sizes of ``update``'s vector inputs, in argument order.
_UPDATE_INPUTS = (("q", N), ("dq", N), ("phi", N), ("dphi", N), ("f_e", 6), ("f_d", 6),
                  ("x_d", 3), ("xd_dot", 3), ("xd_ddot", 3))
_UPDATE_SIZES = tuple(n for _, n in _UPDATE_INPUTS)


@njit(cache=True)
def _vectors_ok(arrays, sizes) -> bool:
    """Every array is a vector of its size with finite entries."""
    k = 0
    for a in literal_unroll(arrays):
        if a.ndim != 1 or a.shape[0] != sizes[k]:
            return False
        for v in a:
            if not math.isfinite(v):
                return False
        k += 1
    return True


@njit(cache=True)
def _saturate(tau, limit, out) -> None:
    """``out = clip(tau, -limit, limit)`` (motor torque saturation)."""
    for i in range(tau.shape[0]):
        out[i] = min(max(tau[i], -limit[i]), limit[i])


# ---------------------------------------------------------------- kernels
@njit(cache=True)
def _measured_twist(jac, dq, rot, twist, twist_prev, inv_dt, acc_raw, sos_b, sos_a, sos_z,
                    acc) -> None:
    """World twist of {E}, ``[R v; R w]`` with ``[v; w] = J dq`` (eq. 3), its
    finite difference ``(twist - twist_prev) / dt`` and that low-passed into
    ``acc`` by the Butterworth filter ``(sos_b, sos_a, sos_z)`` (section 5.1)."""
    for h in range(2):  # linear, angular
        e0 = e1 = e2 = 0.0  # {E} axes
        for c in range(dq.shape[0]):
            e0 += jac[3 * h, c] * dq[c]
            e1 += jac[3 * h + 1, c] * dq[c]
            e2 += jac[3 * h + 2, c] * dq[c]
        for j in range(3):
            twist[3 * h + j] = rot[j, 0] * e0 + rot[j, 1] * e1 + rot[j, 2] * e2
    for i in range(6):
        acc_raw[i] = (twist[i] - twist_prev[i]) * inv_dt
        twist_prev[i] = twist[i]
    sos_step(sos_b, sos_a, sos_z, acc_raw, acc)


@njit(cache=True)
def _orientation_error(r_desired, r_actual, out) -> None:
    """Rotation vector [rad] (world axes) taking ``r_actual`` to ``r_desired``
    (``spatial.orientation_error``, compiled)."""
    e = np.empty((3, 3))  # r_desired r_actual^T
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += r_desired[i, k] * r_actual[j, k]
            e[i, j] = acc
    ax, ay, az = e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]
    cos_angle = min(max((e[0, 0] + e[1, 1] + e[2, 2] - 1.0) * 0.5, -1.0), 1.0)
    angle = math.acos(cos_angle)
    sin_angle = math.sin(angle)
    # Near identity the vee of the skew part is already the rotation vector.
    scale = 0.5 if sin_angle < 1e-9 else angle / (2.0 * sin_angle)
    out[0], out[1], out[2] = ax * scale, ay * scale, az * scale


@njit(cache=True)
def _damped_pseudo_inverse(jac, rhs, thr2, max_damping2, a, low, sol) -> float:
    """``sol = (J J^T + lambda^2 I)^-1 rhs`` with the damping of eq. (35)
    (module docstring); returns ``lambda^2``.

    ``lambda^2 = max_damping^2 (1 - s_min^2 / threshold^2)`` below the
    threshold, else 0.  ``s_min^2 >= threshold^2`` exactly when
    ``J J^T - threshold^2 I`` is positive semi-definite, so one Cholesky
    decides the normal case; the eigenvalue is computed only near a
    singularity.  ``a``, ``low`` (6, 6) scratch, ``rhs``, ``sol`` (6, k).
    """
    rows = jac.shape[0]
    gram(jac, a)
    damping2 = 0.0
    for i in range(rows):  # low = J J^T - threshold^2 I, factored in place
        for j in range(i + 1):
            low[i, j] = a[i, j] - (thr2 if i == j else 0.0)
    if not cholesky_factor(low, low):
        s_min2 = np.linalg.eigvalsh(a)[0]
        if s_min2 < thr2:
            damping2 = max_damping2 * (1.0 - max(s_min2, 0.0) / thr2)
            for i in range(rows):
                a[i, i] += damping2
    if cholesky_factor(a, low):
        for c in range(rhs.shape[1]):
            cholesky_solve(low, rhs[:, c], sol[:, c])
    else:  # singular and undamped (pinv_damping = 0): whatever LU makes of it
        sol[:, :] = np.linalg.solve(a, rhs)
    return damping2


@njit(cache=True)
def _required_motion(jac, rot, x, x_d, r_desired, xd_dot, xd_ddot, acc, f_e, f_d, q, q_ref,
                     dq, lam, posture_gain, thr2, max_damping2, work, post, twist_r, ev_r, dq_r,
                     ef_r, ef, pair, svf_coef, svf_inv_dt, svf_y, svf_dy, svf_out_y, svf_out_dy,
                     svf_out_ddy) -> None:
    """From the measured state to the required joint velocity, in place.

    The admittance (19) in world axes (``admittance.required_twist``, with
    ``w_d = 0``, ``al_d = 0``), the required twist in {E}
    ``E V_r = [R^T xr_dot; R^T w_r]`` (26), the redundancy resolution (35)
    ``dq_r = J# E V_r + (I - J# J) post`` with ``post = k_p (q_ref - q)``,
    the wrenches the object exerts on the environment in {E} axes
    ``E F = -[R^T f; R^T n]`` (28, 5), and ``pair = [dq_r, dq]`` through the
    differentiator ``svf_*`` (a ``StateVariableFilter``: ``svf_out_dy`` holds
    ``[ddq_r, ddq]``).  ``work`` (5, 6, 6) scratch, ``post`` (n,).
    """
    n = q.shape[0]
    pos_err, ori_err, w_d = work[0, 0, :3], work[0, 1, :3], work[0, 2, :3]
    acc_d, werr = work[0, 3], work[0, 4]
    for i in range(3):
        pos_err[i] = x_d[i] - x[i]
        w_d[i] = 0.0
        acc_d[i] = xd_ddot[i]
        acc_d[3 + i] = 0.0
    for i in range(6):
        werr[i] = f_e[i] - f_d[i]
    _orientation_error(r_desired, rot, ori_err)
    required_twist(lam, pos_err, ori_err, xd_dot, w_d, acc_d, acc, werr, twist_r)
    for h in range(2):  # R^T on both halves
        for j in range(3):
            v = 0.0
            fr = 0.0
            fa = 0.0
            for k in range(3):
                v += twist_r[3 * h + k] * rot[k, j]
                fr += f_d[3 * h + k] * rot[k, j]
                fa += f_e[3 * h + k] * rot[k, j]
            ev_r[3 * h + j] = v
            ef_r[3 * h + j] = -fr
            ef[3 * h + j] = -fa
    # (35): solve for both right-hand sides [E V_r, J post] at once.
    rhs, sol = work[1, :, :2], work[2, :, :2]
    for c in range(n):
        post[c] = posture_gain * (q_ref[c] - q[c])
    for r in range(6):
        acc_jp = 0.0
        for c in range(n):
            acc_jp += jac[r, c] * post[c]
        rhs[r, 0] = ev_r[r]
        rhs[r, 1] = acc_jp
    _damped_pseudo_inverse(jac, rhs, thr2, max_damping2, work[3], work[4], sol)
    for c in range(n):
        acc_q = 0.0
        for r in range(6):
            acc_q += jac[r, c] * (sol[r, 0] - sol[r, 1])
        dq_r[c] = acc_q + post[c]
        pair[c] = dq_r[c]
        pair[n + c] = dq[c]
    state_filter_step(pair, svf_coef, svf_inv_dt, svf_y, svf_dy, svf_out_y, svf_out_dy,
                      svf_out_ddy)


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


class AdmittanceVdcController:
    """VDC-based admittance control of the flexible-joint Gen3 (Fig. 2).

    Args:
        arm: the controller's nominal model (link/object theta start there).
        gains: low-level gains, initial estimates and bounds.
        admittance: initial admittance parameters.
        flexible: use the flexible-joint layer (eqs. 38-41); False gives the
            rigid-joint VDC (the motor commanded as if ``phi = q``).
        dt: control period [s].
        gravity: upward gravity in world axes [m/s^2].
    """

    def __init__(self, arm: ArmModel, gains: VdcGains, admittance: AdmittanceParameters,
                 flexible: bool = True, dt: float = 1e-3,
                 gravity: np.ndarray = GRAVITY_UP) -> None:
        if not isinstance(gains, VdcGains):
            raise InvalidParameter(f"gains must be VdcGains, got {type(gains).__name__}")
        if not isinstance(admittance, AdmittanceParameters):
            raise InvalidParameter(f"admittance must be AdmittanceParameters, got {type(admittance).__name__}")
        if not (np.isfinite(dt) and 0 < dt <= 0.01):
            raise InvalidParameter(f"dt must be in (0, 0.01] s, got {dt}")
        if len(arm.links) != N:
            raise InvalidParameter(f"expected a {N}-link arm, got {len(arm.links)}")
        self.arm = arm
        self.gains = g = gains
        self.flexible = bool(flexible)
        self.dt = float(dt)
        self.chain = VdcChain.from_arm(arm, gravity)
        bodies = list(arm.links) + [arm.obj]
        diag_m = np.stack([np.diag(mass_matrix(b)) for b in bodies])
        self.K_B = (g.K_B if g.K_B is not None else g.velocity_bandwidth * diag_m[:N]).copy()
        self.K_O = (g.K_O if g.K_O is not None else g.velocity_bandwidth * diag_m[N]).copy()
        self.check_admittance(admittance)
        self.admittance = AdmittanceLaw(admittance, dt, g.admittance_blend_time)
        # Inertial parameters of links 1..7 and the object (row 7), eq. (33).
        nominal = np.vstack([np.stack([lk.theta() for lk in arm.links]), arm.obj.theta()])
        self.theta_nominal = nominal
        self.theta_bounds = ParameterBounds.around(nominal, g.inertial_bound_fraction,
                                                   THETA_FLOOR)
        half = 0.5 * (self.theta_bounds.upper - self.theta_bounds.lower)
        rates = np.array([g.rho_link] * N + [g.rho_object])[:, None]
        self.rho_theta = rates * half * half
        self._theta = nominal.copy()
        # Joints (38)-(41).
        a_bounds = ParameterBounds(np.zeros((N, 2)), g.theta_a_max)
        b_lower = np.zeros((N, 3))
        b_lower[:, 0] = g.rotor_inertia_min
        b_bounds = ParameterBounds(b_lower, g.theta_b_max)
        kf_bounds = ParameterBounds(g.kf_nominal * (1 - g.kf_bound_fraction),
                                    g.kf_nominal * (1 + g.kf_bound_fraction))
        self.joints = FlexibleJointController(
            k_vq=g.k_vq, k_vphi=g.k_vphi, k_pphi=g.k_pphi,
            theta_a0=g.theta_a0, theta_a_bounds=a_bounds, rho_a=np.broadcast_to(g.rho_a, (N, 2)),
            theta_b0=g.theta_b0, theta_b_bounds=b_bounds, rho_b=np.broadcast_to(g.rho_b, (N, 3)),
            kf0=g.kf_initial, kf_bounds=kf_bounds, rho_kf=np.full(N, g.rho_kf), dt=dt,
            flexible=flexible, sign_velocity_scale=g.sign_velocity_scale,
            derivative_cutoff_hz=g.tau_derivative_cutoff_hz, q_r_limit=g.q_r_limit,
            kf_position_weight=g.kf_position_weight,
            leakage_a=np.broadcast_to(g.leakage_a, (N, 2)),
            leakage_b=np.broadcast_to(g.leakage_b, (N, 3)),
            dead_zone_q=g.dead_zone_q, dead_zone_phi=g.dead_zone_phi,
            friction_regressor=g.friction_regressor,
        )
        self._pause_left = 0.0
        # One differentiator for [dq_r, dq] (ddq_r for the control, ddq for
        # the "actual" wrenches of the power flows).
        self._acc_joint_filter = StateVariableFilter(
            2 * N, [g.required_acceleration_cutoff_hz] * N + [g.measured_acceleration_cutoff_hz] * N,
            dt)
        self._dq_pair = np.zeros(2 * N)
        self._acc_filter = ButterworthLowPass(
            LowPassParameters(cutoff_hz=g.task_acceleration_cutoff_hz, sample_rate_hz=1.0 / dt,
                              order=int(g.task_acceleration_filter_order)), 6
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
        self._thr2 = g.singular_threshold ** 2
        self._max_damping2 = g.pinv_damping ** 2
        self._theta_links = self._theta[:N]  # views: adapted in place
        self._theta_obj = self._theta[N]
        self._tau = np.zeros(N)
        self._zero6 = np.zeros(6)
        self._force_error = np.zeros(3)
        self.x_d = np.zeros(3)
        self.R_d = np.eye(3)
        self._ticks = 0
        self._reset_done = False

    # ------------------------------------------------------------------ setup
    def reset(self, q, dq, phi, dphi, x_d=None, keep_estimates: bool = False) -> None:
        """Start at the measured state; ``x_d`` defaults to the tool position there.

        The desired orientation becomes the tool orientation at ``q``; the
        reference posture of the null-space term becomes ``q``.
        """
        q = _state("q", q, N)
        dq = _state("dq", dq, N)
        _state("phi", phi, N)
        _state("dphi", dphi, N)
        ch = self.chain
        ch.kinematics(q)
        self.R_d = ch.tool_rotation.copy()
        self.x_d = ch.tool_position.copy() if x_d is None else _state("x_d", x_d, 3).copy()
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
        self._dq_pair[:N] = 0.0
        self._dq_pair[N:] = dq
        self._acc_joint_filter.reset(self._dq_pair)
        # Start the tau_tid differentiator at the static torque (gravity of
        # the model) so the first tick does not see a step from zero.
        zero = np.zeros(N)
        ch.forward(zero, zero, zero, zero)
        ch.backward(self._theta[:N], self._theta[N], self.K_B, self.K_O,
                    self._zero6, self._zero6)
        self.joints.reset(q, ch.tau_required.copy(), keep_estimates)
        self._power[:] = 0.0
        self._ticks = 0
        self._pause_left = 0.0
        self._reset_done = True

    def check_admittance(self, params: AdmittanceParameters) -> None:
        """Refuse an admittance this inner loop cannot realize (``VdcGains``).

        Raises ``VdcError`` naming the axis and the limit; changes nothing.
        Pure and cheap: callers in other threads may call it before posting.
        """
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
        g = self.gains
        # Axes the measured envelope covers are judged by it (after these checks).
        hand = np.array([g.envelope is None or a not in g.envelope.covers for a in "xyz"])
        checks = [
            ("D_d", params.D_d, hand & (params.D_d < g.min_damping),
             f"must be >= {g.min_damping:g} N s/m (lower damping lets a push run away)"),
            ("K_d / D_d", params.Lambda_a, hand & (params.Lambda_a > g.max_lambda_a),
             f"= Lambda_a must be <= {g.max_lambda_a:g} 1/s (stiffer saturates the motors)"),
            ("M_d / D_d", params.Lambda_b,
             hand & (params.Lambda_b > g.max_lambda_b) & (params.form != "virtual_model"),
             f"= Lambda_b must be <= {g.max_lambda_b:g} s (the filtered-acceleration "
             "feedback goes unstable beyond)"),
        ]
        if params.orientation == "compliant":
            axes = np.array(params.compliant_axes)
            checks += [
                ("D_rot", params.D_rot, axes & (params.D_rot < g.min_rotational_damping),
                 f"must be >= {g.min_rotational_damping:g} N m s/rad"),
                ("K_rot / D_rot", params.K_rot / params.D_rot,
                 axes & (params.K_rot / params.D_rot > g.max_lambda_a),
                 f"must be <= {g.max_lambda_a:g} 1/s"),
                ("M_rot / D_rot", params.M_rot / params.D_rot,
                 axes & (params.M_rot / params.D_rot > g.max_lambda_b),
                 f"must be <= {g.max_lambda_b:g} s"),
            ]
        for name, values, bad, rule in checks:
            if np.any(bad):
                axis = "xyz"[int(np.flatnonzero(bad)[0])]
                raise InvalidParameter(f"{name} on {axis} is {float(values[int(np.flatnonzero(bad)[0])]):.4g}; {rule}")
        if g.envelope is not None:
            g.envelope.check(params)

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

    def set_desired_orientation(self, rotation: np.ndarray) -> None:
        """Desired world rotation of {E} [-] (3, 3)."""
        r = np.asarray(rotation, dtype=float)
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise InvalidParameter(f"rotation must be a finite 3x3 matrix, got shape {r.shape}")
        if np.abs(r @ r.T - np.eye(3)).max() > 1e-6 or np.linalg.det(r) < 0:
            raise InvalidParameter("rotation must be a proper rotation matrix")
        self.R_d = r.copy()

    def set_posture_reference(self, q_ref: np.ndarray) -> None:
        """Reference posture of the null-space term [rad] (7,)."""
        self._q_ref[:] = _state("q_ref", q_ref, N)

    # ------------------------------------------------------------------ tick
    def update(self, q, dq, phi, dphi, f_e, x_d, xd_dot, xd_ddot, f_d=None,
               tau_t=None) -> np.ndarray:
        """One control tick; returns the motor torques (7,) [N m], saturated.

        Args:
            q, dq: link positions [rad] and velocities [rad/s] (7,).
            phi, dphi: motor positions [rad] and velocities [rad/s] (7,).
            f_e: external wrench applied to the robot at {E}, world axes (6,)
                [N, N m] (observer, F/T sensor or ground truth).
            x_d, xd_dot, xd_ddot: desired tool position [m], velocity [m/s]
                and acceleration [m/s^2] in world (3,).
            f_d: desired wrench applied to the robot at {E} (6,), default 0.
            tau_t: measured joint torques [N m] (7,), optional; when given,
                the stiffness adaptation compares them with kf_hat (phi - q)
                (``controller.flexible_joint``), otherwise it uses tau_tid.
        """
        if not self._reset_done:
            raise RefusedCommand("call reset() before update()")
        g = self.gains
        dt = self.dt
        if f_d is None:
            f_d = self._zero6
        arrays = (q, dq, phi, dphi, f_e, f_d, x_d, xd_dot, xd_ddot)
        nd = np.ndarray
        if not (type(q) is nd and type(dq) is nd and type(phi) is nd and type(dphi) is nd
                and type(f_e) is nd and type(f_d) is nd and type(x_d) is nd
                and type(xd_dot) is nd and type(xd_ddot) is nd
                and _vectors_ok(arrays, _UPDATE_SIZES)):
            # Not plain finite vectors: convert, and raise naming the bad one.
            q, dq, phi, dphi, f_e, f_d, x_d, xd_dot, xd_ddot = _inputs(
                [(name, a, n) for (name, n), a in zip(_UPDATE_INPUTS, arrays)])
        self.x_d = x_d
        ch = self.chain
        # Kinematics: {B_i} transforms, tool pose and the Jacobian (3).
        ch.kinematics(q)
        jac, r = ch.J, ch.tool_rotation
        # Measured tool twist in world axes and its filtered derivative (5.1).
        _measured_twist(jac, dq, r, self._twist, self._twist_prev, 1.0 / dt, self._acc_raw,
                        *self._acc_sos, self._acc)
        # Admittance (19), E V_r (26), redundancy (35), wrenches at {E}.
        adm = self.admittance
        if adm.params.form == "virtual_model":
            # Track the integrated mass-spring-damper instead (controller.admittance).
            np.subtract(f_e[:3], f_d[:3], out=self._force_error)
            x_d, xd_dot, xd_ddot = adm.virtual_target(x_d, xd_dot, xd_ddot, self._force_error)
        _required_motion(
            jac, r, ch.tool_position, x_d, self.R_d, xd_dot, xd_ddot, self._acc, f_e, f_d, q,
            self._q_ref, dq, adm.current, g.posture_gain, self._thr2, self._max_damping2,
            self._work, self._post, self._twist_r, self._EV_r, self._dq_r, self._EF_r, self._EF,
            self._dq_pair, *self._acc_joint_state,
        )
        adm.advance()
        dq_r, ddq_r, ddq = self._dq_r, self._ddq_r, self._ddq
        # Recursions (2), (36) and object/link control (29), (34), (37), (5).
        ch.forward(dq, ddq, dq_r, ddq_r)
        ch.backward(self._theta_links, self._theta_obj, self.K_B, self.K_O, self._EF_r,
                    self._EF)
        # Joints (38)-(41).
        tau = self.joints.torques(q, dq, phi, dphi, dq_r, ddq_r, ch.tau_required, tau_t=tau_t,
                                  adapt_friction=self._friction_adapts(f_e, f_d))
        # Adaptation of links and object (32), (33).
        theta = self._theta
        project_step(theta, ch.s, self.rho_theta, self.theta_bounds.lower,
                     self.theta_bounds.upper, dt, theta)
        ch.power_flows(self._EV_r, out=self._power)
        out = self._tau
        _saturate(tau, g.torque_limit, out)
        self._ticks += 1
        return out.copy()

    def _friction_adapts(self, f_e: np.ndarray, f_d: np.ndarray) -> bool:
        """False while an external force holds the arm (``contact_pause_force``)."""
        g = self.gains
        if g.contact_pause_force <= 0.0:
            return True
        fx, fy, fz = f_e[0] - f_d[0], f_e[1] - f_d[1], f_e[2] - f_d[2]
        if fx * fx + fy * fy + fz * fz > g.contact_pause_force ** 2:
            self._pause_left = g.contact_pause_hold
            return False
        if self._pause_left > 0.0:
            self._pause_left -= self.dt
            return False
        return True

    # ------------------------------------------------------------------ state
    @property
    def power_flows(self) -> dict[str, float]:
        """Virtual power flows (42) of the last tick [W], by cutting point."""
        return dict(zip(self.power_flow_names, self._power.tolist()))

    @property
    def power_flow_array(self) -> np.ndarray:
        """The same as an array, ordered as ``power_flow_names``."""
        return _readonly(self._power)

    @property
    def kf_hat(self) -> np.ndarray:
        """Adapted joint stiffness (7,) [N m/rad]."""
        return _readonly(self.joints.kf_hat)

    @property
    def theta_a_hat(self) -> np.ndarray:
        """Adapted link-side friction ``[f_vq, f_cq]`` (7, 2)."""
        return _readonly(self.joints.theta_a_hat)

    @property
    def theta_b_hat(self) -> np.ndarray:
        """Adapted motor-side ``[I_m, f_vphi, f_cphi]`` (7, 3)."""
        return _readonly(self.joints.theta_b_hat)

    @property
    def theta_links_hat(self) -> np.ndarray:
        """Adapted inertial parameters of links 1..7 (7, 13) (eq. 29 order)."""
        return _readonly(self._theta[:N])

    @property
    def theta_object_hat(self) -> np.ndarray:
        """Adapted inertial parameters of the object (13,)."""
        return _readonly(self._theta[N])

    @property
    def required_tool_velocity(self) -> np.ndarray:
        """Required tool twist ``[xr_dot; w_r]`` of eq. (19), world axes (6,)."""
        return _readonly(self._twist_r)

    @property
    def tool_position(self) -> np.ndarray:
        """Tool position x in world [m] (3,), from the controller's kinematics."""
        return _readonly(self.chain.tool_position)

    @property
    def tool_rotation(self) -> np.ndarray:
        """World rotation of {E} (3, 3)."""
        return _readonly(self.chain.tool_rotation)

    @property
    def tool_acceleration(self) -> np.ndarray:
        """Filtered measured ``[x_ddot; al]`` (6,) used by (19)."""
        return _readonly(self._acc)

    @property
    def required_joint_velocity(self) -> np.ndarray:
        """``dq_r`` of the last tick (7,) [rad/s]."""
        return _readonly(self._dq_r)

    @property
    def required_joint_position(self) -> np.ndarray:
        """``q_ir``, the integral of ``dq_r`` (7,) [rad] (see ``controller.flexible_joint``)."""
        return _readonly(self.joints.q_r)

    @property
    def tau_tid(self) -> np.ndarray:
        """Desired joint (spring) torque of eq. (38) (7,) [N m]."""
        return _readonly(self.joints.tau_tid)

    def parameters_within_bounds(self) -> bool:
        """True if every adapted parameter is inside its bounds."""
        return self.theta_bounds.contains(self._theta) and self.joints.within_bounds()
