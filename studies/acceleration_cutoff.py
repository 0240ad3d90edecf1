"""What a lower cut-off of the measured tool acceleration's low-pass costs on Table 2 and the drag.

Eq. 19 feeds the measured tool acceleration back through ``Lambda_b = M_d / D_d``; the
acceleration is the finite difference of the measured twist, low-passed by a Butterworth
filter at ``FilterSettings.task_acceleration_cutoff_hz`` (section 5.1, 5 Hz). The soak's
firings end with that cut-off lower (``studies.stop_window``, ``ACCELERATION_CUTOFFS``).
Here, per cut-off (``CUTOFFS``): Table 2's estimation protocol and Table 1's free drag
(``app.experiments.estimation``, ``app.experiments.drag``, seed default 0, the observer-fed
default loop), every controller built with that cut-off (its ``VdcGains.filters``); their
summaries' errors are kept, their logs and figures go to a temporary folder; and the push
panel's 10 N step on z (``app.push.headless.run_push``) against the desired response. And the
10-minute soaks (``SOAKS``) at a cut-off, their reports' counts (``SOAK_FIELDS``).

Run: ``uv run vdc-lab study acceleration_cutoff --out static/report/watch/stop``
(``acceleration_cutoff.json``).
"""

from __future__ import annotations

import contextlib
import os
import tempfile

#: The cut-offs measured [Hz]: the default and the three that end the soak windows' firings.
CUTOFFS = (5.0, 4.0, 3.5, 2.5)
#: The 10-minute soaks (``app.soak.run_soak``) run at a cut-off: name -> (seed, cut-off [Hz]).
SOAKS = {f"soak_seed{s}_cutoff4": (s, 4.0) for s in (0, 1, 2)}
#: The soak report's fields kept.
SOAK_FIELDS = ("complete", "ok", "wall_s", "divergences", "faults", "joint_limit_holds",
               "saturation_holds", "stability_firings", "stability_moves", "stability_holds",
               "stability_events", "envelope_refusals", "kf_hat_worst_error", "contact_ticks")
STUDIES = {**{f"cutoff{c:g}": f"Table 2 and the drag with x_ddot low-passed at {c:g} Hz"
              for c in CUTOFFS},
           **{k: f"the 10-minute soak of seed {s} with x_ddot low-passed at {c:g} Hz"
              for k, (s, c) in SOAKS.items()}}


@contextlib.contextmanager
def acceleration_cutoff(cutoff_hz: float):
    """Every ``AdmittanceVdcController`` built inside gets ``task_acceleration_cutoff_hz``
    ``cutoff_hz`` [Hz] in its gains."""
    import controller.hierarchical as hierarchical

    cls = hierarchical.AdmittanceVdcController
    build = cls.__init__

    def init(self, arm, gains, *args, **kwargs):
        gains = gains.replace(filters=gains.filters.replace(task_acceleration_cutoff_hz=cutoff_hz))
        build(self, arm, gains, *args, **kwargs)

    cls.__init__ = init
    try:
        yield
    finally:
        cls.__init__ = build


#: The push panel's step (the issue's test): ``PUSH_FORCE`` [N] on z for ``PUSH_S`` [s], z's
#: M/D/K ``PUSH_MDK`` [kg, N s/m, N/m] (x and y Table 1's), observer-fed.
PUSH_FORCE, PUSH_S, PUSH_MDK = 10.0, 2.0, (20.0, 300.0, 1500.0)


def cutoff_run(cutoff_hz: float, seed: int) -> dict:
    """Table 2's RMS errors [% of peak], the drag's [N, N m] and the push step's RMS error
    against the desired admittance's response [% of its peak] at ``cutoff_hz`` [Hz]."""
    from app.experiments import drag, estimation
    from app.push import PushProfile
    from app.push.headless import run_push, with_axis_mdk
    from app.runtime import LoopConfig
    from app.simulation import SimulationConfig, table1_admittance

    config = LoopConfig(simulation=SimulationConfig(
        admittance=with_axis_mdk(table1_admittance(), 2, PUSH_MDK), force_source="observer"))
    with acceleration_cutoff(cutoff_hz), tempfile.TemporaryDirectory() as tmp:
        est = estimation.run(os.path.join(tmp, "estimation"), seed=seed)
        dr = drag.run(os.path.join(tmp, "drag"), seed=seed)
        push = run_push(PushProfile("fz", "step", PUSH_FORCE, PUSH_S), config)
    return {"cutoff_hz": cutoff_hz, "seed": seed,
            "table2_rms_pct": {a: round(v["vs_truth"]["rms_error_pct"], 2) for a, v in est["axes"].items()},
            "drag_rms": {a: round(v["rms_est_minus_fit"], 3) for a, v in dr["axes"].items()},
            "push_step_error_pct": round(push.error_percent, 2)}


def soak_run(seed: int, cutoff_hz: float) -> dict:
    """``vdc-lab soak --minutes 10 --seed SEED``'s report (``SOAK_FIELDS``) at ``cutoff_hz`` [Hz]."""
    import json

    from app.soak import run_soak

    with acceleration_cutoff(cutoff_hz):
        report = json.loads(run_soak(10.0, seed).summary())
    return {"seed": seed, "cutoff_hz": cutoff_hz, **{k: report[k] for k in SOAK_FIELDS}}


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .study_runner import run_named_studies

    seed = 0 if seed is None else seed
    os.makedirs(out, exist_ok=True)
    header = {"command": f"uv run vdc-lab study acceleration_cutoff --out {out}", "seed": seed}

    def run_one(name: str) -> dict:
        if name in SOAKS:
            return soak_run(*SOAKS[name])
        return cutoff_run(float(name[len("cutoff"):]), seed)

    return run_named_studies(out, only, tuple(STUDIES), run_one, "acceleration_cutoff.json", header)


__all__ = ["CUTOFFS", "PUSH_FORCE", "PUSH_MDK", "PUSH_S", "SOAKS", "SOAK_FIELDS", "STUDIES", "acceleration_cutoff", "cutoff_run",
           "run_study", "soak_run"]
