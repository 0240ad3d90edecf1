"""The stability watch on the envelope's own runs: ``vdc-lab study watch``.

Every grid node of ``assets/envelope.json`` that the envelope refuses (a
verdict other than stable in free space or against a surface up to the
design stiffness) is run again, for each of the sweep's seeds, in the
softest environment where it failed, with the rendering's own limits off as
the sweep runs it (``app.sweep.watched_run``). Each run records when the
watch fires, when the loop's fault monitor would first have faulted, and the
sweep classifier's verdict for that seed (the envelope keeps the worst over
the seeds, so a node can be unstable for one seed only). The dashboard's
presets are run the same way in free space and against the design-stiffness
surface: the watch must stay silent there. Alternative settings of the watch
ride along on every run (``ALTERNATIVES``: the setting before, and each of
the final setting's figures moved one way or the other), so that each
figure's reason on ``docs/dashboard.md`` is a measurement.
"""

from __future__ import annotations

import json
import os

import numpy as np

from app.envelope_assets import measured_envelope
from app.sweep.scenario import RunSpec
from app.sweep.watched_run import watched_run
from controller.oscillation import OscillationWatchParameters

FILENAME = "watch_study.json"
_FINAL = OscillationWatchParameters()
#: Other settings of the watch recorded on the same runs, by name.
ALTERNATIVES = {
    "unbroken 0.5 s (before)": OscillationWatchParameters(sustain_s=0.5, leak=1e3, ringdown_share=0.0,
                                                          saturation_s=0.0),
    "unbroken 0.4 s": OscillationWatchParameters(leak=1e3, ringdown_share=0.5),
    "no ring-down test": OscillationWatchParameters(ringdown_share=0.0),
    "sustain 0.3 s": OscillationWatchParameters(sustain_s=0.3),
    "sustain 0.5 s": OscillationWatchParameters(sustain_s=0.5),
    "leak 1": OscillationWatchParameters(leak=1.0),
    "leak 3": OscillationWatchParameters(leak=3.0),
    "ring-down share 0.4": OscillationWatchParameters(ringdown_share=0.4),
    "ring-down share 0.5": OscillationWatchParameters(ringdown_share=0.5),
    "ring-down share 0.6 (before)": OscillationWatchParameters(ringdown_share=0.6),
    "ring-down share 0.8": OscillationWatchParameters(ringdown_share=0.8),
    "no saturation cue (before)": OscillationWatchParameters(saturation_s=0.0),
    "saturation 0.025 s": OscillationWatchParameters(saturation_s=0.025),
    "saturation 0.1 s": OscillationWatchParameters(saturation_s=0.1),
}
STUDIES = {"unstable": "every refused envelope node, each seed", "presets": "the presets"}


def unstable_nodes(envelope=None) -> list[tuple[float, float, float, float, str]]:
    """(D_d, Lambda_b, Lambda_a, softest failing stiffness, verdict there) of
    every node of z the envelope refuses, in grid order."""
    envelope = envelope or measured_envelope()
    z = envelope.axes["z"]
    use = [i for i, k in enumerate(z.stiffness) if k <= envelope.design_stiffness]
    out = []
    for idx in np.ndindex(z.verdict.shape[1:]):
        for ik in use:
            verdict = z.verdict[(ik, *idx)]
            if verdict != "stable":
                out.append((float(z.D_d[idx[0]]), float(z.Lambda_b[idx[1]]),
                            float(z.Lambda_a[idx[2]]), float(z.stiffness[ik]), str(verdict)))
                break
    return out


def _run(spec: RunSpec) -> dict:
    return {"D_d": spec.D_d, "Lambda_b": spec.Lambda_b, "Lambda_a": spec.Lambda_a,
            "stiffness": spec.stiffness, "seed": spec.seed,
            **watched_run(spec, alternatives=ALTERNATIVES).to_dict()}


def unstable_study(seeds=(0, 1)) -> dict:
    runs = []
    for D, lb, la, k, verdict in unstable_nodes():
        for seed in seeds:
            run = _run(RunSpec("z", D, lb, la, k, seed))
            run["envelope_verdict"] = verdict
            runs.append(run)
            print(json.dumps(run), flush=True)
    return {"seeds": list(seeds), "runs": runs}


def presets_study(seeds=(0, 1)) -> dict:
    from app.dashboard.presets import load_presets

    envelope = measured_envelope()
    runs = []
    for preset in load_presets():
        p = preset.params
        for k in (0.0, envelope.design_stiffness):
            for seed in seeds:
                spec = RunSpec("z", float(p.D_d[2]), float(p.Lambda_b[2]), float(p.Lambda_a[2]),
                               k, seed)
                run = _run(spec)
                run["preset"] = preset.name
                runs.append(run)
                print(json.dumps(run), flush=True)
    return {"seeds": list(seeds), "runs": runs}


def run_study(out: str, only: tuple[str, ...], seed: int | None = None) -> dict:
    from .study_runner import run_named_studies

    seeds = (0, 1) if seed is None else (seed,)
    run = {"unstable": lambda: unstable_study(seeds), "presets": lambda: presets_study(seeds)}
    os.makedirs(out, exist_ok=True)
    from dataclasses import asdict

    header = {"command": "uv run vdc-lab study watch --out static/report/watch",
              "watch": asdict(_FINAL),
              "alternatives": {name: asdict(p) for name, p in ALTERNATIVES.items()}}
    return run_named_studies(out, only, tuple(STUDIES), lambda name: run[name](), FILENAME, header)


__all__ = ["ALTERNATIVES", "STUDIES", "presets_study", "run_study", "unstable_nodes", "unstable_study"]
