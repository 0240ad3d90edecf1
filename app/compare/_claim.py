"""The paper's claim, measured: ``vdc`` against ``vdc_rigid`` on every protocol, in words
generated from the comparison's numbers (never written by hand).

The tick's cost is in the table but not in the claim: the claim is about
the rendered admittance, and the cost is measured inside a Ray worker on a
machine that other runs share (its spread is the load's, not the law's).

A difference counts when the two means differ by more than ``RELATIVE``
of the larger (and, for a frequency, by at least one line of the multisine)
and, where both have two or more seeds, their [5 %, 95 %] ranges do not
overlap. Otherwise the protocol shows no measurable difference.
"""

from __future__ import annotations

from app.experiments.frf import AXES

from ._table import ROWS, _f, frf_period

FLEXIBLE, RIGID = "vdc", "vdc_rigid"
#: Smallest relative difference that counts [-].
RELATIVE = 0.10
#: Protocols of the table that are not part of the claim (module docstring).
NOT_THE_CLAIM = ("bench",)


def decide(a: dict, b: dict, better: str, floor: float = 0.0) -> str:
    """Which of two spreads (``mean``, ``p5``, ``p95``, ``n``) is better: "a", "b" or "same"."""
    ma, mb = a["mean"], b["mean"]
    if better == "closer_to_zero":
        ma, mb, better = abs(ma), abs(mb), "lower"
    diff = abs(ma - mb)
    if diff <= RELATIVE * max(abs(ma), abs(mb)) or diff < floor:
        return "same"
    if a["n"] > 1 and b["n"] > 1 and not (a["p95"] < b["p5"] or b["p95"] < a["p5"]):
        return "same"
    a_better = ma < mb if better == "lower" else ma > mb
    return "a" if a_better else "b"


def _ratio(a: float, b: float) -> str:
    lo, hi = sorted((abs(a), abs(b)))
    return f"{hi / lo:.1f} times" if lo > 0 else "infinitely"


def _row_findings(doc: dict) -> list[tuple[str, str, str]]:
    """(verdict, label, text) per comparable row of the comparison table."""
    out = []
    prot = doc["protocols"]
    for label, protocol, key, scale, digits, better in ROWS:
        if protocol in NOT_THE_CLAIM:
            continue
        fa, fb = (prot[protocol].get(c, {}).get("spread", {}).get(key) for c in (FLEXIBLE, RIGID))
        if fa is None or fb is None:
            continue
        verdict = decide(fa, fb, better)
        text = (f"{label}: `vdc` {_f(scale * fa['mean'], digits)} against `vdc_rigid` "
                f"{_f(scale * fb['mean'], digits)}")
        if verdict != "same":
            text += f" ({_ratio(fa['mean'], fb['mean'])} {'smaller' if better != 'higher' else 'larger'} for `{FLEXIBLE if verdict == 'a' else RIGID}`)"
        out.append((verdict, label, text))
    ea, eb = (prot["envelope"].get(c) for c in (FLEXIBLE, RIGID))
    if ea and eb and "admissible_nodes" in ea and "admissible_nodes" in eb:
        na, nb = ea["admissible_nodes"], eb["admissible_nodes"]
        verdict = "same" if na == nb else ("a" if na > nb else "b")
        out.append((verdict, "stability envelope",
                    f"stability envelope on z (the Z-width): `vdc` admits {na} of {ea['points']} "
                    f"nodes, `vdc_rigid` {nb}"))
    return out


def _frf_findings(doc: dict) -> tuple[dict, list[str]]:
    """Counts of FRF cells (set, condition, force, axis) each law renders better, and the largest gaps."""
    prot = doc["protocols"]["frf"]
    fa, fb = prot.get(FLEXIBLE, {}).get("spread", {}), prot.get(RIGID, {}).get("spread", {})
    counts = {"a": 0, "b": 0, "same": 0}
    gaps = []
    s = doc["settings"]
    for st in s["frf_sets"]:
        for cond in s["frf_conditions"]:
            for src in s["frf_sources"]:
                for ax in AXES:
                    key = f"{st}.{cond}.{src}.{ax}.valid_up_to_hz"
                    if key not in fa or key not in fb:
                        continue
                    v = decide(fa[key], fb[key], "higher", floor=1.0 / frf_period(doc))
                    counts[v] += 1
                    if v != "same":
                        gaps.append((abs(fa[key]["mean"] - fb[key]["mean"]), st, cond, src, ax,
                                     fa[key]["mean"], fb[key]["mean"]))
    gaps.sort(reverse=True)
    text = [f"{st} set, {cond}, {src}-fed, {ax}: 1 dB / 5° up to {a:.1f} Hz with `vdc`, "
            f"{b:.1f} Hz with `vdc_rigid`" for _, st, cond, src, ax, a, b in gaps[:4]]
    return counts, text


def claim_lines(doc: dict) -> list[str]:
    """The verdict, protocol by protocol, from ``doc``'s numbers."""
    missing = [c for c in (FLEXIBLE, RIGID) if c not in doc["controllers"]]
    if missing:
        return ["| figure | considering joint flexibility |", "|---|---|",
                f"| all | not measured: {', '.join(f'`{c}`' for c in missing)} is not in this "
                "comparison |"]
    rows = _row_findings(doc)
    counts, gaps = _frf_findings(doc)
    word = {"a": "**pays**", "b": "**does not pay**: `vdc_rigid` better", "same": "no measurable difference"}
    lines = ["| figure: `vdc` against `vdc_rigid` | considering joint flexibility |", "|---|---|"]
    lines += [f"| {text} | {word[verdict]} |" for verdict, _, text in rows]
    lines += ["", "`vdc` renders the admittance with the flexible-joint layer (eqs. 24-41); `vdc_rigid` "
              "is the same VDC with the link side's required torque sent to the motors (eqs. 38-41 "
              "left out). A difference counts when it exceeds "
              f"{100 * RELATIVE:g} % (a frequency also by one multisine line, {1 / frf_period(doc):g} Hz) and, "
              "with two or more seeds each, the [5 %, 95 %] ranges do not overlap. The tick's cost "
              "is left out: it is not the rendering, and inside a Ray worker on a shared machine "
              "its spread is the load's. Every sentence here is generated from the comparison's "
              "JSON.", ""]
    for verdict, title in (("a", "Considering joint flexibility pays on"),
                           ("b", "It does not pay (`vdc_rigid` does better) on"),
                           ("same", "It makes no measurable difference on")):
        found = [label for v, label, _ in rows if v == verdict]
        lines.append(f"- {title} {len(found)} of {len(rows)} figures"
                     + (": " + "; ".join(found) + "." if found else "."))
    total = sum(counts.values())
    if total:
        lines.append(f"- Frequency response ({total} set / condition / force / axis cells): `vdc` "
                     f"holds 1 dB / 5° to a higher frequency in {counts['a']}, `vdc_rigid` in "
                     f"{counts['b']}, no measurable difference in {counts['same']}."
                     + (" The largest gaps: " + "; ".join(gaps) + "." if gaps else ""))
    pays = sum(v == "a" for v, _, _ in rows) + counts["a"]
    costs = sum(v == "b" for v, _, _ in rows) + counts["b"]
    lines += ["", f"In all: considering joint flexibility is measurably better on {pays} figures, "
              f"measurably worse on {costs}, and makes no measurable difference on the other "
              f"{len(rows) + total - pays - costs}."]
    return lines
