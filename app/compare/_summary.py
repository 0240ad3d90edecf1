"""The comparison's JSON: every protocol's figures per controller, with their spread over seeds.

Each protocol's per-seed results are reduced by ``app.sweep.montecarlo.spread``
(mean, 5 % and 95 % quantile, count, keyed by dotted path) as the Monte Carlo
sweeps report theirs; runs that could not finish are listed under
``errors``; runs not made yet (an interrupted comparison written out) under
``missing``. The envelope's runs go through the envelope sweep's own
``aggregate`` and ``AdmittanceEnvelope``: the admissible nodes are the Z-width.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from app.sweep.montecarlo import spread


def _per_seed(pairs, combine) -> dict:
    """``spread`` over seeds of ``combine(results of one seed)``, and the errors."""
    results, errors = defaultdict(list), {}
    for item, rec in pairs:
        if "error" in rec:
            errors[_label(item)] = rec["error"]
        else:
            results[item["seed"]].append((item, rec["result"]))
    summaries = [combine(runs) for _, runs in sorted(results.items())]
    return {"spread": spread(summaries) if summaries else {}, "seeds": sorted(results),
            "errors": errors}


def _label(item: dict) -> str:
    keys = [k for k in ("seed", "axis", "set", "condition", "source", "run") if k in item]
    return ", ".join(f"{k} {item[k]}" for k in keys)


def _one(runs) -> dict:
    return runs[0][1]


def _push(runs) -> dict:
    return {"xyz"[item["axis"]]: r for item, r in runs}


def _frf(runs) -> dict:
    return {f"{it['set']}.{it['condition']}.{it['source']}": r for it, r in runs}


def _envelope(grid, pairs, command: str) -> dict:
    from controller.envelope import AdmittanceEnvelope

    from app.sweep.envelope_sweep import envelope_document
    from app.sweep.grid import aggregate

    errors = {_label(it): rec["error"] for it, rec in pairs if "error" in rec}
    if errors:
        return {"errors": errors}
    records = [dict(rec["result"], seed=it["spec"]["seed"]) for it, rec in pairs]
    _, verdict = aggregate(grid, records)
    envelope = AdmittanceEnvelope.from_dict(envelope_document(grid, verdict, command))
    admissible = envelope.admissible("z")
    counts = {f"{k:g}": {v: int(np.sum(verdict[ik] == v)) for v in
                         ("stable", "limit_cycle", "saturated", "diverged")}
              for ik, k in enumerate(grid.stiffness)}
    return {"admissible_nodes": int(admissible.sum()), "points": int(admissible.size),
            "design_stiffness": envelope.design_stiffness, "verdict_counts": counts,
            "verdict": verdict.tolist(), "admissible": admissible.tolist(), "errors": {}}


def laws(controllers) -> dict:
    """Each law's one-line summary and what it cannot render (``app.controllers``)."""
    from app.controllers import controller_spec

    out = {}
    for c in controllers:
        spec = controller_spec(c)
        out[c] = {"summary": spec.summary, "limitations": [str(lim) for lim in spec.limitations]}
    return out


def summarise(grid, grid_name: str, controllers, not_built: dict, items, records, command: str,
              throughput=None) -> dict:
    """The comparison document (``comparison.json``) of the runs done so far."""
    pairs = defaultdict(list)
    missing = defaultdict(int)
    for item, rec in zip(items, records):
        if rec is None:
            missing[f"{item['protocol']}/{item['controller']}"] += 1
        else:
            pairs[(item["protocol"], item["controller"])].append((item, rec))
    combine = {"bench": _one, "push": _push, "tracking": _one, "contact": _one, "frf": _frf}
    protocols: dict = {p: {} for p in ("push", "tracking", "contact", "frf", "envelope", "bench")}
    for (protocol, c), done in pairs.items():
        if protocol == "envelope" and f"{protocol}/{c}" in missing:
            continue  # an envelope is reported once all its runs are in
        if protocol == "envelope":
            protocols[protocol][c] = _envelope(grid.envelope, done, command)
        else:
            protocols[protocol][c] = _per_seed(done, combine[protocol])
    return {
        "about": "vdc-lab compare: every protocol on every controller. Figures are mean, 5 % and "
                 "95 % quantile over the seeds (n: seeds behind each, fewer where runs are "
                 "missing); errors: runs that could not finish; missing: runs not made yet, "
                 "per protocol/controller.",
        "grid": grid_name, "settings": grid.to_dict(), "controllers": list(controllers),
        "laws": laws(controllers),
        "not_built": dict(not_built), "command": command,
        "runs": {"total": len(items), "done": sum(r is not None for r in records)},
        "missing": dict(missing), "protocols": protocols,
        "throughput": throughput.to_dict() if throughput else None,
    }


def frf_curves(items, records) -> dict:
    """``{(set, condition, source, controller): per-axis result}`` of the first FRF seed."""
    out = {}
    for item, rec in zip(items, records):
        if item["protocol"] != "frf" or rec is None or "error" in rec:
            continue
        key = (item["set"], item["condition"], item["source"], item["controller"])
        if key not in out:
            out[key] = rec["result"]
    return out
