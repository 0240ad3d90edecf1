"""Inertial parameters (and friction) by regularised least squares.

Linear in the 10 parameters per body of pinocchio's joint-torque regressor
(``tau = Y(q, dq, ddq) pi``, ``pi_i = [m, m c, I_origin (xx, xy, yy, xz, yz,
zz)]`` in the joint frame). Only a subset of the 70 parameters is
identifiable (base parameters), so the fit is regularised toward the nominal
values (a Gaussian prior, i.e. a MAP estimate): identifiable combinations
follow the data, the rest stay nominal. ``identify_dynamics`` fits the
inertial and friction parameters in one least squares, which avoids the bias
a two-step fit gets from inertial errors that correlate with dq.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg
from scipy import optimize

from ..errors import InvalidParameter
from ..model import ArmModel, RigidBodyParameters
from ..observer import JointFriction, smoothed_sign
from .consistent_fit import consistent_solve
from .friction import MAX_LOAD_FRICTION
from ._checks import (N_BODY_PARAMETERS, _check_shape, _compact, _positive, _same_length, _samples,
                      _smoothing)


def nominal_parameters(arm: ArmModel) -> np.ndarray:
    """The model's inertial parameters (n, 10) in pinocchio's order."""
    model = arm.model
    return np.array([model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)])


def _prior_std(pi0: np.ndarray, relative_std: float, com_std: float) -> np.ndarray:
    """Prior standard deviation of each inertial parameter (n, 10).

    A mass error of ``relative_std`` and a centre-of-mass error of ``com_std``
    [m] per axis, propagated to the first and second moments about the joint
    frame origin, plus the relative error on the moments themselves.
    """
    std = np.empty_like(pi0)
    for i, p in enumerate(pi0):
        m = max(p[0], 1e-3)
        c = p[1:4] / m
        std[i, 0] = relative_std * m
        std[i, 1:4] = relative_std * np.abs(p[1:4]) + m * com_std
        # Second moments: |d(m c c^T)| ~ m (2 |c| com_std + com_std^2), and a
        # floor of relative_std times the mean diagonal for the off-diagonals.
        lever = m * (2.0 * np.linalg.norm(c) * com_std + com_std**2)
        floor = relative_std * np.mean(p[[4, 6, 9]])
        std[i, 4:] = relative_std * np.abs(p[4:]) + lever + floor
    return std


@dataclass(frozen=True, eq=False)
class DynamicsFit:
    """Result of ``identify_dynamics`` / ``DynamicsLeastSquares.fit``.

    Attributes:
        inertial: identified inertial parameters (n, 10), pinocchio's order
            (``[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` about the
            joint frame origin) [kg, kg m, kg m^2].
        friction: identified link-side friction (eq. 8, or load-dependent).
        residual_rms: RMS of the fit residual per joint [N m].
        nominal_residual_rms: RMS per joint of the same data against the
            nominal model with no friction [N m] (for comparison).
        rank: numerical rank of the stacked regressor (inertial columns).
    """

    inertial: np.ndarray
    friction: JointFriction
    residual_rms: np.ndarray
    nominal_residual_rms: np.ndarray
    rank: int


def regressor_rows(
    arm: ArmModel, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> np.ndarray:
    """Stacked joint-torque regressor (N*n, 10 n) [-] of ``tau = Y pi``."""
    model = arm.model
    data = model.createData()
    n = model.nv
    rows = np.empty((q.shape[0] * n, N_BODY_PARAMETERS * (model.njoints - 1)))
    for k in range(q.shape[0]):
        rows[k * n : (k + 1) * n] = pin.computeJointTorqueRegressor(
            model, data, q[k], dq[k], ddq[k]
        )
    return rows


class DynamicsLeastSquares:
    """Joint least squares of inertial and friction parameters (eqs. 8, 9).

    Solves, for ``pi`` (n x 10) and ``f_v, f_c >= 0`` (n each)::

        min |Y(q, dq, ddq) pi + f_v dq + f_c sgn_s(dq) - tau|^2 / sigma_tau^2
            + sum_j (pi_j - pi0_j)^2 / sigma_j^2

    and, with ``load_dependent``, also ``0 <= mu <= MAX_LOAD_FRICTION`` (n) of the Coulomb level
    ``f_c + mu |tau|`` (``JointFriction.load``): the column
    ``|tau_i| sgn_s(dq_i)`` uses ``load_torque`` (the measured torque
    itself if None; see ``identify_friction`` for why a rigid-body torque is
    the better regressor).

    where ``sigma_j`` is the prior spread of ``_prior_std`` around the
    nominal ``pi0``: a MAP estimate that leaves the non-identifiable
    combinations at their nominal values.

    The inertial block (regressor and prior) does not depend on the friction
    shape, so it is QR-factorised once here; ``fit`` then solves for one
    friction shape by projecting the 2n friction columns onto the
    complement of that block (exact block elimination), which makes a scan
    over sign smoothings cheap.

    Args:
        arm: the nominal model (prior and kinematics).
        q, dq, ddq: joint positions, velocities, accelerations (N, n)
            [rad, rad/s, rad/s^2].
        tau: measured link-side joint torques (N, n) [N m], no contact.
        torque_noise_std: expected torque misfit sigma_tau [N m] (sensor
            noise plus unmodelled effects); weighs data against prior.
        relative_std: prior relative spread of masses and moments [-].
        com_std: prior spread of each centre-of-mass coordinate [m].
        min_speed: rows (sample, joint) with ``|dq_i| < min_speed`` [rad/s]
            are left out (static friction is not eq. 8).
        regressor: ``regressor_rows(arm, q, dq, ddq)`` if already computed.
        load_torque: (N, n) [N m] the load-dependent column's torque; ``tau`` if None.
    """

    def __init__(
        self,
        arm: ArmModel,
        q: np.ndarray,
        dq: np.ndarray,
        ddq: np.ndarray,
        tau: np.ndarray,
        *,
        torque_noise_std: float = 0.1,
        relative_std: float = 0.1,
        com_std: float = 0.005,
        min_speed: float = 0.0,
        regressor: np.ndarray | None = None,
        load_torque: np.ndarray | None = None,
    ) -> None:
        n = self.n = arm.nv
        q = _samples("q", q, n)
        dq = _samples("dq", dq, n)
        ddq = _samples("ddq", ddq, n)
        tau = _samples("tau", tau, n)
        _same_length(q=q, dq=dq, ddq=ddq, tau=tau)
        sigma = self._sigma = _positive("torque_noise_std", torque_noise_std)
        _positive("relative_std", relative_std)
        _positive("com_std", com_std)
        if not (np.isfinite(min_speed) and min_speed >= 0):
            raise InvalidParameter(f"min_speed must be >= 0, got {min_speed!r}")
        pi0 = self.pi0 = nominal_parameters(arm)
        n_in = self._n_in = pi0.size
        y = regressor_rows(arm, q, dq, ddq) if regressor is None else np.asarray(regressor)
        if y.shape != (q.shape[0] * n, n_in):
            raise InvalidParameter(f"regressor must have shape ({q.shape[0] * n}, {n_in}), got {y.shape}")
        self._y = y
        self._tau = tau
        self._v = dq.reshape(-1)
        load_torque = tau if load_torque is None else _samples("load_torque", load_torque, n)
        self._abs_tau = np.abs(load_torque).reshape(-1)
        self._joint = np.tile(np.arange(n), q.shape[0])
        keep = self._keep = np.abs(self._v) >= min_speed
        if np.count_nonzero(keep) < 2 * n:
            raise InvalidParameter(f"too few samples faster than min_speed={min_speed} rad/s")
        prior_std = _prior_std(pi0, relative_std, com_std).reshape(-1)
        a1 = np.vstack([y[keep] / sigma, np.diag(1.0 / prior_std)])
        b = np.concatenate([tau.reshape(-1)[keep] / sigma, pi0.reshape(-1) / prior_std])
        self._s1 = np.maximum(np.linalg.norm(a1, axis=0), 1e-12)
        self._qmat, self._rmat = np.linalg.qr(a1 / self._s1)
        self._qtb = self._qmat.T @ b
        self._b_perp = b - self._qmat @ self._qtb
        nominal = (y @ pi0.reshape(-1)).reshape(tau.shape)
        self.nominal_residual_rms = np.sqrt(np.mean((tau - nominal) ** 2, axis=0))
        self.rank = int(np.linalg.matrix_rank(y[keep]))

    def _friction_columns(self, vs: np.ndarray, shape: str, load: np.ndarray) -> np.ndarray:
        """(rows, 2n + k): row (k, i) has dq_i, sgn_s(dq_i) and, for the k joints
        of the mask ``load``, ``|tau_i| sgn_s(dq_i)`` in joint i's columns."""
        n, v, joint = self.n, self._v, self._joint
        cols = np.zeros((v.size, 2 * n + int(load.sum())))
        rows = np.arange(v.size)
        cols[rows, joint] = v
        sign = smoothed_sign(v, 1.0 / vs[joint], shape)
        cols[rows, n + joint] = sign
        column = np.full(n, -1)
        column[load] = 2 * n + np.arange(int(load.sum()))
        loaded = load[joint]
        cols[rows[loaded], column[joint[loaded]]] = (self._abs_tau * sign)[loaded]
        return cols

    def fit(
        self, smoothing_velocity: float | np.ndarray = 0.01, sign_shape: str = "tanh",
        load_dependent: bool | np.ndarray = False, consistent: bool = False,
    ) -> DynamicsFit:
        """The MAP estimate for one friction shape (``JointFriction``'s);
        ``load_dependent`` (all joints, or a mask (n,) of joints) adds the
        Coulomb level's ``mu |tau|``.

        ``consistent``: the same cost minimised over physical bodies only
        (``consistent_fit.consistent_solve``: each body's log-Cholesky
        parameters, from the nominal model), so every body's pseudo-inertia is
        positive definite; else the linear solution, which may not be."""
        n, n_in = self.n, self._n_in
        vs = _smoothing(smoothing_velocity, n)
        _check_shape(sign_shape)
        load = np.broadcast_to(np.asarray(load_dependent, dtype=bool), (n,))
        cols = self._friction_columns(vs, sign_shape, load)
        a2 = np.vstack([cols[self._keep] / self._sigma, np.zeros((n_in, cols.shape[1]))])
        s2 = np.maximum(np.linalg.norm(a2, axis=0), 1e-12)
        a2 /= s2
        qta2 = self._qmat.T @ a2
        a2_perp = a2 - self._qmat @ qta2
        upper = np.full(cols.shape[1], np.inf)
        upper[2 * n:] = MAX_LOAD_FRICTION * s2[2 * n:]
        x2 = np.linalg.lstsq(a2_perp, self._b_perp, rcond=None)[0]
        if consistent or np.any(x2 < 0.0) or np.any(x2 > upper):
            # Physical friction: f_v, f_c >= 0, 0 <= mu <= MAX_LOAD_FRICTION (the
            # inertial block is free, so the bounded least squares on the
            # projected problem is the exact bounded solution).
            # |A x - b|^2 = |R x - Q^T b|^2 + const: the bounded solve on the small
            # triangular factor is exact and much cheaper than on the samples.
            q2, r2 = np.linalg.qr(a2_perp)
            qtb2 = q2.T @ self._b_perp
            x2 = (optimize.nnls(r2, qtb2)[0] if not load.any() else
                  optimize.lsq_linear(r2, qtb2, bounds=(0.0, upper)).x)
            if consistent:
                pi, x2, _ = consistent_solve(self._rmat, self._qtb, qta2, r2, qtb2, self._s1,
                                             self.pi0, x2, upper)
        x1 = (pi.reshape(-1) if consistent else
              scipy.linalg.solve_triangular(self._rmat, self._qtb - qta2 @ x2) / self._s1)
        x2 = x2 / s2
        inertial = x1.reshape(self.pi0.shape)
        mu = np.zeros(n)
        mu[load] = x2[2 * n:]
        friction = JointFriction(x2[:n], x2[n:2 * n], _compact(vs), sign_shape,
                                 mu if load.any() else None)
        fitted = (self._y @ x1 + cols @ x2).reshape(self._tau.shape)
        return DynamicsFit(
            inertial=inertial,
            friction=friction,
            residual_rms=np.sqrt(np.mean((self._tau - fitted) ** 2, axis=0)),
            nominal_residual_rms=self.nominal_residual_rms,
            rank=self.rank,
        )


def identify_dynamics(
    arm: ArmModel,
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    tau: np.ndarray,
    *,
    smoothing_velocity: float | np.ndarray = 0.01,
    sign_shape: str = "tanh",
    load_dependent: bool | np.ndarray = False,
    **options,
) -> DynamicsFit:
    """Joint least squares of inertial and friction parameters (eqs. 8, 9).

    One ``DynamicsLeastSquares(arm, q, dq, ddq, tau, **options)`` fit with
    the friction shape ``smoothing_velocity`` [rad/s] (a number or one per
    joint), ``sign_shape`` ("tanh" or "saturated", see ``JointFriction``)
    and, with ``load_dependent``, a Coulomb level growing with ``|tau|``.
    """
    return DynamicsLeastSquares(arm, q, dq, ddq, tau, **options).fit(
        smoothing_velocity, sign_shape, load_dependent)


def identify_inertial_parameters(
    arm: ArmModel,
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    tau: np.ndarray,
    friction: JointFriction | None = None,
    **options,
) -> np.ndarray:
    """Inertial parameters (n, 10) by regularised least squares.

    With ``friction`` given, its torque is subtracted from ``tau`` first and
    only the inertial parameters are fitted (friction columns still appear in
    the joint fit but absorb only what the given model missed); without it,
    the joint fit of ``identify_dynamics`` is used.  ``options`` go to
    ``identify_dynamics``.
    """
    if friction is not None:
        tau = np.asarray(tau, dtype=float)
        tau = tau - friction.torque(np.asarray(dq, dtype=float), tau)
    return identify_dynamics(arm, q, dq, ddq, tau, **options).inertial


def model_with_parameters(arm: ArmModel, pi: np.ndarray) -> ArmModel:
    """A copy of ``arm`` whose bodies carry the inertial parameters ``pi``.

    Args:
        arm: the model to copy (kinematics, frames and the object are kept).
        pi: (n, 10) parameters in pinocchio's order (``DynamicsFit.inertial``).

    ``links`` are recomputed from ``pi``; the object (gripper) keeps its
    nominal parameters and link 7 gets the identified joint-7 body minus the
    nominal object, since only their sum is identifiable from joint torques.
    """
    pi = np.asarray(pi, dtype=float)
    model = pin.Model(arm.model)
    if pi.shape != (model.njoints - 1, N_BODY_PARAMETERS):
        raise InvalidParameter(f"pi must have shape ({model.njoints - 1}, 10), got {pi.shape}")
    if not np.all(np.isfinite(pi)):
        raise InvalidParameter("pi contains NaN or inf")
    if np.any(pi[:, 0] <= 0):
        raise InvalidParameter(f"identified masses must be positive, got {pi[:, 0]}")
    for i in range(1, model.njoints):
        model.inertias[i] = pin.Inertia.FromDynamicParameters(pi[i - 1])

    def body(inertia: pin.Inertia) -> RigidBodyParameters:
        return RigidBodyParameters(
            mass=float(inertia.mass),
            com=np.array(inertia.lever),
            inertia_com=np.array(inertia.inertia),
        )

    obj = arm.obj
    obj_in_b7 = arm.frames.flange.act(pin.Inertia(obj.mass, obj.com, obj.inertia_com))
    links = [body(model.inertias[i]) for i in range(1, model.njoints - 1)]
    links.append(body(model.inertias[model.njoints - 1] - obj_in_b7))
    return dataclasses.replace(arm, model=model, links=tuple(links))
