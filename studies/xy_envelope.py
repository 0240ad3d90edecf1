"""The admittance envelope in x and y, free space and against the soak's surface: what the soak's x/y draws stay in.

The envelope the controller reads (``assets/envelope.json``) is swept on z only,
so an x or y admittance is judged by nothing but the controller's hand-set
limits. This measures x and y on the coarse grid ``GRID`` (seed 0), each run
classified by the envelope sweep's classifier (``app.sweep.classifier``):

* **free space**: ``app.sweep.envelope_sweep`` along x and along y (the z
  map's scenario: approach, dwell, push and release along the axis, the
  other two axes at section 5.3's values);
* **against the surface** the soak touches (the plant's obstacle, 5 kN/m):
  the plant's obstacle is horizontal, so a run along x or y cannot approach
  it along its own axis. Here the same run along x (or y) is made while z
  (section 5.3's values) presses the tool onto the surface: x_d comes down
  ``GAP`` + 1 cm in z during the approach, the tool slides along the axis on
  the surface (its Coulomb friction included), is pushed along the axis, and
  is lifted off at the release. The normal contact force is what the
  classifier's contact test reads.

Both go into one envelope, ``assets/envelope_xy.json`` (axes x and y, free
space and 5 kN/m), from which ``app.soak`` draws its x/y admittances. The
controller does not read that file.

Run: ``uv run python -m studies.xy_envelope [--no-ray] [--contact-only]``; the free-space
outputs (points, summary, maps) go to ``static/report/envelope_xy/<axis>/``,
the contact runs to ``static/report/envelope_xy/contact_<axis>/`` and the
counts to ``static/report/envelope_xy/summary.json``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time

import numpy as np

from app.sweep.classifier import VERDICTS, classify
from app.sweep.envelope_sweep import DESIGN_STIFFNESS, run_envelope_sweep
from app.sweep.fingerprint import code_fingerprint
from app.sweep.grid import EnvelopeGrid, worst
from app.sweep.runner import run_tasks, start_ray_or_none
from app.sweep.scenario import AXES, GAP, MAX_DEPTH, RunSpec, _ScriptedApproach, run_scenario

OUT = "static/report/envelope_xy"
ASSET = "assets/envelope_xy.json"
COMMAND = "uv run python -m studies.xy_envelope"
#: The coarse grid (factor 4 in D_d): it brackets the soak's draws (D_d 60-600
#: N s/m, M_d/D_d 0.02-0.2 s, K_d/D_d 0-17 1/s).
GRID = {"D_d": (50.0, 200.0, 800.0), "Lambda_b": (0.0, 0.1, 0.2),
        "Lambda_a": (0.0, 6.0, 20.0), "seeds": (0,)}
#: The surface of the contact runs [N/m]: the plant's obstacle, which the soak sets.
SURFACE = DESIGN_STIFFNESS


class _OnTheSurface:
    """x_d of a contact run: the swept axis's scripted path plus z down onto the surface."""

    def __init__(self, along, down) -> None:
        self.along, self.down = along, down

    def sample(self, t: float):
        xa, va, aa = self.along.sample(t)
        xz, vz, az = self.down.sample(t)
        return xa + xz - self.down.x0, va + vz, aa + az


def contact_task(spec: dict) -> dict:
    """One run along x or y with the tool pressed on the surface (module docstring)."""
    run = RunSpec(**spec)
    normal = []
    start = time.perf_counter()

    def observe(sim, meas):
        if not normal:  # after the first tick (the settle phase, at home)
            home = sim.x_home
            sim.plant.set_obstacle(enabled=True, height=home[2] - GAP, stiffness=SURFACE)
            down = _ScriptedApproach(home, 2, GAP + MAX_DEPTH, run.time_scale)
            sim.trajectory = _OnTheSurface(sim.trajectory, down)
        normal.append(float(meas.contact_wrench[2]))

    signals = run_scenario(run, observe)
    signals = dataclasses.replace(signals, contact_force=np.asarray(normal[:len(signals.tau)]),
                                  has_surface=True)
    verdict = classify(signals)
    return {"spec": spec, "seed": run.seed, "verdict": verdict.verdict,
            "metrics": verdict.metrics, "sim_seconds": len(signals.tau) * signals.dt,
            "compute_seconds": time.perf_counter() - start}


def _contact_verdicts(axis: str, grid: EnvelopeGrid, ray: bool) -> np.ndarray:
    specs = grid.specs()
    local = None if ray and start_ray_or_none() is not None else (os.cpu_count() or 1)
    records, _ = run_tasks(contact_task, [s.to_dict() for s in specs],
                           [f"{s.key}|on={SURFACE:g}" for s in specs],
                           f"{OUT}/contact_{axis}/runs.jsonl", desc=f"xy contact {axis}",
                           progress=False, fingerprint=code_fingerprint(), local_workers=local)
    verdict = np.empty(grid.shape[1:], dtype=object)
    it = iter(records)
    points = []
    for i, d in enumerate(grid.D_d):
        for j, lb in enumerate(grid.Lambda_b):
            for k, la in enumerate(grid.Lambda_a):
                runs = [next(it) for _ in grid.seeds]
                verdict[i, j, k] = worst(r["verdict"] for r in runs)
                points.append({"D_d": d, "Lambda_b": lb, "Lambda_a": la,
                               "verdict": verdict[i, j, k],
                               "metrics": {str(r["seed"]): r["metrics"] for r in runs}})
    with open(f"{OUT}/contact_{axis}/points.json", "w") as fh:
        json.dump({"grid": grid.to_dict(), "surface": SURFACE, "points": points}, fh, indent=1)
    return verdict


def main(argv: list[str]) -> None:
    ray = "--no-ray" not in argv
    if "--contact-only" in argv:  # the contact runs alone (resumed by a full run), y first
        for axis in ("y", "x"):
            _contact_verdicts(axis, EnvelopeGrid(axis=axis, stiffness=(0.0,), **GRID), ray)
        return
    doc, counts = None, {}
    for axis in ("x", "y"):
        grid = EnvelopeGrid(axis=axis, stiffness=(0.0,), **GRID)
        out = f"{OUT}/{axis}"
        run_envelope_sweep(out, grid, command=COMMAND, ray=ray, progress=False)
        with open(f"{out}/envelope.json") as fh:
            one = json.load(fh)
        contact = _contact_verdicts(axis, grid, ray)
        entry = one["axes"][axis]
        entry["stiffness"] = [0.0, SURFACE]
        entry["verdict"] = [entry["verdict"][0], contact.tolist()]
        counts[axis] = {env: {v: int(np.sum(np.array(vs, dtype=object) == v)) for v in VERDICTS}
                        for env, vs in (("free", entry["verdict"][0]), ("surface", contact))}
        if doc is None:
            doc = one
        else:
            doc["axes"][axis] = entry
    assert set(doc["axes"]) == set(AXES[:2])
    doc["about"] = (f"x and y only (seed 0), free space and pressed on the {SURFACE / 1e3:g} kN/m "
                    "surface (studies/xy_envelope.py). " + doc["about"])
    doc["command"] = COMMAND
    with open(ASSET, "w") as fh:
        json.dump(doc, fh, indent=1)
    from controller.envelope import load_envelope

    env = load_envelope(ASSET)
    summary = {"command": COMMAND, "grid": GRID, "surface": SURFACE, "verdict_counts": counts,
               "admissible_nodes": {a: int(env.admissible(a).sum()) for a in ("x", "y")},
               "points": int(np.prod([len(GRID[k]) for k in ("D_d", "Lambda_b", "Lambda_a")]))}
    with open(f"{OUT}/summary.json", "w") as fh:
        json.dump(summary, fh, indent=2)
    print(json.dumps(summary, indent=2))
    print(f"wrote {ASSET}")


if __name__ == "__main__":
    main(sys.argv[1:])
