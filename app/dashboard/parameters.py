"""The admittance widgets: which field of ``AdmittanceParameters`` each one sets, and its range.

Contract: pure functions over :class:`controller.admittance.AdmittanceParameters`;
a value outside a widget's range is refused by the widget's setter, the
rest of the validation is ``AdmittanceParameters``' own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.admittance import AdmittanceParameters
from controller.damping import damping_ratio_or_nan, natural_frequency

AXES = "xyz"
#: Fields of AdmittanceParameters that hold one value per axis.
PARAM_FIELDS = ("M_d", "D_d", "K_d", "M_rot", "D_rot", "K_rot", "hold_gain")
ORIENTATION_LABELS = {
    "hold": "hold (P on orientation)",
    "compliant": "compliant (M_rot, D_rot, K_rot)",
}


@dataclass(frozen=True)
class ParameterSpec:
    """One admittance widget: a field of AdmittanceParameters and its range.

    Attributes:
        field: ``M_d``, ``D_d``, ``K_d``, ``M_rot``, ``D_rot``, ``K_rot`` or ``hold_gain``.
        axis: 0, 1, 2 for one axis; None sets all three (rotation).
        label: widget label (units in brackets).
        low, high, step: slider range; values outside are refused.
    """

    field: str
    axis: int | None
    label: str
    low: float
    high: float
    step: float


_TRANSLATION_RANGES = {
    "M_d": ("[kg]", 0.0, 1000.0, 0.5),
    "D_d": ("[N s/m]", 1.0, 5000.0, 1.0),
    "K_d": ("[N/m]", 0.0, 20000.0, 10.0),
}
_ROTATION_RANGES = {
    "M_rot": ("M_rot [kg m²]", 0.0, 2.0, 0.01),
    "D_rot": ("D_rot [N m s/rad]", 0.05, 30.0, 0.05),
    "K_rot": ("K_rot [N m/rad]", 0.0, 200.0, 0.5),
    "hold_gain": ("Hold gain [1/s]", 0.0, 50.0, 0.5),
}
PARAMETER_SPECS: tuple[ParameterSpec, ...] = tuple(
    ParameterSpec(name, axis, f"{name} {AXES[axis]} {unit}", lo, hi, step)
    for name, (unit, lo, hi, step) in _TRANSLATION_RANGES.items()
    for axis in range(3)
) + tuple(
    ParameterSpec(name, None, label, lo, hi, step)
    for name, (label, lo, hi, step) in _ROTATION_RANGES.items()
)


def spec_for(field: str, axis: int | None) -> ParameterSpec:
    """The widget of ``field`` (and ``axis``)."""
    return next(s for s in PARAMETER_SPECS if s.field == field and s.axis == axis)


def parameter_value(params: AdmittanceParameters, spec: ParameterSpec) -> float:
    """The value a widget shows for ``params`` (rotation: the x axis)."""
    return float(np.asarray(getattr(params, spec.field), dtype=float).reshape(3)[spec.axis or 0])


def with_parameter(params: AdmittanceParameters, spec: ParameterSpec, value: float) -> AdmittanceParameters:
    """``params`` with one widget's value changed (validated by AdmittanceParameters)."""
    axes = np.array(getattr(params, spec.field), dtype=float).reshape(3)
    if spec.axis is None:
        axes[:] = value
    else:
        axes[spec.axis] = value
    return params.replace(**{spec.field: axes})


def damping_ratios(params: AdmittanceParameters) -> tuple[np.ndarray, np.ndarray]:
    """(zeta, omega_n) for x, y, z and rotation (x axis); NaN where undefined."""
    M = np.append(np.asarray(params.M_d, float).reshape(3), np.asarray(params.M_rot, float).reshape(3)[0])
    D = np.append(np.asarray(params.D_d, float).reshape(3), np.asarray(params.D_rot, float).reshape(3)[0])
    K = np.append(np.asarray(params.K_d, float).reshape(3), np.asarray(params.K_rot, float).reshape(3)[0])
    return damping_ratio_or_nan(M, D, K), natural_frequency(M, K)


def format_ratio(z: float) -> str:
    """A damping ratio as the ζ boxes show it ("undefined" where M K = 0)."""
    return "undefined (M_d K_d = 0)" if not np.isfinite(z) else f"{z:.6g}"


def lambda_markdown(params: AdmittanceParameters) -> str:
    """The derived Lambda_a, Lambda_b, Lambda_c (eq. 20), the damping ratio
    and the natural frequency per axis as a markdown table."""
    lam = np.asarray(params.lambdas(), dtype=float)  # rows La, Lb, Lc; x y z then rotation
    zeta, omega = damping_ratios(params)
    rows = []
    for i, (name, unit) in enumerate((("Λa", "[1/s]"), ("Λb", "[s]"), ("Λc", "[m/(N s)]"))):
        cells = " | ".join(f"{x:.4g}" for x in lam[i, :3])
        rows.append(f"| {name} {unit} | {cells} | {lam[i, 3]:.4g} |")
    for name, values in (("ζ [-]", zeta), ("ω_n [rad/s]", omega)):
        rows.append(f"| {name} | " + " | ".join("—" if not np.isfinite(v) else f"{v:.4g}"
                                                  for v in values) + " |")
    return "\n".join([
        "Derived gains (eq. 20): Λa = K_d D_d⁻¹, Λb = M_d D_d⁻¹, Λc = D_d⁻¹; damping ratio "
        "ζ = D/(2√(MK)) and natural frequency ω_n = √(K/M) (— where K or M is 0); "
        f"rotation ({params.orientation}, x axis shown)",
        "",
        "| | x | y | z | rot |",
        "|---|---|---|---|---|",
        *rows,
    ])


__all__ = ["AXES", "damping_ratios", "format_ratio", "ORIENTATION_LABELS", "PARAMETER_SPECS", "PARAM_FIELDS", "ParameterSpec",
           "lambda_markdown", "parameter_value", "spec_for", "with_parameter"]
