"""Control of the flexible joints with adaptive friction and stiffness (eqs. 38-41).

Joint ``i`` (eq. 6): ``tau_t = k_f (phi - q)``, link side
``tau_t - z^T B_i F = f_vq dq + f_cq sign(dq)``, motor side
``I_m ddphi + f_vphi dphi + f_cphi sign(dphi) = tau - tau_t``.  The control
(38), (39), with one addition marked (*)::

    tau_tid = Y_a theta_a_hat + z^T B_i F_r + k_vq (dq_r - dq)
    phi_r   = tau_tid / kf_hat + q_r
    tau     = tau_tid + Y_b theta_b_hat + k_vphi (dphi_r - dphi)
              + k_pphi (phi_r - phi)                                   (*)
    Y_a = [dq_r, sgn(dq_r)] ,  Y_b = [ddphi_r, dphi_r, sgn(dphi_r)]

and the adaptation (40), (41) through the projection function::

    s_a  = Y_a^T (dq_r - dq) ,  s_b = Y_b^T (dphi_r - dphi)
    s_kf = w (phi_r - q_r) [(dphi_r - dphi) - (dq_r - dq)] + lambda s_d   (w = 1, lambda = 0: eq. 40)
    s_d  = LP(delta) dz(LP(tau_t) - kf_hat LP(delta), D) / kf_hat ,  delta = phi - q

(``controller.stiffness_adaptation``; without the torque sensor ``tau_tid``
stands for ``tau_t``).

Choices the paper leaves open, and the two additions
----------------------------------------------------
* **Motor position term (*).** The paper's motor loop is a pure velocity
  loop; then nothing holds the link at rest against a torque the model does
  not predict (friction, model error, and the external wrench, which eq. 28
  does not feed forward): the arm settles where the velocity error balances
  it, and through (19) that velocity error becomes a position error, so a
  push would not settle at ``f / K_d``.  ``k_pphi (phi_r - phi)`` closes the
  loop on the required motor position that (38) already defines.  It is
  collocated with the motor (robust behind the spring), and in the
  accompanying function (59) it adds ``k_pphi (phi_r - phi)^2 / 2``, so the
  virtual stability argument of section 4.3 is unchanged.  At rest it
  forces ``phi = phi_r``, i.e. ``q_r`` stops, i.e. ``dq_r = 0`` and
  ``xr_dot = 0``: the admittance (18) then holds exactly.
* **q_r.** ``q_r`` (the paper's ``q_ir``) integrates ``dq_r``.  It starts at
  the measured ``q`` at reset, and it is anchored: after each step
  ``|q_r - q|`` is clamped at ``q_r_limit`` (anti wind-up when the arm is
  blocked or saturated).  In normal operation ``q_r - q`` carries the torque
  the model does not predict divided by ``k_pphi`` (a few mrad under a 10 N
  push, far inside the 0.05 rad clamp), so the clamp does not act.  No leak
  is used: a leak would pull ``q_r`` back toward ``q`` and bring the
  steady-state error back.
* **Derivatives of tau_tid.** ``dphi_r = dtau_tid / kf_hat - tau_tid
  dkf_hat / kf_hat^2 + dq_r`` and ``ddphi_r = ddtau_tid / kf_hat + ddq_r``
  need ``dtau_tid`` and ``ddtau_tid``.  ``tau_tid`` contains measured
  velocities, so a raw finite difference would multiply the sensor noise by
  1e3 (first) and 1e6 (second derivative).  Both come from one filtered
  differentiator (``vdc.StateVariableFilter``: a critically damped
  second-order filter that outputs the filtered signal and its two
  derivatives, ``derivative_cutoff_hz``, 25 Hz by default, about 13 ms of
  lag).  ``tau_tid`` itself enters unfiltered.  The ``dkf_hat`` term uses
  the rate of the previous tick; its effect on ``ddphi_r`` is neglected.
* **k_f adaptation.** With ``w = 1, lambda = 0`` (eq. 40) the law only
  sees *changes* of the deflection error: for a quasi-static torque its
  integral is a function of ``tau_tid^2`` and returns to its start when the
  torque does, so ``kf_hat`` does not converge; and around every load cycle
  whose measured torque lags ``tau_tid`` (motor friction, the differentiator)
  the same integral gains the loop's area, one sign only, so under ordinary
  use ``kf_hat`` walks to a bound (measured on the docs' estimation page).
  The deflection term ``lambda s_d`` compares the torque sensor with
  ``kf_hat (phi - q)`` directly; behind its dead zone every step it takes
  moves toward the true ``k_f``, and a joint that carries less torque than
  the sensors' error bound does not move (``controller.stiffness_adaptation``).
  Neither it nor ``w < 1`` is part of the proof of section 4.3 (they break
  the exact cancellation of (57)-(58)); ``kf_hat`` stays bounded by the
  projection regardless, and ``w = 1, lambda = 0`` restores the paper's law.
* **sign.** ``sgn(v) = tanh(v / v_s)`` with ``v_s = sign_velocity_scale``
  (0.01 rad/s): a Coulomb feed-forward that switches inside one tick at
  every velocity reversal excites the joint springs and chatters; the smooth
  version ramps through ``|v| < v_s`` instead.
* **Coulomb adaptation speed.** Optionally (``coulomb_adaptation_speed``
  ``v_c`` > 0) the link Coulomb column of ``s_a`` is zero while the velocity
  it reads is below ``v_c``.  Near rest ``sgn(dq_r) (dq_r - dq)`` holds the
  term ``tanh(dq_r / v_s) dq_r >= 0`` whatever the sign of a small
  ``dq_r``, so a required velocity that only jitters around zero drives
  ``f_cq_hat`` up, one sign only; the feed-forward's slope
  ``f_cq_hat / v_s`` at zero then grows with it.  ``v_c = 0`` is eq. (41).
* **Rigid-joint VDC** (``flexible=False``), for comparison: the motor is
  commanded as if the joint were rigid, ``phi_r = q_r``: ``dphi_r = dq_r``,
  ``ddphi_r = ddq_r``, no ``tau_tid`` derivatives, and ``kf_hat`` is not
  adapted (it does not enter the law).

Every joint is independent of the others, so one tick is one compiled loop
over the joints (``_joint_tick``, numba) on the controller's arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .adaptation import ParameterBounds, dead_zone
from .bound_arrays import ArrayTable, f8_1d, f8_2d
from .errors import InvalidParameter
from .state_filter import StateVariableFilter, _f64, state_filter_channel
from .stiffness_adaptation import N_ROWS as _KF_FILTER_ROWS
from .stiffness_adaptation import deflection_signal, low_pass_gain
from .vdc import _shape_error


#: Velocities the friction columns of Y_a, Y_b are evaluated at in the
#: adaptation (40), (41): the required ones (the paper) or the measured ones.
FRICTION_REGRESSORS = ("required", "measured")

#: Columns of the per-joint settings table of the compiled tick.
_K_VQ, _K_VPHI, _K_PPHI = 0, 1, 2
_A_LOW, _A_HIGH = 3, 5  # theta_a bounds (2 columns each)
_B_LOW, _B_HIGH = 7, 10  # theta_b bounds (3 columns each)
_KF_LOW, _KF_HIGH = 13, 14
_RHO_A, _RHO_B, _RHO_KF = 15, 17, 20  # 2, 3, 1 columns
_SIG_A, _SIG_B = 21, 23  # leakage rates of theta_a, theta_b (2, 3 columns)
_DZ_Q, _DZ_PHI = 26, 27  # dead zones of the link and motor velocity errors
_KF_DZ = 28  # dead zone of the stiffness adaptation's torque error
_N_SETTINGS = 29
#: Rows of the packed per-joint state and outputs.
_KF, _KF_RATE, _Q_R = 0, 1, 2
_TAU_TID, _PHI_R, _DPHI_R, _DDPHI_R, _TAU = 0, 1, 2, 3, 4


@njit(cache=True)
def _projected(p: float, rate: float, low: float, high: float) -> float:
    """One projection step ``clip(p + rate, low, high)`` (eqs. 30-33, ``adaptation``)."""
    return min(max(p + rate, low), high)


@njit(cache=True)
def _joint_tick(q, dq, phi, dphi, dq_r, ddq_r, tau_link, tau_t, settings, theta_a, theta_b,
                theta_a_ref, theta_b_ref, state, out, filt_coef, filt_y, filt_dy, inv_dt, vs, dt,
                q_r_limit, kf_weight, flexible, adapt, adapt_friction, measured_regressor,
                leak, kf_filt, kf_alpha, kf_velocity_weight, coulomb_speed) -> bool:
    """Eqs. (38)-(41) for every joint, in place (see ``FlexibleJointController.torques``).

    ``settings`` (n, 29) gains, bounds and rates (columns ``_K_VQ`` ...);
    ``state`` rows ``kf_hat, kf_rate, q_r``; ``out`` rows ``tau_tid, phi_r,
    dphi_r, ddphi_r, tau``; ``kf_filt`` the filters of ``s_d``
    (``controller.stiffness_adaptation``).  ``tau_t`` (measured joint
    torques) or None (``tau_tid`` instead) is the spring torque ``s_d`` reads.
    ``coulomb_speed`` [rad/s]: below it the link Coulomb column of ``s_a`` is
    zero (0: eq. 41).  False (nothing written) if an input has the wrong length.
    """
    n = settings.shape[0]
    if not (q.shape[0] == dq.shape[0] == phi.shape[0] == dphi.shape[0] == dq_r.shape[0]
            == ddq_r.shape[0] == tau_link.shape[0] == n):
        return False
    if tau_t is not None and tau_t.shape[0] != n:
        return False
    for i in range(n):
        c = settings[i]
        # (38): tau_tid = Y_a theta_a + z^T B_i F_r + k_vq (dq_r - dq), Y_a = [dq_r, sgn(dq_r)].
        ya0, ya1 = dq_r[i], math.tanh(dq_r[i] / vs)
        e_q = dq_r[i] - dq[i]
        t = ya0 * theta_a[i, 0] + ya1 * theta_a[i, 1] + tau_link[i] + c[_K_VQ] * e_q
        k, q_r = state[_KF, i], state[_Q_R, i]
        if flexible:
            # phi_r = tau_tid / kf_hat + q_r and its derivatives (module docstring).
            _, dtau, ddtau = state_filter_channel(filt_coef, i, inv_dt, filt_y, filt_dy, t)
            phi_r = t / k + q_r
            dphi_r = dtau / k - t * state[_KF_RATE, i] / (k * k) + dq_r[i]
            ddphi_r = ddtau / k + ddq_r[i]
        else:
            phi_r, dphi_r, ddphi_r = q_r, dq_r[i], ddq_r[i]
        # (39) with the motor position term: Y_b = [ddphi_r, dphi_r, sgn(dphi_r)].
        yb0, yb1, yb2 = ddphi_r, dphi_r, math.tanh(dphi_r / vs)
        e_phi = dphi_r - dphi[i]
        out[_TAU_TID, i] = t
        out[_PHI_R, i], out[_DPHI_R, i], out[_DDPHI_R, i] = phi_r, dphi_r, ddphi_r
        out[_TAU, i] = (yb0 * theta_b[i, 0] + yb1 * theta_b[i, 1] + yb2 * theta_b[i, 2] + t
                        + c[_K_VPHI] * e_phi + c[_K_PPHI] * (phi_r - phi[i]))
        s_d = 0.0
        if flexible:
            # The deflection term, its filters advanced every tick. The torque
            # sensor's form: a torque-tracking error (motor friction, contact
            # transients) is not mistaken for a stiffness error.
            s_d = deflection_signal(kf_filt, i, t if tau_t is None else tau_t[i], phi[i] - q[i],
                                    k, kf_alpha, c[_KF_DZ])
        # q_r integrates dq_r for the next tick, anchored within q_r_limit of q.
        state[_Q_R, i] = q[i] + min(max(q_r + dt * dq_r[i] - q[i], -q_r_limit), q_r_limit)
        if adapt and adapt_friction:
            # (41) through the projection: s_a = Y_a^T e_q, s_b = Y_b^T e_phi,
            # the errors through their dead zones, minus the leakage
            # sigma (theta - theta_ref) (module docstring).
            ez_q, ez_phi = dead_zone(e_q, c[_DZ_Q]), dead_zone(e_phi, c[_DZ_PHI])
            if measured_regressor:
                # Friction acts on the measured velocities: a joint held by
                # the environment (dq ~ 0 while dq_r is not) adapts nothing.
                ya0, ya1 = dq[i], math.tanh(dq[i] / vs)
                yb1, yb2 = dphi[i], math.tanh(dphi[i] / vs)
            if abs(ya0) < coulomb_speed:
                # Below v_c the Coulomb column only sees jitter (module docstring).
                ya1 = 0.0
            for m, y in enumerate((ya0, ya1)):
                rate = c[_RHO_A + m] * (y * ez_q) - leak * c[_SIG_A + m] * (theta_a[i, m] - theta_a_ref[i, m])
                theta_a[i, m] = _projected(theta_a[i, m], rate * dt, c[_A_LOW + m], c[_A_HIGH + m])
            for m, y in enumerate((yb0, yb1, yb2)):
                rate = c[_RHO_B + m] * (y * ez_phi) - leak * c[_SIG_B + m] * (theta_b[i, m] - theta_b_ref[i, m])
                theta_b[i, m] = _projected(theta_b[i, m], rate * dt, c[_B_LOW + m], c[_B_HIGH + m])
        if adapt:
            if flexible:
                # s_kf = w (phi_r - q_r) [(dphi_r - dphi) - (dq_r - dq)] + lambda s_d
                s_kf = kf_velocity_weight * (t / k) * (e_phi - e_q) + kf_weight * s_d
                k_new = _projected(k, c[_RHO_KF] * s_kf * dt, c[_KF_LOW], c[_KF_HIGH])
                state[_KF_RATE, i] = (k_new - k) / dt
                state[_KF, i] = k_new
    return True


@njit(cache=True)
def _joint_tick_bound(t, q, dq, phi, dphi, dq_r, ddq_r, tau_link, tau_t, inv_dt, vs, dt,
                      q_r_limit, kf_weight, flexible, adapt, adapt_friction, measured_regressor,
                      leak, kf_alpha, kf_velocity_weight, coulomb_speed) -> bool:
    """``_joint_tick`` with its own arrays bound in ``t`` (``controller.bound_arrays``;
    rows: settings, theta_a, theta_b, theta_a_ref, theta_b_ref, state, out,
    filt_coef, filt_y, filt_dy, kf_filt)."""
    return _joint_tick(q, dq, phi, dphi, dq_r, ddq_r, tau_link, tau_t, f8_2d(t, 0), f8_2d(t, 1),
                       f8_2d(t, 2), f8_2d(t, 3), f8_2d(t, 4), f8_2d(t, 5), f8_2d(t, 6),
                       f8_2d(t, 7), f8_1d(t, 8), f8_1d(t, 9), inv_dt, vs, dt, q_r_limit,
                       kf_weight, flexible, adapt, adapt_friction, measured_regressor, leak,
                       f8_2d(t, 10), kf_alpha, kf_velocity_weight, coulomb_speed)


def smooth_sign(v: np.ndarray, scale: float) -> np.ndarray:
    """``tanh(v / scale)``: a sign function without a jump at 0."""
    return np.tanh(np.asarray(v) / scale)


def _vec(name: str, value, shape: tuple[int, ...], positive: bool = False) -> np.ndarray:
    try:
        arr = np.array(np.broadcast_to(np.asarray(value, dtype=float), shape))
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(f"{name} must be a number or an array of shape {shape}, "
                       f"got shape {np.shape(value)}") from exc
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be finite, got {arr}")
    if positive and np.any(arr <= 0):
        raise InvalidParameter(f"{name} must be > 0, got {arr}")
    if np.any(arr < 0):
        raise InvalidParameter(f"{name} must be >= 0, got {arr}")
    return arr


class FlexibleJointController:
    """The joint layer of Fig. 2 for ``n`` joints, vectorised across joints.

    Args:
        k_vq: link-side velocity gain (n,) [N m s/rad].
        k_vphi: motor-side velocity gain (n,) [N m s/rad].
        k_pphi: motor-side position gain (n,) [N m/rad] (module docstring).
        theta_a0: initial ``[f_vq, f_cq]`` (n, 2) [N m s/rad, N m].
        theta_a_bounds: bounds of theta_a ((n, 2) each).
        rho_a: update gains of theta_a (n, 2).
        theta_b0: initial ``[I_m, f_vphi, f_cphi]`` (n, 3) [kg m^2, N m s/rad, N m].
        theta_b_bounds: bounds of theta_b ((n, 3) each).
        rho_b: update gains of theta_b (n, 3).
        kf0: initial stiffness estimate (n,) [N m/rad].
        kf_bounds: bounds of kf_hat ((n,) each), lower > 0.
        rho_kf: update gain of kf_hat (n,).
        dt: control period [s].
        flexible: False gives the rigid-joint VDC (module docstring).
        sign_velocity_scale: ``v_s`` of the smooth sign [rad/s].
        derivative_cutoff_hz: cut-off of the tau_tid differentiator [Hz].
        q_r_limit: clamp of ``|q_r - q|`` [rad].
        kf_position_weight: ``lambda`` of ``s_kf`` [1/s] (0 = eq. 40).
        kf_velocity_weight: ``w`` of ``s_kf`` [-], >= 0 (1 = eq. 40).
        kf_dead_zone: ``D`` of ``s_d`` (n,) [N m], >= 0: a bound of the torque
            sensor's bias, drift and filtered noise plus ``kf_hat`` times the
            encoders' quantisation (``controller.stiffness_adaptation``).
        kf_filter_hz: cut-off of the first-order low-pass on the torque and
            deflection that ``s_d`` reads [Hz], in (0, Nyquist).
        leakage_a, leakage_b: sigma-modification rates of theta_a (n, 2) and
            theta_b (n, 3) [1/s], >= 0 (0 = eq. 41; module docstring).
        theta_a_ref, theta_b_ref: values the leakage pulls toward (default:
            the initial estimates) (n, 2), (n, 3).
        dead_zone_q, dead_zone_phi: half-widths of the dead zones on the link
            and motor velocity errors in ``s_a``, ``s_b`` (n,) [rad/s], >= 0.
        coulomb_adaptation_speed: ``v_c`` [rad/s], >= 0: the link Coulomb
            column of ``s_a`` is zero while the velocity it reads is below it
            (0 = eq. 41; module docstring).

    Outputs of the last tick (read-only for callers): ``tau_tid``,
    ``phi_r``, ``dphi_r``, ``ddphi_r``, ``tau``, ``q_r`` and the estimates
    ``theta_a_hat`` (n, 2), ``theta_b_hat`` (n, 3), ``kf_hat`` (n,).
    """

    def __init__(self, k_vq, k_vphi, k_pphi, theta_a0, theta_a_bounds: ParameterBounds, rho_a,
                 theta_b0, theta_b_bounds: ParameterBounds, rho_b, kf0,
                 kf_bounds: ParameterBounds, rho_kf, dt: float = 1e-3, flexible: bool = True,
                 sign_velocity_scale: float = 0.01, derivative_cutoff_hz: float = 25.0,
                 q_r_limit: float = 0.05, kf_position_weight: float = 0.0,
                 leakage_a=0.0, leakage_b=0.0, theta_a_ref=None, theta_b_ref=None,
                 dead_zone_q=0.0, dead_zone_phi=0.0, friction_regressor: str = "required",
                 kf_velocity_weight: float = 1.0, kf_dead_zone=0.0,
                 kf_filter_hz: float = 3.0, coulomb_adaptation_speed: float = 0.0) -> None:
        k_vq = np.asarray(k_vq, dtype=float)
        n = self.n = k_vq.shape[0]
        self.k_vq = _vec("k_vq", k_vq, (n,))
        self.k_vphi = _vec("k_vphi", k_vphi, (n,))
        self.k_pphi = _vec("k_pphi", k_pphi, (n,))
        self.theta_a0 = _vec("theta_a0", theta_a0, (n, 2))
        self.theta_b0 = _vec("theta_b0", theta_b0, (n, 3))
        self.kf0 = _vec("kf0", kf0, (n,), positive=True)
        self.rho_a = _vec("rho_a", rho_a, (n, 2))
        self.rho_b = _vec("rho_b", rho_b, (n, 3))
        self.rho_kf = _vec("rho_kf", rho_kf, (n,))
        if friction_regressor not in FRICTION_REGRESSORS:
            raise InvalidParameter(f"friction_regressor must be one of {FRICTION_REGRESSORS}, "
                                   f"got {friction_regressor!r}")
        self.friction_regressor = friction_regressor
        self.measured_regressor = friction_regressor == "measured"
        self.leakage_a = _vec("leakage_a", leakage_a, (n, 2))
        self.leakage_b = _vec("leakage_b", leakage_b, (n, 3))
        self.dead_zone_q = _vec("dead_zone_q", dead_zone_q, (n,))
        self.dead_zone_phi = _vec("dead_zone_phi", dead_zone_phi, (n,))
        self.kf_dead_zone = _vec("kf_dead_zone", kf_dead_zone, (n,))
        self.theta_a_ref = _vec("theta_a_ref", self.theta_a0 if theta_a_ref is None
                                else theta_a_ref, (n, 2))
        self.theta_b_ref = _vec("theta_b_ref", self.theta_b0 if theta_b_ref is None
                                else theta_b_ref, (n, 3))
        for name, b, shape in (("theta_a_bounds", theta_a_bounds, (n, 2)),
                               ("theta_b_bounds", theta_b_bounds, (n, 3)),
                               ("kf_bounds", kf_bounds, (n,))):
            if b.lower.shape != shape:
                raise InvalidParameter(f"{name} must have shape {shape}, got {b.lower.shape}")
        if np.any(kf_bounds.lower <= 0):
            raise InvalidParameter(f"kf_bounds.lower must be > 0, got {kf_bounds.lower}")
        self.theta_a_bounds = theta_a_bounds
        self.theta_b_bounds = theta_b_bounds
        self.kf_bounds = kf_bounds
        if not (np.isfinite(dt) and dt > 0):
            raise InvalidParameter(f"dt must be positive, got {dt}")
        if not (np.isfinite(sign_velocity_scale) and sign_velocity_scale > 0):
            raise InvalidParameter(f"sign_velocity_scale must be > 0, got {sign_velocity_scale}")
        if not (np.isfinite(q_r_limit) and q_r_limit > 0):
            raise InvalidParameter(f"q_r_limit must be > 0, got {q_r_limit}")
        self.q_r_limit = float(q_r_limit)
        if not (np.isfinite(kf_position_weight) and kf_position_weight >= 0):
            raise InvalidParameter(f"kf_position_weight must be >= 0, got {kf_position_weight}")
        self.kf_position_weight = float(kf_position_weight)
        if not (np.isfinite(kf_velocity_weight) and kf_velocity_weight >= 0):
            raise InvalidParameter(f"kf_velocity_weight must be >= 0, got {kf_velocity_weight}")
        self.kf_velocity_weight = float(kf_velocity_weight)
        if not (np.isfinite(coulomb_adaptation_speed) and coulomb_adaptation_speed >= 0):
            raise InvalidParameter(f"coulomb_adaptation_speed must be >= 0 rad/s, "
                                   f"got {coulomb_adaptation_speed}")
        self.coulomb_adaptation_speed = float(coulomb_adaptation_speed)
        if not (np.isfinite(kf_filter_hz) and 0 < kf_filter_hz < 0.5 / dt):
            raise InvalidParameter(f"kf_filter_hz must be in (0, {0.5 / dt:g}) Hz, got {kf_filter_hz}")
        self._kf_alpha = low_pass_gain(float(kf_filter_hz), float(dt))
        self._kf_filter = np.zeros((_KF_FILTER_ROWS, n))
        self.dt = float(dt)
        self.flexible = bool(flexible)
        self.sign_velocity_scale = float(sign_velocity_scale)
        self._tau_filter = StateVariableFilter(n, derivative_cutoff_hz, dt)
        self._filter_state = self._tau_filter.compiled_state()[:4]  # coef, 1/dt, y, dy
        # The compiled tick reads one settings table; the gain and rate
        # attributes become views of it (so an in-place change is seen), the
        # bounds are immutable and copied.
        table = self._settings = np.zeros((n, _N_SETTINGS))
        table[:, _A_LOW:_A_LOW + 2], table[:, _A_HIGH:_A_HIGH + 2] = (
            theta_a_bounds.lower, theta_a_bounds.upper)
        table[:, _B_LOW:_B_LOW + 3], table[:, _B_HIGH:_B_HIGH + 3] = (
            theta_b_bounds.lower, theta_b_bounds.upper)
        table[:, _KF_LOW], table[:, _KF_HIGH] = kf_bounds.lower, kf_bounds.upper
        for name, col, width in (("k_vq", _K_VQ, 1), ("k_vphi", _K_VPHI, 1),
                                 ("k_pphi", _K_PPHI, 1), ("rho_a", _RHO_A, 2),
                                 ("rho_b", _RHO_B, 3), ("rho_kf", _RHO_KF, 1),
                                 ("leakage_a", _SIG_A, 2), ("leakage_b", _SIG_B, 3),
                                 ("dead_zone_q", _DZ_Q, 1), ("dead_zone_phi", _DZ_PHI, 1),
                                 ("kf_dead_zone", _KF_DZ, 1)):
            view = table[:, col] if width == 1 else table[:, col:col + width]
            view[...] = getattr(self, name)
            setattr(self, name, view)
        # State and outputs (read-only for callers), rows of two packed arrays.
        self._state = np.zeros((3, n))
        self.kf_hat, self._kf_rate, self.q_r = self._state
        self._out = np.zeros((5, n))
        self.tau_tid, self.phi_r, self.dphi_r, self.ddphi_r, self.tau = self._out
        self.theta_a_hat = np.clip(self.theta_a0, theta_a_bounds.lower, theta_a_bounds.upper)
        self.theta_b_hat = np.clip(self.theta_b0, theta_b_bounds.lower, theta_b_bounds.upper)
        self.kf_hat[:] = np.clip(self.kf0, kf_bounds.lower, kf_bounds.upper)
        coef, _, filt_y, filt_dy = self._filter_state
        # Bound once for the tick's kernel (these arrays are only written in place).
        self._arrays = ArrayTable(self._settings, self.theta_a_hat, self.theta_b_hat,
                                  self.theta_a_ref, self.theta_b_ref, self._state, self._out,
                                  coef, filt_y, filt_dy, self._kf_filter)

    def reset(self, q: np.ndarray, tau_tid0: np.ndarray | None = None,
              keep_estimates: bool = False, keep_kf: bool | None = None) -> None:
        """Start at the measured link position ``q`` [rad] (``q_r = q``).

        The friction estimates go back to their initial values unless
        ``keep_estimates``, ``kf_hat`` unless ``keep_kf`` (None: as
        ``keep_estimates``); the differentiator starts at rest at ``tau_tid0`` [N m].
        """
        self.q_r[:] = q
        if not keep_estimates:
            self.theta_a_hat[:] = np.clip(self.theta_a0, self.theta_a_bounds.lower,
                                          self.theta_a_bounds.upper)
            self.theta_b_hat[:] = np.clip(self.theta_b0, self.theta_b_bounds.lower,
                                          self.theta_b_bounds.upper)
        if not (keep_estimates if keep_kf is None else keep_kf):
            self.kf_hat[:] = np.clip(self.kf0, self.kf_bounds.lower, self.kf_bounds.upper)
        self._kf_rate[:] = 0.0
        self._kf_filter[:] = 0.0  # primed by the first tick's readings
        self._tau_filter.reset(0.0 if tau_tid0 is None else tau_tid0)

    def torques(self, q: np.ndarray, dq: np.ndarray, phi: np.ndarray, dphi: np.ndarray,
                dq_r: np.ndarray, ddq_r: np.ndarray, tau_link_required: np.ndarray,
                adapt: bool = True, tau_t: np.ndarray | None = None,
                adapt_friction: bool = True, leak: bool = True) -> np.ndarray:
        """Motor torques (38) for one tick, then the adaptation (40), (41).

        Args:
            q, dq: measured link position [rad] and velocity [rad/s].
            phi, dphi: measured motor position [rad] and velocity [rad/s].
            dq_r, ddq_r: required joint velocity (35) and its derivative.
            tau_link_required: ``z^T B_i F_r`` from the force recursion (37) [N m].
            adapt: run the parameter update of this tick.
            adapt_friction: run the update of ``theta_a``, ``theta_b`` (the
                friction and rotor-inertia estimates) this tick; False pauses
                it while ``kf_hat`` still adapts (``adapt`` stops both).
            tau_t: measured joint torques [N m] (optional): when given, the
                deflection-error term of ``s_kf`` uses them (see ``torques``).

        Returns:
            ``tau`` (n,) [N m] (unsaturated; a view valid until the next call).
        """
        inv_dt = self._filter_state[1]
        inputs = (_f64(q), _f64(dq), _f64(phi), _f64(dphi), _f64(dq_r), _f64(ddq_r),
                  _f64(tau_link_required), None if tau_t is None else _f64(tau_t))
        if not _joint_tick_bound(
            self._arrays.table, *inputs, inv_dt,
            self.sign_velocity_scale, self.dt, self.q_r_limit, self.kf_position_weight,
            self.flexible, bool(adapt), bool(adapt_friction), self.measured_regressor,
            1.0 if leak else 0.0, self._kf_alpha, self.kf_velocity_weight,
            self.coulomb_adaptation_speed,
        ):
            raise _shape_error("torques(q, dq, phi, dphi, dq_r, ddq_r, tau_link[, tau_t])",
                               [a for a in inputs if a is not None], [(self.n,)] * 8)
        return self.tau

    def within_bounds(self) -> bool:
        """True if every adapted parameter is inside its bounds."""
        return (self.theta_a_bounds.contains(self.theta_a_hat)
                and self.theta_b_bounds.contains(self.theta_b_hat)
                and self.kf_bounds.contains(self.kf_hat))
