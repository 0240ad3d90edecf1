"""One rigid body in VDC form (eq. 4) and its 13-parameter regressor (eq. 29).

A body with frame {A}, mass ``m``, centre of mass ``r`` (in {A}), rotational
inertia ``Ic`` about the centre of mass (A's axes), measured angular velocity
``w`` and *upward* gravity ``g`` expressed in {A} (``A_R_world @ [0, 0, 9.81]``)
obeys (``S = skew(r)``, ``W = skew(w)``)::

    M_A d/dt(A_V) + C_A(w) A_V + G_A = A_F*                      (4)

    M_A = [[m I,  -m S        ],      C_A = [[m W,    -m W S                 ],
           [m S,   Ic - m S S ]]             [m S W,   W Ic + Ic W - m S W S ]]
    G_A = [m g; m S g]

with ``V = [v; w]`` linear first and ``F* = [f; n]`` the net wrench about the
origin of {A}.  In VDC the same matrices are evaluated with the *required*
velocity ``V_r`` and its derivative, but with the *measured* ``w`` in ``C_A``.

The regressor, derived by hand
------------------------------
``theta = [m, hx, hy, hz, m rx^2, m ry^2, m rz^2, m rx ry - Ixy,
m rx rz - Ixz, m ry rz - Iyz, Ixx, Iyy, Izz]`` with ``h = m r`` (the order of
``RigidBodyParameters.theta``).  Write ``V_r = [v; wr]``, ``dV_r = [a; al]``.

* Inertia about the frame origin, ``J = Ic - m S S = Ic + m(|r|^2 I - r r^T)``,
  is linear in theta: ``Jxx = th10 + th5 + th6``, ``Jyy = th11 + th4 + th6``,
  ``Jzz = th12 + th4 + th5``, ``Jxy = -th7``, ``Jxz = -th8``, ``Jyz = -th9``
  (0-based indices), and so is ``m |r|^2 = th4 + th5 + th6``.
* Bottom-right block of ``C_A``: ``-m S W S = skew(P w)`` with ``P = m r r^T``
  (because ``S W S x = -(w.r) r x x``), ``Ic = J + P - tr(P) I``, and for a
  symmetric ``A``: ``A W + W A = skew((tr(A) I - A) w)``.  Together
  ``W Ic + Ic W - m S W S = W J + J W - m|r|^2 W``, linear in theta although
  ``m rx ry`` alone is not a parameter.
* Force row: ``f = m (a + w x v + g) + al x h - w x (h x wr)``
  ``= m u + (skew(al) + W skew(wr)) h``  with ``u = a + w x v + g``.
* Moment row: ``n = h x u + J (al + w x wr) + w x (J wr) - m|r|^2 (w x wr)``.

Writing ``J b = L(b) j`` for ``j = [Jxx, Jyy, Jzz, Jxy, Jxz, Jyz]`` gives the
columns below.  Every entry is linear in the 18 "features"
``u (3), al (3), beta = al + w x wr (3), w wr^T (9)``; the batched regressor
used per tick is therefore one (B, 18) x (18, 78) product, whose constant
matrix is read off the hand-written formula once at import.
"""

from __future__ import annotations

import numpy as np

from .errors import VdcError
from .model import RigidBodyParameters
from .spatial import skew

N_THETA = 13
N_FEATURES = 18


def mass_matrix(params: RigidBodyParameters) -> np.ndarray:
    """``M_A`` of eq. (4) [kg, kg m, kg m^2] (6x6, symmetric)."""
    m = params.mass
    s = skew(params.com)
    out = np.zeros((6, 6))
    out[:3, :3] = m * np.eye(3)
    out[:3, 3:] = -m * s
    out[3:, :3] = m * s
    out[3:, 3:] = params.inertia_com - m * s @ s
    return out


def coriolis_matrix(params: RigidBodyParameters, w: np.ndarray) -> np.ndarray:
    """``C_A(w)`` of eq. (4) for the measured angular velocity ``w`` [rad/s].

    Skew-symmetric (``C + C^T = 0``), which is what makes the VDC
    accompanying functions (46), (50) work.
    """
    m = params.mass
    s = skew(params.com)
    ww = skew(np.asarray(w, dtype=float))
    ic = params.inertia_com
    out = np.zeros((6, 6))
    out[:3, :3] = m * ww
    out[:3, 3:] = -m * ww @ s
    out[3:, :3] = m * s @ ww
    out[3:, 3:] = ww @ ic + ic @ ww - m * s @ ww @ s
    return out


def gravity_vector(params: RigidBodyParameters, g_up_in_body: np.ndarray) -> np.ndarray:
    """``G_A = [m g; m S g]`` [N, N m] for the upward gravity ``g`` in {A} [m/s^2]."""
    g = np.asarray(g_up_in_body, dtype=float)
    m = params.mass
    return np.concatenate([m * g, m * skew(params.com) @ g])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis, written out (``np.cross`` is slow)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _regressor_from_features(
    u: np.ndarray, al: np.ndarray, beta: np.ndarray, w_wr: np.ndarray
) -> np.ndarray:
    """The hand-derived regressor (module docstring) from its features.

    Args:
        u: ``a + w x v + g`` (3,).
        al: required angular acceleration (3,).
        beta: ``al + w x wr`` (3,).
        w_wr: ``outer(w, wr)`` (3, 3), measured times required angular velocity.
    """
    y = np.zeros((6, N_THETA))
    # Quantities bilinear in (w, wr), all read off w_wr = w wr^T.
    dot = np.trace(w_wr)  # w . wr
    c = np.array(  # w x wr
        [
            w_wr[1, 2] - w_wr[2, 1],
            w_wr[2, 0] - w_wr[0, 2],
            w_wr[0, 1] - w_wr[1, 0],
        ]
    )
    w_skew_wr = w_wr.T - dot * np.eye(3)  # skew(w) skew(wr) = wr w^T - (w.wr) I
    # Force row.
    y[:3, 0] = u
    y[:3, 1:4] = skew(al) + w_skew_wr
    # Moment row: h x u = -skew(u) h.
    y[3:, 1:4] = -skew(u)
    # N j = J beta + w x (J wr) with j = [Jxx, Jyy, Jzz, Jxy, Jxz, Jyz].
    # w x e_k * wr_l is the entry-wise bilinear term w_k-free: (w x e_k) wr_l.
    def w_cross_e(k: int, l: int) -> np.ndarray:
        # (w x e_k) * wr_l, written with w_wr[i, l] = w_i wr_l.
        col = np.zeros(3)
        if k == 0:
            col[1], col[2] = w_wr[2, l], -w_wr[1, l]
        elif k == 1:
            col[0], col[2] = -w_wr[2, l], w_wr[0, l]
        else:
            col[0], col[1] = w_wr[1, l], -w_wr[0, l]
        return col

    e = np.eye(3)
    n = np.zeros((3, 6))
    n[:, 0] = beta[0] * e[0] + w_cross_e(0, 0)
    n[:, 1] = beta[1] * e[1] + w_cross_e(1, 1)
    n[:, 2] = beta[2] * e[2] + w_cross_e(2, 2)
    n[:, 3] = beta[1] * e[0] + beta[0] * e[1] + w_cross_e(0, 1) + w_cross_e(1, 0)
    n[:, 4] = beta[2] * e[0] + beta[0] * e[2] + w_cross_e(0, 2) + w_cross_e(2, 0)
    n[:, 5] = beta[2] * e[1] + beta[1] * e[2] + w_cross_e(1, 2) + w_cross_e(2, 1)
    # j (and m |r|^2) in terms of theta, see the module docstring.
    y[3:, 4] = n[:, 1] + n[:, 2] - c
    y[3:, 5] = n[:, 0] + n[:, 2] - c
    y[3:, 6] = n[:, 0] + n[:, 1] - c
    y[3:, 7] = -n[:, 3]
    y[3:, 8] = -n[:, 4]
    y[3:, 9] = -n[:, 5]
    y[3:, 10] = n[:, 0]
    y[3:, 11] = n[:, 1]
    y[3:, 12] = n[:, 2]
    return y


def _feature_matrix() -> np.ndarray:
    """(18, 78): ``Y.ravel() = features @ F`` (Y is linear in the features)."""
    f = np.zeros((N_FEATURES, 6 * N_THETA))
    for k in range(N_FEATURES):
        phi = np.zeros(N_FEATURES)
        phi[k] = 1.0
        f[k] = _regressor_from_features(phi[0:3], phi[3:6], phi[6:9], phi[9:].reshape(3, 3)).ravel()
    return f


_FEATURES_TO_Y = _feature_matrix()


def features(
    dV_r: np.ndarray, V_r: np.ndarray, w: np.ndarray, g_up: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """The 18 features of the regressor for a batch of bodies.

    Args:
        dV_r: (B, 6) required acceleration ``d/dt(A_V_r)`` [m/s^2, rad/s^2].
        V_r: (B, 6) required velocity [m/s, rad/s].
        w: (B, 3) measured angular velocity [rad/s].
        g_up: (B, 3) upward gravity in the body frames [m/s^2].
        out: optional (B, 18) buffer.
    """
    b = dV_r.shape[0]
    if out is None:
        out = np.empty((b, N_FEATURES))
    v = V_r[:, :3]
    wr = V_r[:, 3:]
    # u = a + w x v + g
    out[:, 0] = dV_r[:, 0] + w[:, 1] * v[:, 2] - w[:, 2] * v[:, 1] + g_up[:, 0]
    out[:, 1] = dV_r[:, 1] + w[:, 2] * v[:, 0] - w[:, 0] * v[:, 2] + g_up[:, 1]
    out[:, 2] = dV_r[:, 2] + w[:, 0] * v[:, 1] - w[:, 1] * v[:, 0] + g_up[:, 2]
    out[:, 3:6] = dV_r[:, 3:]
    # beta = al + w x wr
    out[:, 6] = dV_r[:, 3] + w[:, 1] * wr[:, 2] - w[:, 2] * wr[:, 1]
    out[:, 7] = dV_r[:, 4] + w[:, 2] * wr[:, 0] - w[:, 0] * wr[:, 2]
    out[:, 8] = dV_r[:, 5] + w[:, 0] * wr[:, 1] - w[:, 1] * wr[:, 0]
    np.multiply(w[:, :, None], wr[:, None, :], out=out[:, 9:].reshape(b, 3, 3))
    return out


def regressor_batch(
    dV_r: np.ndarray, V_r: np.ndarray, w: np.ndarray, g_up: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """Regressors ``Y`` (B, 6, 13) of eq. (29) for a batch of bodies (see :func:`regressor`)."""
    phi = features(dV_r, V_r, w, g_up)
    y = phi @ _FEATURES_TO_Y
    if out is None:
        return y.reshape(-1, 6, N_THETA)
    out[:] = y.reshape(-1, 6, N_THETA)
    return out


def regressor(dV_r: np.ndarray, V_r: np.ndarray, w: np.ndarray, g_up: np.ndarray) -> np.ndarray:
    """The (6, 13) regressor of eq. (29).

    ``regressor(dV_r, V_r, w, g) @ theta == M dV_r + C(w) V_r + G`` for the
    theta of ``RigidBodyParameters.theta()``.

    Args:
        dV_r: required acceleration ``d/dt(A_V_r)`` (6,) [m/s^2, rad/s^2].
        V_r: required velocity ``A_V_r`` (6,) [m/s, rad/s].
        w: measured angular velocity ``A_w`` (3,) [rad/s].
        g_up: upward gravity in {A} (3,) [m/s^2].
    """
    arrays = []
    for name, value, n in (("dV_r", dV_r, 6), ("V_r", V_r, 6), ("w", w, 3), ("g_up", g_up, 3)):
        a = np.asarray(value, dtype=float)
        if a.shape != (n,):
            raise VdcError(f"{name} must have shape ({n},), got {a.shape}")
        arrays.append(a[None, :])
    return regressor_batch(*arrays)[0]


def net_wrench(
    theta: np.ndarray, dV_r: np.ndarray, V_r: np.ndarray, w: np.ndarray, g_up: np.ndarray
) -> np.ndarray:
    """``M dV_r + C(w) V_r + G`` [N, N m] from a parameter vector theta (13,)."""
    return regressor(dV_r, V_r, w, g_up) @ np.asarray(theta, dtype=float)
