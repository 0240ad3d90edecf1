"""The admittance law: required tool velocity with compliance (eqs. 18-23).

Target behaviour per translational axis (eq. 18), with the wrench convention
of this project (see below)::

    f_e - f_d = M_d (x_ddot - xd_ddot) + D_d (x_dot - xd_dot) + K_d (x - x_d)

realised by the required tool velocity (eq. 19) with the gains of eq. (20)::

    xr_dot = xd_dot + La (x_d - x) + Lb (xd_ddot - x_ddot) + Lc (f_e - f_d)
    Lc = D_d^-1 ,  La = K_d D_d^-1 ,  Lb = M_d D_d^-1

When the inner VDC loop tracks ``xr_dot`` exactly, ``x_dot = xr_dot`` and the
two are the same equation (eq. 22).

Wrench sign convention
----------------------
``f_e`` and ``f_d`` here are wrenches applied **to the robot** at {E}, in
world axes (force [N], moment about {E} [N m]): what the plant's ground truth,
the wrist F/T sensor and the momentum observer (eq. 9, ``tau + J^T F_e``)
report.  The paper's eqs. (5), (18), (19) use the opposite sign (``E F_e`` is
the wrench the object exerts on the environment, Definition 1), so its
``f_d - f_e`` is ``f_e - f_d`` here.  A push of +10 N along x therefore moves
the tool +10 N / K_d along x.

Orientation
-----------
* ``"hold"`` (section 5.3 and the first experiment of 5.2): a proportional
  law ``w_r = w_d + K_hold e_R`` with ``e_R`` the rotation vector from the
  actual to the desired orientation (world axes); the inner VDC loop supplies
  the damping, so the pair acts like the paper's PD on orientation.
* ``"compliant"`` (second experiment of 5.2): the same law as (19) with
  torques, ``w_r = w_d + La_rot e_R + Lb_rot (al_d - al) + Lc_rot (n_e - n_d)``
  with ``La_rot = K_rot / D_rot`` etc.

Both are the same formula with different rotational Lambdas (hold:
``La = K_hold, Lb = Lc = 0``), so one blending mechanism serves both.

Forms
-----
* ``"required_velocity"`` (the paper): eq. (19) as above.  Its
  ``Lb (xd_ddot - x_ddot)`` term feeds back a measured acceleration, which
  only exists filtered (5 Hz Butterworth): the filter's lag is a phase error
  of the rendered admittance that grows with frequency and with
  ``Lambda_b`` (README, "Where we depart from the paper").
* ``"virtual_model"`` (the standard alternative, as in ros2_controllers'
  ``admittance_controller``): integrate a virtual mass-spring-damper driven
  by the measured wrench, per translational axis, one semi-implicit Euler
  step per tick::

      a_c = xd_ddot + (f_e - f_d - D_d (v_c - xd_dot) - K_d (x_c - x_d)) / M_d
      v_c <- v_c + dt a_c ,   x_c <- x_c + dt v_c

  and track it: ``xr_dot = v_c + k_t (x_c - x)`` with ``k_t =
  virtual_tracking_gain``.  When the inner loop tracks, ``x = x_c`` renders
  eq. (18) exactly, and no measured acceleration enters.  Rotation keeps
  the law of eq. (19) (``orientation``).  ``M_d > 0`` is required.
  With ``virtual_lead = tau > 0`` the law tracks the model's first-order
  prediction ``tau`` ahead, ``x_c + tau v_c`` and ``v_c + tau a_c``: a force
  that reaches the model ``tau`` late (an observer's ``1 / K_I``, a
  filter's group delay) then moves the tool on time at low frequency.

Bumpless parameter changes
--------------------------
A jump of a Lambda makes ``xr_dot`` jump, and with it the required joint
velocity, its derivative (which enters the inertial feed-forward) and the
velocity-feedback terms ``K (V_r - V)``: a torque step.  :class:`AdmittanceLaw`
therefore never switches the Lambdas at once.  ``set_parameters`` starts a
*blend*: every Lambda moves from its current value to the new one along a
smoothstep ``3u^2 - 2u^3`` over ``blend_time`` (80 ms by default), which
keeps ``xr_dot`` continuous with a continuous derivative.  A new change
during a blend starts from wherever the blend is.  During the blend the
Lambdas are an interpolation, not the exact (20) of either parameter set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import InvalidParameter

ORIENTATION_MODES = ("hold", "compliant")
#: How the translational admittance is realised (module docstring, "Forms").
ADMITTANCE_FORMS = ("required_velocity", "virtual_model")


def _axes(name: str, value) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(f"{name} must be 3 numbers, got {value!r}") from exc
    if arr.shape != (3,):
        raise InvalidParameter(f"{name} must have shape (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be finite, got {arr}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class AdmittanceParameters:
    """Desired admittance per Cartesian axis (eq. 18, Table 1).

    Attributes:
        M_d: desired inertia for x/y/z translation (3,) [N s^2/m = kg], >= 0.
        D_d: desired damping (3,) [N s/m], > 0 (Lc = 1/D_d).
        K_d: desired stiffness (3,) [N/m], >= 0 (0 = free drag).
        M_rot: rotational inertia about world x/y/z (3,) [N m s^2/rad], >= 0
            (used in ``"compliant"`` mode).
        D_rot: rotational damping (3,) [N m s/rad], > 0.
        K_rot: rotational stiffness (3,) [N m/rad], >= 0.
        orientation: ``"hold"`` or ``"compliant"``.
        hold_gain: proportional gain of the orientation hold (3,) [1/s], >= 0.
        compliant_axes: in ``"compliant"`` mode, which world rotation axes
            (x, y, z) follow the rotational admittance; the others are held
            with ``hold_gain`` (section 5.2 makes only x compliant).
        form: ``"required_velocity"`` (eq. 19) or ``"virtual_model"``
            (module docstring, "Forms"); the latter needs ``M_d > 0``.
        virtual_tracking_gain: ``k_t`` of the virtual-model form [1/s], > 0.
        virtual_lead: ``tau`` [s] in [0, 0.05): the virtual-model form tracks
            the model's state ``tau`` ahead, ``x_c + tau v_c`` and
            ``v_c + tau a_c``, to cancel a known lag of the force estimate
            and of the tracking (module docstring, "Forms").
    """

    M_d: np.ndarray
    D_d: np.ndarray
    K_d: np.ndarray
    M_rot: np.ndarray = (0.15, 0.15, 0.15)
    D_rot: np.ndarray = (1.5, 1.5, 1.5)
    K_rot: np.ndarray = (0.0, 0.0, 0.0)
    orientation: str = "hold"
    hold_gain: np.ndarray = (10.0, 10.0, 10.0)
    compliant_axes: tuple[bool, bool, bool] = (True, True, True)
    form: str = "required_velocity"
    virtual_tracking_gain: float = 30.0
    virtual_lead: float = 0.0

    def __post_init__(self) -> None:
        axes = tuple(self.compliant_axes)
        if len(axes) != 3 or not all(isinstance(a, (bool, np.bool_)) for a in axes):
            raise InvalidParameter(f"compliant_axes must be three booleans, got {self.compliant_axes!r}")
        object.__setattr__(self, "compliant_axes", tuple(bool(a) for a in axes))
        for name in ("M_d", "D_d", "K_d", "M_rot", "D_rot", "K_rot", "hold_gain"):
            arr = _axes(name, getattr(self, name))
            if name in ("D_d", "D_rot"):
                if np.any(arr <= 0):
                    raise InvalidParameter(f"{name} must be > 0 on every axis, got {arr}")
            elif np.any(arr < 0):
                raise InvalidParameter(f"{name} must be >= 0 on every axis, got {arr}")
            object.__setattr__(self, name, arr)
        if self.orientation not in ORIENTATION_MODES:
            raise InvalidParameter(
                f"orientation must be one of {ORIENTATION_MODES}, got {self.orientation!r}"
            )
        if self.form not in ADMITTANCE_FORMS:
            raise InvalidParameter(f"form must be one of {ADMITTANCE_FORMS}, got {self.form!r}")
        if self.form == "virtual_model" and np.any(self.M_d <= 0):
            raise InvalidParameter(f"M_d must be > 0 on every axis for form 'virtual_model', "
                                   f"got {self.M_d}")
        k_t = self.virtual_tracking_gain
        if not (isinstance(k_t, (int, float)) and np.isfinite(k_t) and k_t > 0):
            raise InvalidParameter(f"virtual_tracking_gain must be a finite number > 0 [1/s], "
                                   f"got {k_t!r}")
        object.__setattr__(self, "virtual_tracking_gain", float(k_t))
        lead = self.virtual_lead
        if not (isinstance(lead, (int, float)) and np.isfinite(lead) and 0.0 <= lead < 0.05):
            raise InvalidParameter(f"virtual_lead must be a number in [0, 0.05) [s], got {lead!r}")
        object.__setattr__(self, "virtual_lead", float(lead))

    # Eq. (20), translation.
    @property
    def Lambda_a(self) -> np.ndarray:
        """``K_d D_d^-1`` (3,) [1/s]."""
        return self.K_d / self.D_d

    @property
    def Lambda_b(self) -> np.ndarray:
        """``M_d D_d^-1`` (3,) [s]."""
        return self.M_d / self.D_d

    @property
    def Lambda_c(self) -> np.ndarray:
        """``D_d^-1`` (3,) [m/(N s)]."""
        return 1.0 / self.D_d

    def lambdas(self) -> np.ndarray:
        """(3, 6): rows ``La, Lb, Lc``; columns x, y, z translation then rotation.

        The rotational columns follow ``orientation``: ``(hold_gain, 0, 0)``
        in hold mode, ``(K_rot, M_rot, 1) / D_rot`` in compliant mode.  In
        the virtual-model form the translational columns are ``(k_t, 0, 0)``
        (the law then tracks the virtual model's ``x_c``, ``v_c``).
        """
        out = np.zeros((3, 6))
        if self.form == "virtual_model":  # xr_dot = v_c + k_t (x_c - x)
            out[0, :3] = self.virtual_tracking_gain
        else:
            out[0, :3] = self.Lambda_a
            out[1, :3] = self.Lambda_b
            out[2, :3] = self.Lambda_c
        out[0, 3:] = self.hold_gain
        if self.orientation == "compliant":
            c = np.array(self.compliant_axes)
            out[0, 3:] = np.where(c, self.K_rot / self.D_rot, self.hold_gain)
            out[1, 3:] = np.where(c, self.M_rot / self.D_rot, 0.0)
            out[2, 3:] = np.where(c, 1.0 / self.D_rot, 0.0)
        return out

    def with_rotation_compliance(self, axes: tuple[bool, bool, bool]) -> "AdmittanceParameters":
        """Compliant orientation about the chosen world axes, the rest held."""
        return self.replace(orientation="compliant", compliant_axes=tuple(axes))

    def replace(self, **changes) -> "AdmittanceParameters":
        """A copy with some fields changed (validated again)."""
        fields = {k: getattr(self, k) for k in (
            "M_d", "D_d", "K_d", "M_rot", "D_rot", "K_rot", "orientation", "hold_gain",
            "compliant_axes", "form", "virtual_tracking_gain", "virtual_lead")}
        fields.update(changes)
        return AdmittanceParameters(**fields)


def required_tool_velocity(xd_dot: np.ndarray, x_d: np.ndarray, x: np.ndarray,
                           xd_ddot: np.ndarray, x_ddot: np.ndarray, f_d: np.ndarray,
                           f_e: np.ndarray, Lambda_a: np.ndarray, Lambda_b: np.ndarray,
                           Lambda_c: np.ndarray) -> np.ndarray:
    """Eq. (19): ``xd_dot + La (x_d - x) + Lb (xd_ddot - x_ddot) + Lc (f_e - f_d)``.

    All arguments are per-axis arrays of one shape (diagonal Lambdas);
    ``f_e, f_d`` are applied *to* the robot (module docstring) [N];
    positions [m], velocities [m/s], accelerations [m/s^2].
    Returns the required tool velocity [m/s].
    """
    return xd_dot + Lambda_a * (x_d - x) + Lambda_b * (xd_ddot - x_ddot) + Lambda_c * (f_e - f_d)


@njit(cache=True)
def required_twist(lam, position_error, orientation_error, v_d, w_d, acc_d, acc, wrench_error,
                   out) -> None:
    """Eq. (19) for translation and orientation into ``out`` (6,), world axes.

    ``out = [v_d; w_d] + La [x_d - x; e_R] + Lb (acc_d - acc) + Lc (f_e - f_d)``
    with the rows ``La, Lb, Lc`` of ``lam`` (3, 6) (``AdmittanceParameters.lambdas``).
    """
    for i in range(3):
        out[i] = v_d[i] + lam[0, i] * position_error[i]
        out[3 + i] = w_d[i] + lam[0, 3 + i] * orientation_error[i]
    for i in range(6):
        out[i] += lam[1, i] * (acc_d[i] - acc[i])
        out[i] += lam[2, i] * wrench_error[i]


@njit(cache=True)
def virtual_model_step(state, m_d, d_d, k_d, x_d, xd_dot, xd_ddot, force_error, dt) -> None:
    """One tick of the virtual mass-spring-damper (module docstring, "Forms").

    ``state`` (3, 3) rows ``x_c`` [m], ``v_c`` [m/s], advanced in place, and
    ``a_c`` [m/s^2], the acceleration of the step;
    ``m_d, d_d, k_d`` (3,) desired admittance; ``force_error`` = the force part
    of ``f_e - f_d`` (3,) [N]; ``dt`` [s].  Semi-implicit Euler.
    """
    for i in range(3):
        a = xd_ddot[i] + (force_error[i] - d_d[i] * (state[1, i] - xd_dot[i])
                          - k_d[i] * (state[0, i] - x_d[i])) / m_d[i]
        state[2, i] = a
        state[1, i] += dt * a
        state[0, i] += dt * state[1, i]


def _smoothstep(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


class AdmittanceLaw:
    """Eq. (19) for translation and orientation, with bumpless gain changes.

    Args:
        params: initial admittance parameters.
        dt: control period [s].
        blend_time: duration of a parameter blend [s] (0 switches at once).
    """

    def __init__(self, params: AdmittanceParameters, dt: float = 1e-3,
                 blend_time: float = 0.08) -> None:
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
        if not (np.isfinite(dt) and dt > 0):
            raise InvalidParameter(f"dt must be positive, got {dt}")
        if not (np.isfinite(blend_time) and blend_time >= 0):
            raise InvalidParameter(f"blend_time must be >= 0, got {blend_time}")
        self.dt = float(dt)
        self.blend_time = float(blend_time)
        self.params = params
        self._from = params.lambdas()
        self._to = self._from.copy()
        self._t = self.blend_time
        self.current = self._from.copy()
        self._v_r = np.zeros(6)
        self.virtual_state = np.zeros((3, 3))  # x_c [m], v_c [m/s], a_c [m/s^2]
        self._target = np.zeros((2, 3))  # what the law tracks: x_c, v_c led by virtual_lead
        self._zero3 = np.zeros(3)

    def reset_virtual_model(self, x: np.ndarray, v: np.ndarray) -> None:
        """Start the virtual model at the tool position ``x`` [m], velocity ``v`` [m/s]."""
        self.virtual_state[0] = x
        self.virtual_state[1] = v
        self.virtual_state[2] = 0.0

    def virtual_target(self, x_d: np.ndarray, xd_dot: np.ndarray, xd_ddot: np.ndarray,
                       force_error: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance the virtual model one tick; returns ``(x_c + tau v_c, v_c + tau a_c, 0)``
        (``tau = virtual_lead``), the position, velocity and acceleration the
        law then tracks [m, m/s, m/s^2].

        Args: desired ``x_d`` [m], ``xd_dot`` [m/s], ``xd_ddot`` [m/s^2] and the
        force part of ``f_e - f_d`` [N], all (3,) world axes.
        """
        p = self.params
        state = self.virtual_state
        virtual_model_step(state, p.M_d, p.D_d, p.K_d, x_d, xd_dot, xd_ddot, force_error, self.dt)
        if p.virtual_lead == 0.0:
            return state[0], state[1], self._zero3
        target = self._target
        np.multiply(state[1:3], p.virtual_lead, out=target)
        target += state[0:2]
        return target[0], target[1], self._zero3

    def set_parameters(self, params: AdmittanceParameters) -> None:
        """Blend toward new parameters (module docstring)."""
        if not isinstance(params, AdmittanceParameters):
            raise InvalidParameter(f"expected AdmittanceParameters, got {type(params).__name__}")
        self.params = params
        self._from = self.current.copy()
        self._to = params.lambdas()
        self._t = 0.0
        if self.blend_time == 0.0:
            self.current[:] = self._to
            self._t = 0.0

    @property
    def blending(self) -> bool:
        return self._t < self.blend_time

    def required_velocity(self, position_error: np.ndarray, orientation_error: np.ndarray,
                          v_d: np.ndarray, w_d: np.ndarray, acc_d: np.ndarray,
                          acc: np.ndarray, wrench_error: np.ndarray) -> np.ndarray:
        """Required tool twist ``[xr_dot; w_r]`` in world axes (6,), then advance the blend.

        Args:
            position_error: ``x_d - x`` [m] (3,).
            orientation_error: rotation vector from the actual to the desired
                orientation, world axes [rad] (3,).
            v_d, w_d: desired linear [m/s] and angular [rad/s] velocity (3,).
            acc_d: desired ``[xd_ddot; al_d]`` (6,) [m/s^2, rad/s^2].
            acc: measured (filtered) ``[x_ddot; al]`` (6,).
            wrench_error: ``f_e - f_d`` applied to the robot at {E} (6,) [N, N m].
        """
        out = self._v_r
        args = [np.asarray(a, dtype=float) for a in (
            position_error, orientation_error, v_d, w_d, acc_d, acc, wrench_error)]
        shapes = [(3,), (3,), (3,), (3,), (6,), (6,), (6,)]
        if any(a.shape != s for a, s in zip(args, shapes)):
            raise InvalidParameter(f"required_velocity: expected shapes {shapes}, "
                           f"got {[a.shape for a in args]}")
        required_twist(self.current, *args, out)
        self.advance()
        return out

    def advance(self) -> None:
        """One tick of the blend (``required_velocity`` calls it; a caller that
        evaluates eq. 19 with ``required_twist`` and ``current`` calls it itself)."""
        if self._t >= self.blend_time:
            return
        self._t += self.dt
        if self.blend_time > 0:
            s = _smoothstep(self._t / self.blend_time)
            np.multiply(self._to - self._from, s, out=self.current)
            self.current += self._from
        else:
            self.current[:] = self._to
