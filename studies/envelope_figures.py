"""The figures ``docs/envelope.md`` quotes from an envelope sweep's outputs, and what moved since a revision.

``uv run python -m studies.envelope_figures static/report/envelope --before REV``
reads the sweep's ``points.json`` and ``runs.jsonl`` (the per-run metrics of
``app.sweep.classifier``) in that folder, and the same ``points.json`` as
committed at git revision ``REV``, and prints as JSON:

* ``stable``: stable nodes per environment, and ``admissible`` nodes
  (stable in free space and every surface up to the design stiffness);
* ``seeds_disagree``: point-environment pairs whose seeds' verdicts differ;
* ``section53``: the section 5.3 z node's band RMS up to the design surface,
  contact force [N] and tool velocity [m/s] (the largest of its windows), over
  both seeds, and the velocity threshold over its largest (the margin);
* ``kd60_d200_cycles``: the tool velocity band RMS [m/s] of the limit-cycling
  runs at K_d/D_d = 60 1/s, D_d = 200 N s/m;
* with ``--before``: per environment, the nodes whose verdict changed (before
  -> now), and the nodes that left or joined the admissible set.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess

from app.sweep.runner import read_results

SECTION53 = (200.0, 0.2, 6.0)
DESIGN_STIFFNESS = 5000.0


def _node(p) -> tuple[float, float, float]:
    return (float(p["D_d"]), float(p["Lambda_b"]), float(p["Lambda_a"]))


def by_environment(points: list[dict]) -> dict[float, dict[tuple, str]]:
    """{stiffness: {(D_d, Lambda_b, Lambda_a): verdict}}."""
    out: dict[float, dict[tuple, str]] = {}
    for p in points:
        out.setdefault(float(p["stiffness"]), {})[_node(p)] = p["verdict"]
    return out


def admissible(env: dict[float, dict[tuple, str]], design: float = DESIGN_STIFFNESS) -> set:
    nodes = set(env[0.0])
    return {n for n in nodes if all(env[k][n] == "stable" for k in env if k <= design)}


def _band(metrics: dict, kind: str) -> float | None:
    values = [v for k, v in metrics.items() if k.startswith(f"{kind}_band_rms")]
    return max(values) if values else None


def figures(points: list[dict], runs: list[dict], before: list[dict] | None = None) -> dict:
    """The module docstring's figures from a sweep's points and runs (and a map before)."""
    env = by_environment(points)
    out = {"stable": {f"{k:g}": sum(v == "stable" for v in nodes.values()) for k, nodes in env.items()},
           "admissible": len(admissible(env)),
           "seeds_disagree": sum(len(set(p["seeds"].values())) > 1 for p in points),
           "pairs": len(points)}
    s53 = [r for r in runs if (r["spec"]["D_d"], r["spec"]["Lambda_b"], r["spec"]["Lambda_a"]) == SECTION53
           and r["spec"]["stiffness"] <= DESIGN_STIFFNESS]
    force = [f for r in s53 if (f := _band(r["metrics"], "force")) is not None]
    velocity = [v for r in s53 if (v := _band(r["metrics"], "velocity")) is not None]
    out["section53"] = {"verdicts": sorted({r["verdict"] for r in s53}),
                        "force_band_rms": [min(force), max(force)] if force else None,
                        "velocity_band_rms": [min(velocity), max(velocity)] if velocity else None,
                        "velocity_margin": 0.01 / max(velocity) if velocity else None}
    cycles = [_band(r["metrics"], "velocity") for r in runs
              if r["spec"]["D_d"] == 200.0 and r["spec"]["Lambda_a"] == 60.0
              and r["verdict"] == "limit_cycle"]
    cycles = [c for c in cycles if c is not None]
    out["kd60_d200_cycles"] = [min(cycles), max(cycles)] if cycles else None
    if before is not None:
        old = by_environment(before)
        out["changed"] = {f"{k:g}": [f"{n[0]:g}/{n[1]:g}/{n[2]:g}: {old[k][n]} -> {v}"
                                     for n, v in sorted(nodes.items()) if old[k][n] != v]
                          for k, nodes in env.items()}
        was, now = admissible(old), admissible(env)
        out["admissible_before"] = len(was)
        out["left_admissible"] = [f"{n[0]:g}/{n[1]:g}/{n[2]:g}" for n in sorted(was - now)]
        out["joined_admissible"] = [f"{n[0]:g}/{n[1]:g}/{n[2]:g}" for n in sorted(now - was)]
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", help="the sweep's --out folder (points.json, runs.jsonl)")
    ap.add_argument("--before", help="a git revision whose committed points.json to compare with")
    args = ap.parse_args(argv)
    with open(os.path.join(args.folder, "points.json")) as fh:
        points = json.load(fh)["points"]
    runs = list(read_results(os.path.join(args.folder, "runs.jsonl")).values())
    before = None
    if args.before:
        text = subprocess.run(["git", "show", f"{args.before}:{os.path.join(args.folder, 'points.json')}"],
                              capture_output=True, text=True, check=True).stdout
        before = json.loads(text)["points"]
    out = figures(points, runs, before)
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
