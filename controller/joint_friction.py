"""The observer's fixed link-side friction model, eq. (8) with a smoothed sign.

``JointFriction`` is what ``vdc-lab identify`` fits and what the momentum
observer (``controller.observer``) subtracts; it is *not* the adaptive
friction of the VDC joint controller (eq. 38).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidParameter


def _vector7(name: str, value, n: int | None = None) -> np.ndarray:
    """``value`` as a finite vector (``n`` entries, or any number > 0 if None)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or arr.size == 0 or (n is not None and arr.shape != (n,)):
        raise InvalidParameter(f"{name} must have shape ({n or 'n'},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be finite, got {arr}")
    return arr


#: Shapes of the smoothed sign in ``JointFriction`` (see there).
SIGN_SHAPES = ("tanh", "saturated")


def smoothed_sign(dq: np.ndarray, inv_smoothing: np.ndarray | float, shape: str) -> np.ndarray:
    """``tanh(dq / v_s)`` or ``clip(dq / v_s, -1, 1)`` [-], given ``1 / v_s``."""
    x = dq * inv_smoothing
    if shape == "tanh":
        return np.tanh(x)
    return np.clip(x, -1.0, 1.0)



@dataclass(frozen=True, eq=False)
class JointFriction:
    """Link-side joint friction of eq. (8), ``tau_f = f_v dq + f_c sgn(dq)``.

    The sign is smoothed over a speed ``v_s`` so that the modelled friction
    does not chatter between +-f_c around zero velocity, and so that a
    static arm (dq = 0) gets zero friction: at rest the true Coulomb torque is
    anything in [-f_c, f_c] and the observer cannot tell it from a contact
    torque either way.  Two shapes share the slope ``f_c / v_s`` at zero:

    * ``"tanh"``: ``sgn(dq) ~ tanh(dq / v_s)`` (reaches 0.76 f_c at v_s);
    * ``"saturated"``: ``sgn(dq) ~ clip(dq / v_s, -1, 1)``, a steep damper
      that saturates at f_c.  This is how a regularised (soft-constraint)
      Coulomb friction behaves, e.g. MuJoCo's ``frictionloss``: under a
      torque below f_c the joint creeps at ``v = tau v_s / f_c`` instead of
      sticking.  ``app/identify.py`` picks the shape that fits the data.

    Attributes:
        viscous: f_v per joint (n,) [N m s/rad], >= 0.
        coulomb: f_c per joint (n,) [N m], >= 0.
        smoothing_velocity: v_s [rad/s], > 0: one number for all joints or
            one per joint (7,).
        sign_shape: "tanh" or "saturated".
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    smoothing_velocity: float | np.ndarray = 0.01
    sign_shape: str = "tanh"

    def __post_init__(self) -> None:
        viscous = _vector7("viscous", self.viscous)
        coulomb = _vector7("coulomb", self.coulomb, len(viscous))
        if np.any(viscous < 0):
            raise InvalidParameter(f"viscous friction must be >= 0, got {viscous}")
        if np.any(coulomb < 0):
            raise InvalidParameter(f"Coulomb friction must be >= 0, got {coulomb}")
        vs = np.asarray(self.smoothing_velocity, dtype=float)
        if vs.shape not in ((), viscous.shape):
            raise InvalidParameter(
                f"smoothing_velocity must be a number or shape {viscous.shape}, got {vs.shape}"
            )
        if not (np.all(np.isfinite(vs)) and np.all(vs > 0)):
            raise InvalidParameter(f"smoothing_velocity must be positive and finite, got {vs}")
        if self.sign_shape not in SIGN_SHAPES:
            raise InvalidParameter(f"sign_shape must be one of {SIGN_SHAPES}, got {self.sign_shape!r}")
        if vs.shape != ():
            vs = vs.copy()
            vs.setflags(write=False)
        else:
            vs = float(vs)
        viscous.setflags(write=False)
        coulomb.setflags(write=False)
        object.__setattr__(self, "viscous", viscous)
        object.__setattr__(self, "coulomb", coulomb)
        object.__setattr__(self, "smoothing_velocity", vs)

    @classmethod
    def zero(cls, n_joints: int = 7) -> "JointFriction":
        """No friction (the nominal model without identification)."""
        return cls(np.zeros(n_joints), np.zeros(n_joints))

    def torque(self, dq: np.ndarray) -> np.ndarray:
        """Friction torque tau_f(dq) [N m] of eq. (8) (smoothed sign)."""
        inv_vs = 1.0 / np.asarray(self.smoothing_velocity)
        return self.viscous * dq + self.coulomb * smoothed_sign(dq, inv_vs, self.sign_shape)

    def to_dict(self) -> dict:
        return {
            "viscous": [float(v) for v in self.viscous],
            "coulomb": [float(v) for v in self.coulomb],
            "smoothing_velocity": (
                self.smoothing_velocity
                if isinstance(self.smoothing_velocity, float)
                else [float(v) for v in self.smoothing_velocity]
            ),
            "sign_shape": self.sign_shape,
        }

    @classmethod
    def from_dict(cls, data: dict) -> "JointFriction":
        return cls(
            np.asarray(data["viscous"], dtype=float),
            np.asarray(data["coulomb"], dtype=float),
            np.asarray(data.get("smoothing_velocity", 0.01), dtype=float),
            str(data.get("sign_shape", "tanh")),
        )


__all__ = ["SIGN_SHAPES", "JointFriction", "smoothed_sign"]
