"""What a soak run saw: ``SoakReport``, and what makes it ``ok``.

``app.soak`` fills it tick by tick and writes it as JSON (``summary``);
``ok`` is the soak's verdict: no non-finite state, no exception, no invalid
input accepted, the adapted parameters inside their bounds and ``k_f_hat``
within ``KF_TOLERANCE`` of the truth, and at most ``MAX_MEMORY_GROWTH_MB`` of
memory growth after warm-up.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

from app.choices import DEFAULT_OBSERVER_RECIPE

#: Largest resident-memory growth [MB] after warm-up that ``ok`` accepts.
MAX_MEMORY_GROWTH_MB = 20.0
#: Largest relative distance of ``k_f_hat`` from the true ``k_f`` that ``ok`` accepts [-].
KF_TOLERANCE = 0.15


@dataclass
class SoakReport:
    """What a soak run saw (see the module docstring)."""

    robot: str = "gen3"
    observer_recipe: str = DEFAULT_OBSERVER_RECIPE
    complete: bool = True
    simulated_s: float = 0.0
    wall_s: float = 0.0
    ticks: int = 0
    nan_checks_failed: int = 0
    exceptions: list[str] = field(default_factory=list)
    source_refusals: int = 0
    faults: list[str] = field(default_factory=list)
    divergences: int = 0
    joint_limit_holds: int = 0
    saturation_holds: int = 0
    refused_inputs: int = 0
    invalid_accepted: list[str] = field(default_factory=list)
    accepted_inputs: int = 0
    envelope_refusals: int = 0
    drags: int = 0
    scenario_switches: int = 0
    obstacle_changes: int = 0
    contact_ticks: int = 0
    slow_ticks: int = 0
    tick_p50_us: float = 0.0
    tick_p99_us: float = 0.0
    tick_max_us: float = 0.0
    memory_start_mb: float = 0.0
    memory_end_mb: float = 0.0
    memory_growth_mb: float = 0.0
    kf_hat_min_ratio: float = 1.0
    kf_hat_max_ratio: float = 1.0
    adapted_within_bounds: bool = True
    kf_true_over_nominal: list[float] = field(default_factory=list)
    kf_hat_true_min: list[float] = field(default_factory=list)
    kf_hat_true_max: list[float] = field(default_factory=list)
    kf_hat_true_end: list[float] = field(default_factory=list)
    kf_bound_touched: list[bool] = field(default_factory=list)
    kf_hat_true_worst: list[float] = field(default_factory=list)
    kf_hat_worst_error: float = 0.0
    kf_hat_near_truth: bool = True
    stability_firings: int = 0
    stability_moves: int = 0
    stability_holds: int = 0
    stability_events: list[str] = field(default_factory=list)
    soft_stop_min_rad: list[float] = field(default_factory=list)
    at_soft_stop_s: list[float] = field(default_factory=list)
    at_soft_stop_dragging_s: list[float] = field(default_factory=list)

    @property
    def deadline_misses(self) -> int:
        """Ticks that took longer than the 1 ms period (``slow_ticks``)."""
        return self.slow_ticks

    @property
    def ok(self) -> bool:
        return (self.nan_checks_failed == 0 and not self.exceptions
                and not self.invalid_accepted and self.adapted_within_bounds
                and self.kf_hat_near_truth
                and self.memory_growth_mb < MAX_MEMORY_GROWTH_MB)

    def summary(self) -> str:
        d = asdict(self)
        d["deadline_misses"] = self.deadline_misses
        d["ok"] = self.ok
        return json.dumps(d, indent=2)


__all__ = ["KF_TOLERANCE", "MAX_MEMORY_GROWTH_MB", "SoakReport"]
