"""The null-space posture term of eq. (35) and its bumpless gain changes.

The redundancy resolution adds ``(I - J# J) post`` to the required joint
velocity, with ``post = k_p (q_ref - q) - k_v dq``: ``k_p`` (the posture
*stiffness*, [1/s]) pulls the arm's self-motion toward the reference
posture, ``k_v`` (the posture *damping*, [-]) asks the joint layer to resist
the measured self-motion (the null-space share of the link velocity feedback
grows by ``1 + k_v``). Neither moves the tool: the term lives in the null
space of the Jacobian.

``PostureGains.set`` changes them over ``blend_s``, linearly, as the
admittance's parameters are blended (``FilterSettings.admittance_blend_time``),
so a slider step does not step ``dq_r``.
"""

from __future__ import annotations

from controller.validation import finite_number

#: Largest posture stiffness the sliders and ``set`` accept [1/s].
MAX_POSTURE_STIFFNESS = 10.0
#: Largest posture damping they accept [-].
MAX_POSTURE_DAMPING = 1.0


def check_posture_gains(stiffness, damping) -> tuple[float, float]:
    """Both gains as floats, or ``InvalidParameter`` naming the valid range."""
    return (finite_number(stiffness, "null-space posture stiffness k_p [1/s]", 0.0,
                          MAX_POSTURE_STIFFNESS),
            finite_number(damping, "null-space posture damping k_v [-]", 0.0, MAX_POSTURE_DAMPING))


class PostureGains:
    """``k_p`` [1/s] and ``k_v`` [-] of the posture term, blended on change.

    Attributes:
        stiffness, damping: the values of this tick.
        target: the values being blended to.
    """

    def __init__(self, stiffness: float, damping: float, blend_s: float, dt: float) -> None:
        self.stiffness, self.damping = float(stiffness), float(damping)
        self.target = (self.stiffness, self.damping)
        self._blend_ticks = max(1, int(round(blend_s / dt)))
        self._left = 0
        self._step = (0.0, 0.0)

    def set(self, stiffness, damping) -> None:
        """Blend to new gains (validated: ``check_posture_gains``)."""
        kp, kv = check_posture_gains(stiffness, damping)
        self.target = (kp, kv)
        self._left = self._blend_ticks
        self._step = ((kp - self.stiffness) / self._left, (kv - self.damping) / self._left)

    @property
    def blending(self) -> bool:
        return self._left > 0

    def advance(self) -> None:
        """One tick of the blend (call only while ``blending``)."""
        self._left -= 1
        if self._left == 0:
            self.stiffness, self.damping = self.target
        else:
            self.stiffness += self._step[0]
            self.damping += self._step[1]


__all__ = ["MAX_POSTURE_DAMPING", "MAX_POSTURE_STIFFNESS", "PostureGains", "check_posture_gains"]
