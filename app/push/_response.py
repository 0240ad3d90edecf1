"""A push's measured motion against the desired admittance's analytic response.

Contract.  :class:`PushTrace` is what the loop recorded during a push, one
row per tick: the time, the force (or moment) the plant got on the pushed
axis (the human wrench: the profile's, plus any mouse drag on that axis) and
the tool's motion on it since the push started (position [m] for fx..fz,
rotation angle about the world axis [rad] for nx..nz), with the desired
admittance in force at the start.  :func:`compare_push` gives the response
of ``1 / (M s^2 + D s + K)`` (that axis' M_d, D_d, K_d, or M_rot, D_rot, K_rot)
to the same force from rest (``scipy.signal.lsim``, via
``frf_analysis.response_to_force_error``), the error between the two, and
for chirp and multisine the measured frequency response against the desired
one at the excited lines (``frf_analysis.estimate_frf`` and ``compare``).

Error: ``RMS(measured - desired) / max |desired|`` [%] over the recorded rows.
An orientation held by the hold mode (or an axis not compliant) has no
admittance: its desired motion is zero and only the RMS [rad] is given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.errors import InvalidParameter

from app.frf_analysis import (FrequencyResponse, FrfComparison, admittance_response,
                                          compare, estimate_frf, response_to_force_error)

from ._profile import PushProfile

_DT = 1e-3  # [s]: one row per 1 ms tick


@dataclass(frozen=True, eq=False)
class PushTrace:
    """A push as recorded (module docstring).

    Attributes:
        profile: the push.
        t: time since the push started [s] (n,), the end of each tick: dt, 2 dt, ...
        force: the human force [N] or moment [N m] on the axis during each tick (n,).
        motion: the tool's displacement [m] or rotation [rad] on the axis at ``t`` (n,).
        mdk: (M, D, K) of the axis at the start, or None if the axis is held.
        state: "running", "done" or "aborted".
        reason: why it was aborted ("" otherwise).
        admittance_changed: the admittance was switched during the push (the
            desired response stays the one of ``mdk``).
    """

    profile: PushProfile
    t: np.ndarray
    force: np.ndarray
    motion: np.ndarray
    mdk: tuple[float, float, float] | None
    state: str
    reason: str = ""
    admittance_changed: bool = False


def axis_mdk(admittance: AdmittanceParameters, axis: int) -> tuple[float, float, float] | None:
    """(M, D, K) of wrench axis ``axis`` (0..5), or None for an orientation the hold mode holds."""
    if axis < 3:
        return (float(admittance.M_d[axis]), float(admittance.D_d[axis]), float(admittance.K_d[axis]))
    i = axis - 3
    if admittance.orientation != "compliant" or not admittance.compliant_axes[i]:
        return None
    return (float(admittance.M_rot[i]), float(admittance.D_rot[i]), float(admittance.K_rot[i]))


@dataclass(frozen=True, eq=False)
class PushComparison:
    """Measured against desired (module docstring).

    Attributes:
        t, force, measured: as in the trace.
        desired: the analytic response to ``force`` [m] or [rad] (n,).
        rms_error: RMS of ``measured - desired`` [m] or [rad].
        error_percent: ``rms_error`` over the peak of ``desired`` [%]; None for a held axis.
        frf: the measured frequency response (chirp, multisine, once 3 periods are in), else None.
        frf_comparison: it against the desired one (``frf_analysis.compare``), else None.
        desired_frf: ``1 / (K - M w^2 + j D w)`` at the lines, else None.
    """

    trace: PushTrace
    desired: np.ndarray
    rms_error: float
    error_percent: float | None
    frf: FrequencyResponse | None = None
    frf_comparison: FrfComparison | None = None
    desired_frf: np.ndarray | None = None

    @property
    def t(self) -> np.ndarray:
        return self.trace.t

    @property
    def force(self) -> np.ndarray:
        return self.trace.force

    @property
    def measured(self) -> np.ndarray:
        return self.trace.motion

    def summary(self) -> str:
        """One line: the push, its state and the error."""
        tr = self.trace
        unit = "m" if tr.profile.axis[0] == "f" else "rad"
        head = f"{tr.profile.describe()}: {tr.state}"
        if tr.reason:
            head += f" ({tr.reason})"
        if tr.admittance_changed:
            head += " (the admittance changed during the push; desired: the one at its start)"
        if self.error_percent is None:
            err = (f"orientation held (no rotational admittance on {tr.profile.axis}): "
                   f"RMS motion {self.rms_error:.3g} {unit}")
        else:
            m, d, k = tr.mdk
            err = (f"RMS error {self.error_percent:.2f} % of the peak desired response "
                   f"(M/D/K = {m:g}/{d:g}/{k:g}; RMS {self.rms_error:.3g} {unit})")
        if self.frf_comparison is not None:
            c = self.frf_comparison
            err += (f"; frequency response: worst {np.max(np.abs(c.magnitude_error_db)):.2f} dB, "
                    f"{np.max(np.abs(c.phase_error_deg)):.1f} deg over {c.frequency[0]:g}-"
                    f"{c.frequency[-1]:g} Hz")
        return f"{head} · {len(tr.t)} ticks · {err}"


def compare_push(trace: PushTrace) -> PushComparison:
    """The analytic response and the errors (module docstring); at least one row needed."""
    n = len(trace.t)
    if n == 0:
        raise InvalidParameter("the push has recorded no tick yet")
    if trace.mdk is None:
        desired = np.zeros(n)
        rms = float(np.sqrt(np.mean(trace.motion**2)))
        return PushComparison(trace, desired, rms, None)
    m, d, k = trace.mdk
    # Row i holds the motion at the end of tick i, driven by force[0..i]:
    # the response sampled at 0, dt, ..., n dt with the force held over each
    # tick, less its first sample (rest).
    u = np.concatenate([trace.force, trace.force[-1:]])
    desired = response_to_force_error(u, _DT, m, d, k)[1:]
    err = trace.motion - desired
    rms = float(np.sqrt(np.mean(err**2)))
    peak = float(np.max(np.abs(desired)))
    percent = 100.0 * rms / peak if peak > 0 else float("inf")
    frf = frf_comparison = desired_frf = None
    p = trace.profile
    n_per = int(round(p.period / _DT)) if p.periodic else 0
    if p.periodic and n >= 3 * n_per:
        frf = estimate_frf(trace.force, trace.motion, _DT, p.period, p.lines, skip_periods=1)
        frf_comparison = compare(frf, m, d, k)
        desired_frf = admittance_response(frf.frequency, m, d, k)
    return PushComparison(trace, desired, rms, percent, frf, frf_comparison, desired_frf)


__all__ = ["PushComparison", "PushTrace", "axis_mdk", "compare_push"]
