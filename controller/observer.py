"""Generalized-momentum observer of the external wrench (eqs. 8, 9, 11-17).

The link-side dynamics of the flexible-joint arm (eq. 9) are

    M(q) ddq + C(q, dq) dq + G(q) + tau_f(dq) = tau_t + J^T F_e ,

with ``tau_t`` the link-side joint torque measured by the joint torque
sensors (``k_f (phi - q)`` for the Gen3's series-elastic joints), ``tau_f``
the link-side friction of eq. (8) and ``F_e`` the external wrench at {E}.
With ``p = M dq`` (eq. 11) and ``dM/dt = C + C^T`` (eq. 10),
``dp/dt = tau_t - tau_f - beta + J^T F_e`` with ``beta = G - C^T dq`` (eq. 13),
and the residual of eq. (14)

    r = K_I (p - p_0 - int (tau_t - tau_f - beta + r) dt)

obeys ``dr/dt = K_I (J^T F_e - r)`` (eq. 15): a first-order low-pass of the
external joint torque with bandwidth ``K_I`` [rad/s].  Eq. (17) maps it to the
wrench at {E}: ``F_e_hat = pinv(J^T) r``.

Discretization (1 kHz, ``../shared/notes/vdc-formulas.md``)::

    p_k = M(q_k) dq_k ,   p_0 = M(q_0) dq_0 (not zero)
    u_k = tau_t,k - tau_f(dq_k) - beta_k
    I_k = I_{k-1} + T ((u_{k-1} + u_k) / 2 + r_{k-1})
    r_k = K_I (p_k - p_0 - I_k)

The known input ``u`` is integrated with the trapezoidal rule instead of the
rectangle ``T u_{k-1}`` of the note: the sensor sample at tick k is taken at
the end of the step, so the average of both ends is the second-order accurate
estimate of ``int u dt`` over the step (this matters for the fast
joint-spring oscillations that ride on ``tau_t``).  The residual feedback
stays explicit, so the error dynamics are ``r_k = r_{k-1} + K_I T (tau_ext -
r_{k-1})``: stable for ``K_I T < 2``, monotone (no sign flips) for
``K_I T < 1``, which is what ``ObserverParameters`` enforces.

Where the paper's 3 Hz torque filter goes
-----------------------------------------
Section 5.1 low-pass-filters the measured joint torque (4th-order
Butterworth, 3 Hz).  Filtering only ``tau_t`` inside the integral while ``p``
and ``beta`` stay unfiltered breaks the momentum balance: during motion
``dp/dt`` is matched against a delayed torque, and the difference (the whole
inertial torque ``M ddq`` seen through ``1 - H(s)``) appears in ``r`` as a
phantom contact force.  Because every operation of the observer is linear in
its inputs, filtering *every* term of the balance with the same filter ``H``
is the same as filtering the residual: ``H r``.  This module therefore puts
the Butterworth filter on the residual (before eq. 17), which keeps the
balance exact and removes the same sensor noise the paper's filter removes.
It still delays the estimate by the filter's group delay (about 0.14 s at
3 Hz), which costs accuracy on force ramps, so the cut-off is a setting and
``None`` (the default) switches it off; see ``ObserverParameters`` for the
numbers behind that choice.

Velocity from a drive
---------------------
A real drive reports ``dq_k = H dq`` with ``H`` the backward difference of the
encoder positions over the tick (``(q_k - q_{k-1}) / T``, the velocity
averaged over the last tick) and usually a first-order low-pass ``F``.  Then
``p_k = M dq_k`` is the momentum seen through ``H``, while ``tau_t`` is the
torque at the end of the tick: the balance is off by the lag of ``H`` times
``dp/dt`` (about 1.3 ms x the inertial torque for 200 Hz), which appears in
``r`` as a phantom wrench.  Fed back through the admittance (``Lc r``) this
phantom closed a loop that saturated the motors within 20 ticks on the
plant with realistic sensing (README, "Realistic sensing").  As above, the
balance is linear in its inputs, so applying ``H`` to the known input too
restores it: the average over the tick becomes ``A A u`` (``A u_k = (u_{k-1} +
u_k)/2``; the tick average of ``dp/dt`` integrated over a tick is a triangle),
followed by the same first-order filter.  Then ``r`` tracks ``H J^T F_e``:
the external torque delayed by the velocity's own lag (~1.3 ms), nothing
phantom.  ``ObserverParameters.velocity_differenced`` and
``velocity_cutoff_hz`` describe the drive; the defaults (instantaneous,
unfiltered) are the ideal sensors.

Pseudoinverse near singularities
--------------------------------
``J`` (6x7, LOCAL_WORLD_ALIGNED at {E}) has full row rank away from
singularities, so ``pinv(J^T) = (J J^T)^-1 J`` and eq. (17) is one 6x6
Cholesky solve (LAPACK ``dposv`` through scipy: ~1.5 us, against ~16 us for
``numpy.linalg.lstsq``), which also yields ``det(J J^T)``.  Near a
singularity the solve is damped,
``(J J^T + lambda^2 I)^-1 J r``, with ``lambda^2 = lambda_max^2 (1 - (w/w_0)^2)``
for manipulability ``w = sqrt(det(J J^T)) < w_0`` and zero otherwise
(Nakamura's damped least squares): exact in the normal workspace, bounded
(``|F| <= |r| / (2 lambda)`` along a lost direction) at a singularity.

Cost per tick
-------------
Four pinocchio calls (``G``, ``C``, ``M``, ``J``: ~6 us) and two compiled
kernels (numba): ``_residual_step`` (eqs. 8, 11-14, with ``_known_input``
for eq. 13) and ``_damped_wrench`` (eq. 17, a 6x6 Cholesky from
``controller.small_linalg``).  ``wrench(q)`` right after ``update`` at the
same ``q`` returns the estimate ``update`` already solved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from .bound_arrays import ArrayTable, f8_1d, f8_2d
from .errors import InvalidParameter, RefusedCommand
from .filters import ButterworthLowPass, LowPassParameters
# The friction model of eq. (8) lives in its own module; re-exported here.
from .joint_friction import (FRICTION_MODELS, SIGN_SHAPES, JointFriction,  # noqa: F401
                             _vector7, smoothed_sign)
from .model import ArmModel
from .small_linalg import cholesky_det, cholesky_factor, cholesky_solve, gram

#: The paper's cut-off of the joint-torque filter [Hz] (section 5.1).
PAPER_TORQUE_CUTOFF_HZ = 3.0
#: The observer gain K_I [1/s] unless a configuration or a rendering sets one
#: (``ObserverParameters.gain``, ``app.rendering``).
DEFAULT_OBSERVER_GAIN = 100.0


@njit(cache=True)
def _known_input(tau_t, dq, gravity, coriolis, viscous, coulomb, load, inv_smoothing, tanh_sign,
                 u):
    """``u = tau_t - tau_f(dq, tau_t) - beta`` with ``beta = G - C^T dq`` (eqs. 8, 13) [N m].

    ``tau_f = f_v dq + (f_c + mu |tau_t|) sgn(dq)`` with the smoothed sign of
    ``JointFriction`` (tanh or saturated; ``mu = 0`` is eq. 8); ``coriolis``
    is ``C(q, dq)``.
    """
    n = u.shape[0]
    for i in range(n):
        x = dq[i] * inv_smoothing[i]
        sign = math.tanh(x) if tanh_sign else min(max(x, -1.0), 1.0)
        ctq = 0.0  # (C^T dq)_i
        for j in range(n):
            ctq += coriolis[j, i] * dq[j]
        level = coulomb[i] + load[i] * abs(tau_t[i])
        u[i] = tau_t[i] - viscous[i] * dq[i] - level * sign - gravity[i] + ctq


@njit(cache=True)
def _residual_step(tau_t, dq, gravity, coriolis, mass, viscous, coulomb, load, inv_smoothing,
                   tanh_sign, p0, u, history, integral, r, gain, dt, differenced, alpha):
    """One tick of the discrete residual (eqs. 11, 14; module docstring).

    ``u_k`` from ``_known_input``.  With ideal sensors (not ``differenced``,
    ``alpha = 1``) ``I_k = I_{k-1} + T ((u_{k-1} + u_k) / 2 + r_{k-1})``.  With
    a drive's velocity (module docstring, "Velocity from a drive") ``u`` is
    split into the sampled part ``s = tau_t - G`` and the part computed from
    the measured velocity ``v = u - s`` (already seen through the drive's
    filter): the integrand is ``F(A A s) + A v`` (``A`` the two-sample mean, one
    ``A`` less without differencing, ``F`` the first-order filter
    ``w += alpha (. - w)``).  Then ``r_k = K_I (M(q_k) dq_k - p_0 - I_k)``.
    ``history`` (5, n) rows ``s_{k-1}``, ``s_{k-2}``, ``w_{k-1}``, ``v_{k-1}``,
    ``u_{k-1}``; ``integral`` and ``r`` (holding ``r_{k-1}`` on entry) are
    updated in place.
    """
    _known_input(tau_t, dq, gravity, coriolis, viscous, coulomb, load, inv_smoothing, tanh_sign, u)
    n = r.shape[0]
    drive = differenced or alpha < 1.0
    for i in range(n):
        if drive:
            s = tau_t[i] - gravity[i]
            v = u[i] - s
            if differenced:
                a = 0.25 * (history[1, i] + 2.0 * history[0, i] + s)
            else:
                a = 0.5 * (history[0, i] + s)
            history[2, i] += alpha * (a - history[2, i])
            integral[i] += dt * (history[2, i] + 0.5 * (history[3, i] + v) + r[i])
            history[1, i] = history[0, i]
            history[0, i] = s
            history[3, i] = v
        else:  # the ideal sensors: the plain trapezoid
            integral[i] += 0.5 * dt * (history[4, i] + u[i]) + dt * r[i]
        history[4, i] = u[i]
    for i in range(n):
        p = 0.0  # momentum p = M dq (eq. 11)
        for j in range(n):
            p += mass[i, j] * dq[j]
        r[i] = gain * (p - p0[i] - integral[i])


@njit(cache=True)
def _residual_step_bound(t, tau_t, dq, gravity, coriolis, mass, tanh_sign, gain, dt,
                         differenced, alpha):
    """``_residual_step`` with the observer's own arrays bound in ``t``
    (``controller.bound_arrays``; rows: viscous, coulomb, load, inv_smoothing,
    p0, u, history, integral, r)."""
    _residual_step(tau_t, dq, gravity, coriolis, mass, f8_1d(t, 0), f8_1d(t, 1), f8_1d(t, 2),
                   f8_1d(t, 3), tanh_sign, f8_1d(t, 4), f8_1d(t, 5), f8_2d(t, 6), f8_1d(t, 7),
                   f8_1d(t, 8), gain, dt, differenced, alpha)


@njit(cache=True)
def _damped_wrench(jac, r, w0_sq, lambda_sq, out):
    """Eq. (17), ``F = pinv(J^T) r = (J J^T + lambda^2 I)^-1 J r`` [N, N m].

    ``lambda^2 = lambda_max^2 (1 - w^2 / w_0^2)`` while the manipulability
    ``w = sqrt(det(J J^T))`` is below ``w_0``, else zero (module docstring).
    """
    rows, cols = jac.shape
    a = np.empty((rows, rows))
    low = np.empty((rows, rows))
    b = np.empty(rows)
    for i in range(rows):
        s = 0.0
        for k in range(cols):
            s += jac[i, k] * r[k]
        b[i] = s
    gram(jac, a)
    # w^2 = det(J J^T) = prod(diag(L))^2; 0 where J J^T is singular.
    det = 0.0
    if cholesky_factor(a, low):
        det = cholesky_det(low)
        cholesky_solve(low, b, out)
    if det < w0_sq:
        damping = lambda_sq * (1.0 - det / w0_sq)
        for i in range(rows):
            a[i, i] += damping
        cholesky_factor(a, low)  # positive definite: damping > 0
        cholesky_solve(low, b, out)


@njit(cache=True)
def _estimate_step(jac, q, r, w0_sq, lambda_sq, out, q_seen):
    """``_damped_wrench`` into the estimate ``out``, remembering ``q`` in ``q_seen``."""
    _damped_wrench(jac, r, w0_sq, lambda_sq, out)
    for i in range(q.shape[0]):
        q_seen[i] = q[i]


@njit(cache=True)
def _same_values(a, b):
    """``a == b`` element by element for two vectors of one length (NaN never equal)."""
    for i in range(a.shape[0]):
        if not a[i] == b[i]:
            return False
    return True


@dataclass(frozen=True)
class ObserverParameters:
    """Settings of the momentum observer.

    Attributes:
        gain: observer gain K_I [1/s] (= bandwidth [rad/s]) of eqs. (14)-(15),
            the same on every joint; positive with ``gain * dt < 1``.
        dt: control period T [s].
        torque_cutoff_hz: cut-off [Hz] of the 4th-order Butterworth filter on
            the residual (the paper's torque filter, applied consistently, see
            the module docstring), or None (default) for no filter.  The
            paper's value is ``PAPER_TORQUE_CUTOFF_HZ`` (3 Hz).  Off by
            default because the observer itself is already a first-order
            low-pass at K_I (16 Hz at 100 1/s) that brings the 0.05 N m sensor
            noise to ~0.1 N at {E}, while 3 Hz adds ~0.14 s of group delay:
            on 1 s force ramps that lag alone is ~5 % RMS of the peak against
            ~0.4 % without it (held Gen3 plant, identified model).
        damping_threshold: manipulability ``w_0`` [m^3] below which the
            pseudoinverse of eq. (17) is damped (the Gen3's home pose has
            w ~ 0.075).
        max_damping: ``lambda_max`` [m] reached at a singularity.
        velocity_differenced: the measured ``dq_k`` is the backward
            difference ``(q_k - q_{k-1}) / T`` (as a drive computes it), not
            the instantaneous velocity; the known input is then averaged the
            same way (module docstring, "Velocity from a drive").
        velocity_cutoff_hz: cut-off [Hz] of the drive's first-order low-pass
            on ``dq`` (None: none); the known input gets the same filter.
    """

    gain: float = DEFAULT_OBSERVER_GAIN
    dt: float = 1e-3
    torque_cutoff_hz: float | None = None
    damping_threshold: float = 5e-3
    max_damping: float = 0.03
    velocity_differenced: bool = False
    velocity_cutoff_hz: float | None = None

    def __post_init__(self) -> None:
        for name in ("gain", "dt", "damping_threshold", "max_damping"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise InvalidParameter(f"{name} must be a positive finite number, got {value!r}")
        if self.gain * self.dt >= 1.0:
            raise InvalidParameter(
                f"observer gain K_I * dt must be < 1 for a monotone discrete observer, "
                f"got K_I={self.gain} 1/s, dt={self.dt} s (K_I*dt={self.gain * self.dt})"
            )
        if not isinstance(self.velocity_differenced, bool):
            raise InvalidParameter(
                f"velocity_differenced must be True or False, got {self.velocity_differenced!r}")
        if self.velocity_cutoff_hz is not None:
            LowPassParameters(cutoff_hz=self.velocity_cutoff_hz, sample_rate_hz=1.0 / self.dt)
        if self.torque_cutoff_hz is not None:
            # LowPassParameters checks 0 < cutoff < Nyquist and raises VdcError.
            LowPassParameters(cutoff_hz=self.torque_cutoff_hz, sample_rate_hz=1.0 / self.dt)


class MomentumObserver:
    """Discrete generalized-momentum observer (eqs. 11, 14-17) at {E}.

    Args:
        arm: the controller's model (nominal, or built with identified
            inertial parameters by ``identification.model_with_parameters``).
        params: gain, period and filter settings.
        friction: the fixed link-side friction model (eq. 8, or its
            load-dependent extension: ``JointFriction``).

    Call ``reset(q, dq)`` once, then ``update(q, dq, tau_t)`` every tick.
    """

    def __init__(
        self,
        arm: ArmModel,
        params: ObserverParameters | None = None,
        friction: JointFriction | None = None,
    ) -> None:
        self.arm = arm
        self.params = params if params is not None else ObserverParameters()
        self.friction = friction if friction is not None else JointFriction.zero()
        if self.friction.viscous.shape != (arm.nv,):
            raise InvalidParameter(
                f"friction is for {self.friction.viscous.shape[0]} joints, arm has {arm.nv}"
            )
        self._model = arm.model
        self._data = arm.model.createData()
        self._frame = arm.tool_frame_id
        self._n = arm.nv
        self._gain = float(self.params.gain)
        self._dt = float(self.params.dt)
        self._fv = np.array(self.friction.viscous)
        self._fc = np.array(self.friction.coulomb)
        self._mu = np.array(self.friction.load)
        self._inv_vs = np.broadcast_to(
            1.0 / np.asarray(self.friction.smoothing_velocity, dtype=float), (self._n,)
        ).copy()
        self._tanh = self.friction.sign_shape == "tanh"
        self._w0_sq = float(self.params.damping_threshold) ** 2
        self._lambda_sq = float(self.params.max_damping) ** 2
        self._filter = (
            None
            if self.params.torque_cutoff_hz is None
            else ButterworthLowPass(
                LowPassParameters(self.params.torque_cutoff_hz, sample_rate_hz=1.0 / self._dt),
                self._n,
            )
        )
        self._p0 = np.zeros(self._n)
        self._integral = np.zeros(self._n)
        # Past samples of the known input and the filter state (_residual_step).
        self._history = np.zeros((5, self._n))
        self._differenced = bool(self.params.velocity_differenced)
        self._velocity_alpha = (1.0 if self.params.velocity_cutoff_hz is None else
                                1.0 - math.exp(-2.0 * math.pi * self.params.velocity_cutoff_hz
                                               * self._dt))
        self._u = np.zeros(self._n)
        self._r_raw = np.zeros(self._n)
        # Bound once for the tick's kernel (only ever written in place).
        self._arrays = ArrayTable(self._fv, self._fc, self._mu, self._inv_vs, self._p0, self._u,
                                  self._history, self._integral, self._r_raw)
        self._r = self._r_raw
        self._wrench = np.zeros(6)
        # q at which update() solved eq. 17 (NaN: none yet), for wrench(q).
        self._wrench_q = np.full(self._n, np.nan)
        self._ready = False

    # ------------------------------------------------------------------ state
    @property
    def estimate(self) -> np.ndarray:
        """Latest F_e_hat (6,) at {E} in world axes [N, N m], from ``update`` (copy)."""
        return self._wrench.copy()

    # ------------------------------------------------------------------ terms
    def _input(self, q: np.ndarray, dq: np.ndarray, tau_t: np.ndarray, u: np.ndarray) -> None:
        """u = tau_t - tau_f - beta with beta = G - C^T dq (eq. 13) [N m], in place."""
        model, data = self._model, self._data
        _known_input(
            tau_t, dq, pin.computeGeneralizedGravity(model, data, q),
            pin.computeCoriolisMatrix(model, data, q, dq),
            self._fv, self._fc, self._mu, self._inv_vs, self._tanh, u,
        )

    def _momentum(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return pin.crba(self._model, self._data, q) @ dq

    def reset(self, q: np.ndarray, dq: np.ndarray, tau_t: np.ndarray | None = None) -> None:
        """Start at (q, dq) [rad, rad/s] with r = 0 and p_0 = M(q_0) dq_0.

        ``tau_t`` [N m], the torque measured at the same instant, seeds the
        trapezoidal integral; without it the first step uses the rigid-body
        torque ``beta + tau_f`` (i.e. assumes no external torque at start).
        """
        q = _vector7("q", q, self._n)
        dq = _vector7("dq", dq, self._n)
        self._p0[:] = self._momentum(q, dq)
        self._history[:] = 0.0
        if tau_t is not None:
            tau_t = _vector7("tau_t", tau_t, self._n)
            u = self._history[4]
            self._input(q, dq, tau_t, u)
            sampled = tau_t - pin.computeGeneralizedGravity(self._model, self._data, q)
            self._history[0:3] = sampled
            self._history[3] = u - sampled
        self._integral[:] = 0.0
        self._r_raw[:] = 0.0
        self._r = self._r_raw
        self._wrench[:] = 0.0
        self._wrench_q[:] = np.nan
        if self._filter is not None:
            self._filter.reset(0.0)
        self._ready = True

    def update(self, q: np.ndarray, dq: np.ndarray, tau_t: np.ndarray) -> np.ndarray:
        """One tick: new measurement -> residual r (7,) [N m]; sets ``estimate``.

        Args:
            q: link-side joint positions [rad].
            dq: link-side joint velocities [rad/s].
            tau_t: measured link-side joint torques [N m] (sensor, noise included).
        """
        if not self._ready:
            raise RefusedCommand("MomentumObserver.update called before reset(q, dq)")
        nd = np.ndarray
        if not (type(q) is nd and type(dq) is nd and type(tau_t) is nd):
            q, dq, tau_t = (np.asarray(a, dtype=float) for a in (q, dq, tau_t))
        if tau_t.shape != (self._n,):  # q and dq are checked by pinocchio
            raise InvalidParameter(f"tau_t must have shape ({self._n},), got {tau_t.shape}")
        model, data = self._model, self._data
        _residual_step_bound(
            self._arrays.table, tau_t, dq, pin.computeGeneralizedGravity(model, data, q),
            pin.computeCoriolisMatrix(model, data, q, dq), pin.crba(model, data, q),
            self._tanh, self._gain, self._dt, self._differenced, self._velocity_alpha,
        )
        self._r = self._r_raw if self._filter is None else self._filter.update(self._r_raw)
        jac = pin.computeFrameJacobian(model, data, q, self._frame, pin.LOCAL_WORLD_ALIGNED)
        _estimate_step(jac, q, self._r, self._w0_sq, self._lambda_sq, self._wrench,
                       self._wrench_q)
        return self._r.copy()

    # ----------------------------------------------------------------- eq. 17
    def _wrench_from_residual(self, q: np.ndarray, r: np.ndarray, out: np.ndarray) -> np.ndarray:
        jac = pin.computeFrameJacobian(
            self._model, self._data, q, self._frame, pin.LOCAL_WORLD_ALIGNED
        )
        # One Cholesky factorisation gives both the solution and det(J J^T).
        _damped_wrench(jac, r, self._w0_sq, self._lambda_sq, out)
        return out

    def wrench(self, q: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        """F_e_hat = pinv(J(q)^T) r (eq. 17): wrench at {E}, world axes [N, N m].

        Args:
            q: joint positions [rad] at which J is evaluated.
            r: joint torques [N m]; the latest residual by default.
        """
        if (r is None and type(q) is np.ndarray and q.shape == self._wrench_q.shape
                and _same_values(q, self._wrench_q)):
            # The same q and residual as the last update: eq. 17 is solved.
            return self._wrench.copy()
        q = _vector7("q", q, self._n)
        r = self._r if r is None else _vector7("r", r, self._n)
        return self._wrench_from_residual(q, r, np.empty(6))
