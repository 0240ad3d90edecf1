"""Joint friction (eq. 8) by least squares: what the observer subtracts.

The paper tracks predefined trajectories, records q, dq and the joint torque
and fits ``f_v dq + f_c sgn(dq)`` (footnote 2, section 5.1) to what the
rigid-body model does not explain. It is *not* the adaptive friction of the
VDC joint controller (eq. 38).
"""

from __future__ import annotations

import numpy as np
from scipy import optimize

from ..errors import InvalidParameter
from ..observer import JointFriction, smoothed_sign
from ._checks import _check_shape, _compact, _same_length, _samples, _smoothing

#: Upper bound of the fitted load coefficient mu [-]. The regressor
#: ``|tau_t| sgn(dq)`` holds the measured torque itself, friction included: on a
#: light joint whose torque is mostly its own friction, ``mu = 1`` would "explain"
#: every sample and make the observer blind to external torque there. Strain-wave
#: gears' load-dependent Coulomb friction is a few per cent of the load, so the
#: bound sits well above the physical values and far below the circular one.
MAX_LOAD_FRICTION = 0.1


def identify_friction(
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    tau_model: np.ndarray | None = None,
    *,
    smoothing_velocity: float | np.ndarray = 0.01,
    min_speed: float = 0.0,
    sign_shape: str = "tanh",
    load_dependent: bool | np.ndarray = False,
    load_torque: np.ndarray | None = None,
) -> JointFriction:
    """Per-joint least squares of eq. (8) on the unexplained torque.

    Fits ``tau - tau_model = f_v dq + f_c sgn_s(dq)`` joint by joint, with
    ``f_v, f_c >= 0`` (non-negative least squares) and ``sgn_s`` the
    smoothed sign of ``JointFriction`` (``sign_shape``, ``smoothing_velocity``).
    ``load_dependent`` adds ``mu |tau| sgn_s(dq)`` (``0 <= mu <=
    MAX_LOAD_FRICTION``), the Coulomb level growing with the measured torque
    (``JointFriction.load``), on all joints or on those of a mask (n,). ``load_torque`` (N, n) [N m], if given, stands
    for ``tau`` in that column: the measured torque holds the friction itself,
    so on a light joint its own friction would seem to grow with the load
    (an errors-in-variables bias); a rigid-body torque computed from the
    measured motion holds none.

    Args:
        q: joint positions (N, n) [rad] (only checked; eq. 8 depends on dq).
        dq: joint velocities (N, n) [rad/s].
        tau: measured link-side joint torques (N, n) [N m].
        tau_model: the rigid-body torque ``M ddq + C dq + G`` of the model at
            the same samples (N, n) [N m]; zeros if None.
        smoothing_velocity: the sign smoothing [rad/s] the observer will use
            (see ``JointFriction``), so that the fit matches the model; a
            number or one value per joint.
        min_speed: samples with ``|dq_i| < min_speed`` [rad/s] are left out
            for joint i (near rest the Coulomb torque is static friction,
            anything in [-f_c, f_c], which eq. 8 does not describe).
    """
    if np.ndim(dq) != 2:
        raise InvalidParameter(f"dq must have shape (N, n), got {np.shape(dq)}")
    n = np.shape(dq)[1]
    dq = _samples("dq", dq, n)
    q = _samples("q", q, n)
    tau = _samples("tau", tau, n)
    tau_model = np.zeros_like(tau) if tau_model is None else _samples("tau_model", tau_model, n)
    _same_length(q=q, dq=dq, tau=tau, tau_model=tau_model)
    vs = _smoothing(smoothing_velocity, n)
    _check_shape(sign_shape)
    if not (np.isfinite(min_speed) and min_speed >= 0):
        raise InvalidParameter(f"min_speed must be >= 0, got {min_speed!r}")
    residual = tau - tau_model
    load_torque = tau if load_torque is None else _samples("load_torque", load_torque, n)
    loaded = np.broadcast_to(np.asarray(load_dependent, dtype=bool), (n,))
    viscous = np.zeros(n)
    coulomb = np.zeros(n)
    load = np.zeros(n)
    for i in range(n):
        keep = np.abs(dq[:, i]) >= min_speed
        if np.count_nonzero(keep) < 3:
            raise InvalidParameter(f"joint {i + 1}: fewer than 3 samples faster than {min_speed} rad/s")
        v = dq[keep, i]
        sign = smoothed_sign(v, 1.0 / vs[i], sign_shape)
        columns = [v, sign] + ([np.abs(load_torque[keep, i]) * sign] if loaded[i] else [])
        a = np.column_stack(columns)
        # Scale the columns so that NNLS sees a well-conditioned problem.
        scale = np.maximum(np.linalg.norm(a, axis=0), 1e-12)
        if loaded[i]:
            upper = np.array([np.inf, np.inf, MAX_LOAD_FRICTION * scale[2]])
            x = optimize.lsq_linear(a / scale, residual[keep, i], bounds=(0.0, upper)).x
        else:
            x, _ = optimize.nnls(a / scale, residual[keep, i])
        x = x / scale
        viscous[i], coulomb[i] = x[:2]
        if loaded[i]:
            load[i] = x[2]
    return JointFriction(viscous, coulomb, _compact(vs), sign_shape,
                         load if loaded.any() else None)
