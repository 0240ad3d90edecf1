"""``vdc-lab sweep envelope``: the stability envelope of the admittance, on Ray.

Writes into ``out``:

* ``runs.jsonl``: one line per finished run (resume file; timings included);
* ``points.json``: one entry per grid point and environment: the verdict
  per seed, the worst, and the figures behind it (no timings: the same
  seeds give the same file);
* ``envelope.json``: the envelope the controller reads
  (``controller.envelope``), also copied to ``assets/`` (the arm's file,
  ``app.envelope_assets.envelope_asset_name``) unless told otherwise or no
  node is admissible (it would refuse every admittance: a warning instead);
* ``map_<stiffness>.png``: one map per environment (``maps``);
* ``summary.md`` and ``summary.json``: counts, the section 5.3 gains'
  verdicts, the throughput of this invocation.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import subprocess
from pathlib import Path

import numpy as np

from app.choices import DEFAULT_FORCE_SOURCE, DEFAULT_OBSERVER_RECIPE, DEFAULT_RENDERING

from app.plant.parameters import PlantParameters
from controller.envelope import AdmittanceEnvelope, environment
from controller.errors import StaleResults
from controller.robot import DEFAULT_ROBOT, ROBOTS
from controller.validation import choice

from .classifier import VERDICTS, Thresholds, classify
from .grid import SECTION53_Z, EnvelopeGrid, aggregate
from .fingerprint import code_fingerprint
from .runner import run_tasks, start_ray_or_none
from .scenario import RunSpec, timed_run

log = logging.getLogger(__name__)

#: Surfaces the controller must be stable against: the plant's default obstacle [N/m].
DESIGN_STIFFNESS = float(PlantParameters().obstacle.stiffness)


def envelope_task(spec: dict) -> dict:
    """One run, classified (a Ray task; JSON-ready result)."""
    run = RunSpec(**spec)
    signals, seconds = timed_run(run)
    verdict = classify(signals)
    return {"spec": spec, "seed": run.seed, "verdict": verdict.verdict,
            "metrics": verdict.metrics, "sim_seconds": len(signals.tau) * signals.dt,
            "compute_seconds": seconds, "pid": os.getpid()}


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def envelope_document(grid: EnvelopeGrid, verdict: np.ndarray, command: str,
                      design_stiffness: float = DESIGN_STIFFNESS,
                      robot: str = DEFAULT_ROBOT) -> dict:
    """The JSON the controller reads (``controller.envelope.AdmittanceEnvelope.from_dict``)."""
    return {
        "about": f"Measured admittance envelope of the {robot}, on the grid of 'axes' "
                 f"({len(grid.stiffness)} environments: "
                 f"{', '.join(environment(k) for k in grid.stiffness)}; "
                 f"{len(grid.seeds)} seed(s) {list(grid.seeds)}). Per axis: grid over D_d [N s/m], "
                 "Lambda_b = M_d/D_d [s], Lambda_a = K_d/D_d [1/s]; verdict[stiffness][D_d]"
                 "[Lambda_b][Lambda_a] is the worst over the seeds of 'stable', 'limit_cycle', "
                 "'saturated', 'diverged'. The controller accepts an admittance when every grid "
                 "node around it is stable in free space and against every surface up to "
                 "design_stiffness [N/m] (controller/envelope.py).",
        "robot": robot,
        "command": command,
        "commit": _commit(),
        "design_stiffness": design_stiffness,
        "seeds": list(grid.seeds),
        "time_scale": grid.time_scale,
        "thresholds": {k: v for k, v in Thresholds().__dict__.items()},
        "axes": {grid.axis: {"D_d": list(grid.D_d), "Lambda_b": list(grid.Lambda_b),
                             "Lambda_a": list(grid.Lambda_a),
                             "stiffness": list(grid.stiffness),
                             "verdict": verdict.tolist()}},
    }


def _section53_line(grid: EnvelopeGrid, verdict: np.ndarray) -> list[str]:
    d, lb, la = SECTION53_Z
    if grid.axis != "z" or d not in grid.D_d or lb not in grid.Lambda_b or la not in grid.Lambda_a:
        return []
    idx = (grid.D_d.index(d), grid.Lambda_b.index(lb), grid.Lambda_a.index(la))
    per_env = [(k, verdict[(ik, *idx)]) for ik, k in enumerate(grid.stiffness)]
    stable = [k for k, v in per_env if v == "stable" and k > 0]
    line = ", ".join(f"{environment(k)}: {v.replace('_', ' ')}" for k, v in per_env)
    out = [f"Section 5.3 z gains (D_d 200 N s/m, M_d/D_d 0.2 s, K_d/D_d 6 1/s): {line}."]
    run = 0.0
    for k, v in per_env:
        if v != "stable":
            break
        run = k
    if run > DESIGN_STIFFNESS:
        out.append(f"They are stable up to {run / 1e3:g} kN/m, stiffer than the "
                   f"{DESIGN_STIFFNESS / 1e3:g} kN/m design surface.")
    elif not stable:
        out.append("They are stable against no surface of the sweep.")
    return out


def summarize(grid: EnvelopeGrid, points: list[dict], verdict: np.ndarray, throughput,
              envelope: AdmittanceEnvelope, robot: str = DEFAULT_ROBOT,
              force_source: str = DEFAULT_FORCE_SOURCE) -> tuple[dict, str]:
    counts = {f"{k:g}": {v: int(np.sum(verdict[ik] == v)) for v in VERDICTS}
              for ik, k in enumerate(grid.stiffness)}
    admissible = envelope.admissible(grid.axis)
    summary = {"robot": robot, "grid": grid.to_dict(), "points": int(np.prod(grid.shape[1:])),
               "runs": len(grid.specs()), "verdict_counts": counts,
               "admissible_nodes": int(admissible.sum()),
               "design_stiffness": envelope.design_stiffness,
               "throughput": throughput.to_dict() if throughput else None}
    if force_source == "observer":  # the sweep's loops build the default observer model
        summary["observer_recipe"] = DEFAULT_OBSERVER_RECIPE
    lines = [f"# Admittance envelope of the {robot}, axis {grid.axis}", "",
             f"Grid: D_d {list(grid.D_d)} N s/m x M_d/D_d {list(grid.Lambda_b)} s x K_d/D_d "
             f"{list(grid.Lambda_a)} 1/s = {summary['points']} points; environments "
             f"{', '.join(environment(k) for k in grid.stiffness)}; seeds {list(grid.seeds)}: "
             f"{summary['runs']} runs of {RunSpec(grid.axis, 1, 0, 0, 0, 0, grid.time_scale).duration:g} s.",
             "", "| environment | " + " | ".join(VERDICTS) + " |",
             "|---|" + "---|" * len(VERDICTS)]
    for ik, k in enumerate(grid.stiffness):
        lines.append(f"| {environment(k)} | " + " | ".join(str(counts[f'{k:g}'][v])
                                                       for v in VERDICTS) + " |")
    lines += ["", f"Admissible nodes (stable in free space and up to "
                  f"{envelope.design_stiffness / 1e3:g} kN/m, every seed): "
                  f"{summary['admissible_nodes']} of {summary['points']}.", ""]
    lines += _section53_line(grid, verdict)
    if throughput:
        lines += ["", "Throughput of this invocation: " + throughput.line() + "."]
    lines += ["", "Maps: " + ", ".join(f"[{environment(k)}](map_{int(k)}.png)"
                                      for k in grid.stiffness)]
    return summary, "\n".join(lines) + "\n"


#: M_d/D_d [s] a virtual-model rendering sweeps instead of 0.
VIRTUAL_MODEL_SMALL_LAMBDA_B = (0.01, 0.02)


def grid_for_rendering(grid: EnvelopeGrid, rendering: str) -> EnvelopeGrid:
    """``grid`` as ``rendering`` (``app.rendering``) can run it.

    A virtual model needs a mass (M_d = 0 is refused before any run), so for
    a virtual-model rendering ``VIRTUAL_MODEL_SMALL_LAMBDA_B`` take the place
    of M_d/D_d = 0: a damping raised at a small M_d then stays inside the
    swept range.
    """
    from app.rendering import rendering as named_rendering

    if named_rendering(rendering).form != "virtual_model" or 0.0 not in grid.Lambda_b:
        return grid
    light = tuple(lb for lb in VIRTUAL_MODEL_SMALL_LAMBDA_B if lb not in grid.Lambda_b)
    return dataclasses.replace(grid, Lambda_b=tuple(sorted(
        light + tuple(lb for lb in grid.Lambda_b if lb > 0))))


def run_envelope_sweep(out: str, grid: EnvelopeGrid | None = None, address: str | None = None,
                       workers: int | None = None, assets_path: str | None = None,
                       progress: bool = True, limit: int | None = None,
                       command: str = "vdc-lab sweep envelope",
                       rendering: str = DEFAULT_RENDERING,
                       force_source: str = DEFAULT_FORCE_SOURCE,
                       robot: str = DEFAULT_ROBOT, ray: bool = True) -> dict | None:
    """Run (or resume) the sweep and write its outputs (module docstring), every
    run on ``robot`` (``controller.robot.ROBOTS``) with the admittance rendered
    as ``rendering`` (``app.rendering``) and fed by ``force_source``
    ("observer" or "sensor"); on Ray, or (``ray`` False, or a local Ray that
    does not start) in a pool of ``workers`` local processes.

    Returns the summary, or None if ``limit`` stopped it before the end.

    Raises:
        StaleResults: ``out`` holds runs of other code or of another arm
            (nothing is written then).
    """
    from .maps import plot_maps

    robot = choice(robot, "robot", ROBOTS)
    grid = grid_for_rendering(grid or EnvelopeGrid(), rendering)
    os.makedirs(out, exist_ok=True)
    results = os.path.join(out, "runs.jsonl")
    _refuse_other_arm(results, robot)
    # Where a local Ray keeps timing out at its start (a loaded machine), a local pool.
    on_ray = ray and start_ray_or_none(address, workers) is not None
    local = None if on_ray else (workers or os.cpu_count() or 1)
    specs = [dataclasses.replace(s, rendering=rendering, force_source=force_source, robot=robot)
             for s in grid.specs()]
    records, throughput = run_tasks(envelope_task, [s.to_dict() for s in specs],
                                    [s.key for s in specs], results,
                                    desc=f"envelope {grid.axis} ({robot})", progress=progress,
                                    limit=limit, fingerprint=code_fingerprint(robot),
                                    local_workers=local)
    if any(r is None for r in records):
        return None
    points, verdict = aggregate(grid, records)
    doc = envelope_document(grid, verdict, command, robot=robot)
    envelope = AdmittanceEnvelope.from_dict(doc)
    with open(os.path.join(out, "points.json"), "w") as fh:
        json.dump({"grid": grid.to_dict(), "points": points}, fh, indent=1)
    if assets_path and not envelope.admissible(grid.axis).any():
        # Installed, it would refuse every admittance (the arm's own defaults included).
        log.warning("%s: no admissible node on %s; not installed as %s (the arm keeps its "
                    "hand-set limits)", robot, grid.axis, assets_path)
        assets_path = None
    for path in [os.path.join(out, "envelope.json")] + ([assets_path] if assets_path else []):
        with open(path, "w") as fh:
            json.dump(doc, fh, indent=1)
    plot_maps(out, envelope, grid.axis)
    summary, text = summarize(grid, points, verdict, throughput, envelope, robot, force_source)
    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    with open(os.path.join(out, "summary.md"), "w") as fh:
        fh.write(text)
    print(text)
    return summary


def _refuse_other_arm(results: str, robot: str) -> None:
    """``StaleResults`` if ``results`` holds runs of an arm other than ``robot``
    (a run without a robot in its spec is the Gen3's)."""
    from .runner import read_results

    if not os.path.exists(results):
        return
    arms = sorted({(r.get("spec") or {}).get("robot", DEFAULT_ROBOT)
                   for r in read_results(results).values()})
    others = [a for a in arms if a != robot]
    if others:
        raise StaleResults(f"{results} holds runs of the {', '.join(others)}, not of the "
                           f"{robot}: a map is of one arm; choose another --out for the {robot}")
