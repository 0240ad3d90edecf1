"""The observer's fixed link-side friction model: eq. (8), optionally load-dependent.

``JointFriction`` is what ``vdc-lab identify`` fits and what the momentum
observer (``controller.observer``) subtracts; it is *not* the adaptive
friction of the VDC joint controller (eq. 38). With ``load`` zero it is eq.
(8); with ``load`` > 0 its Coulomb level grows with the transmitted torque,
``f_c + mu |tau_t|``, as reported for strain-wave (harmonic) drives (e.g.
Tuttle and Seering, 1996; Wolf, Iskandar and Hirzinger, ICRA 2018: a
Coulomb friction proportional to the load torque).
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
#: The observer's friction model classes: eq. (8) (``load`` zero) and the
#: load-dependent Coulomb level ``f_c + mu |tau_t|``.
FRICTION_MODELS = ("eq8", "load")


def smoothed_sign(dq: np.ndarray, inv_smoothing: np.ndarray | float, shape: str) -> np.ndarray:
    """``tanh(dq / v_s)`` or ``clip(dq / v_s, -1, 1)`` [-], given ``1 / v_s``."""
    x = dq * inv_smoothing
    if shape == "tanh":
        return np.tanh(x)
    return np.clip(x, -1.0, 1.0)



@dataclass(frozen=True, eq=False)
class JointFriction:
    """Link-side joint friction ``tau_f = f_v dq + (f_c + mu |tau_t|) sgn(dq)``.

    With ``mu = 0`` (``load``, the default) this is eq. (8); ``mu > 0`` is
    the load-dependent Coulomb friction of a strain-wave gear, linear in the
    magnitude of the measured joint torque ``tau_t``.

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
            one per joint (n,).
        sign_shape: "tanh" or "saturated".
        load: mu per joint (n,) [-], >= 0; None means zeros (eq. 8).
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    smoothing_velocity: float | np.ndarray = 0.01
    sign_shape: str = "tanh"
    load: np.ndarray | None = None

    def __post_init__(self) -> None:
        viscous = _vector7("viscous", self.viscous)
        coulomb = _vector7("coulomb", self.coulomb, len(viscous))
        if np.any(viscous < 0):
            raise InvalidParameter(f"viscous friction must be >= 0, got {viscous}")
        if np.any(coulomb < 0):
            raise InvalidParameter(f"Coulomb friction must be >= 0, got {coulomb}")
        load = (np.zeros_like(viscous) if self.load is None
                else _vector7("load", self.load, viscous.shape[0]))
        if np.any(load < 0):
            raise InvalidParameter(f"load-dependent friction must be >= 0, got {load}")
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
        load.setflags(write=False)
        object.__setattr__(self, "load", load)
        object.__setattr__(self, "viscous", viscous)
        object.__setattr__(self, "coulomb", coulomb)
        object.__setattr__(self, "smoothing_velocity", vs)

    @classmethod
    def zero(cls, n_joints: int = 7) -> "JointFriction":
        """No friction (the nominal model without identification)."""
        return cls(np.zeros(n_joints), np.zeros(n_joints))

    @property
    def model(self) -> str:
        """``"eq8"`` when ``load`` is zero, else ``"load"`` (``FRICTION_MODELS``)."""
        return "load" if np.any(self.load > 0) else "eq8"

    def torque(self, dq: np.ndarray, tau_t: np.ndarray | None = None) -> np.ndarray:
        """Friction torque tau_f [N m] at velocities ``dq`` [rad/s] and measured
        joint torques ``tau_t`` [N m] (smoothed sign; ``tau_t`` is needed
        unless ``load`` is zero)."""
        inv_vs = 1.0 / np.asarray(self.smoothing_velocity)
        level = self.coulomb
        if np.any(self.load > 0):
            if tau_t is None:
                raise InvalidParameter("a load-dependent friction needs tau_t")
            level = level + self.load * np.abs(tau_t)
        return self.viscous * dq + level * smoothed_sign(dq, inv_vs, self.sign_shape)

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
            "load": [float(v) for v in self.load],
        }

    @classmethod
    def from_dict(cls, data: dict) -> "JointFriction":
        return cls(
            np.asarray(data["viscous"], dtype=float),
            np.asarray(data["coulomb"], dtype=float),
            np.asarray(data.get("smoothing_velocity", 0.01), dtype=float),
            str(data.get("sign_shape", "tanh")),
            np.asarray(data["load"], dtype=float) if "load" in data else None,
        )


__all__ = ["FRICTION_MODELS", "SIGN_SHAPES", "JointFriction", "smoothed_sign"]
