"""``vdc-lab experiment all``: every experiment, then ``report.md`` beside the paper."""

from __future__ import annotations

import json
import os

from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT, load_robot

from .common import json_default
from .report_sections import frf_lines, long_contact_lines, table3_spread_lines

#: The sub-folders ``experiment all`` writes, in report order.
PARTS = ("estimation", "drag", "contact", "frf", "contact_long", "estimation6",
         "frf_compensated", "contact_compensated")


def _f(x, digits=2) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def summaries_robot(summaries: dict, source: str = "the summaries") -> str:
    """The one arm ``summaries`` were measured on (a summary without a
    ``robot`` entry is the Gen3's); ``InvalidParameter`` if they mix arms."""
    robots = {s.get("robot", DEFAULT_ROBOT) for s in summaries.values() if isinstance(s, dict)}
    if len(robots) > 1:
        raise InvalidParameter(f"{source} mix arms ({', '.join(sorted(robots))}): one report "
                               "is of one arm")
    return robots.pop() if robots else DEFAULT_ROBOT


def observer_lines(summaries: dict) -> list[str]:
    """The observer model each part ran: the identified model of ``vdc-lab identify``
    in the recipe its summary records (``observer_recipe``, or Table 2's
    ``observer.recipe``); a part whose summary records none ran before the recipe
    was recorded, on the default of its day (``nominal_inertia``)."""
    parts: dict[str, list[str]] = {}
    for name, s in summaries.items():
        if not isinstance(s, dict) or name == "estimation6":
            continue
        observer = s.get("observer") if isinstance(s.get("observer"), dict) else {}
        recipe = s.get("observer_recipe") or observer.get("recipe")
        parts.setdefault(f"`{recipe}` recipe" if recipe else
                         "recipe not recorded (run before it was: `nominal_inertia`)",
                         []).append(name)
    said = "; ".join(f"{recipe} in {', '.join(names)}" for recipe, names in parts.items())
    return [f"Observer model: identified by `vdc-lab identify`; {said or 'no part'}"
            + ("; `estimation6` runs both recipes." if "estimation6" in summaries else ".")]


def write_report(out: str, summaries: dict) -> str:
    lines = ["# vdc-lab: our simulation beside the paper", ""]
    from app.plant import load_default_plant_parameters

    robot = summaries_robot(summaries)
    sensing = ("ideal sensors" if load_default_plant_parameters().simulation.ideal_sensors
               else "realistic sensing")
    if robot == DEFAULT_ROBOT:
        lines.append("Produced by `uv run vdc-lab experiment all --out " + out + "` on this code, "
                     f"on the default plant (`assets/plant.json`: {sensing}). "
                     "Plant model error and sensor noise on.")
    else:
        title = load_robot(robot).title
        lines.append(f"Produced by `uv run vdc-lab experiment all --robot {robot} --out {out}` "
                     f"(or from the parts there by `uv run vdc-lab experiment report --robot "
                     f"{robot} --out {out}`, each part's command on docs/robots/{robot}.md) "
                     f"on this code, on the {title} (`PlantParameters.for_robot({robot!r})`: "
                     f"{sensing}), with the observer model identified on it (`vdc-lab identify "
                     f"--robot {robot}`). Plant model error and sensor noise on. The paper's "
                     "figures are of the Gen3, set beside for scale only.")
    lines += ["", *observer_lines(summaries)]
    est = summaries.get("estimation")
    if est:
        lines += ["", "## Table 2: wrench estimation errors (observer vs ground truth)", ""]
        lines += table2_lines(est)
        lines += ["", "![estimation](estimation/fig4_5_estimation.png)"]
    drag = summaries.get("drag")
    if drag:
        lines += ["", "## Section 5.2: estimated vs fitted (eq. 18) force, RMS", ""]
        lines += drag_lines(drag)
        lines += ["", "![drag](drag/fig7_drag_translation.png)", "",
                  "![drag rotation](drag/fig8_drag_rotation.png)"]
    con = summaries.get("contact")
    if con:
        lines += ["", "## Table 3: actual admittance in z during contact", ""]
        lines += table3_lines(con)
        lines += ["", "![contact sensor](contact/sensor/fig10_contact_sensor.png)", "",
                  "![contact observer](contact/observer/fig11_contact_observer.png)"]
        if any("table3_spread" in r for r in con["runs"].values()):
            lines += table3_spread_lines(con, summaries.get("frf"))
    if summaries.get("frf"):
        lines += frf_lines(summaries["frf"])
    if summaries.get("contact_long"):
        lines += long_contact_lines(summaries["contact_long"])
    if summaries.get("estimation6"):
        lines += _estimation6_lines(summaries["estimation6"])
    if summaries.get("frf_compensated") or summaries.get("contact_compensated"):
        lines += ["", "# The compensated rendering (`app.rendering`)", "",
                  "The same measurements with the virtual-model admittance tracked ahead by the "
                  "force path's delay, the measured wrench compensated, no wrench filter (30 Hz "
                  "fed by the F/T sensor) and the observer at K_I = 200 1/s."]
    if summaries.get("contact_compensated"):
        lines += table3_spread_lines(summaries["contact_compensated"],
                                     summaries.get("frf_compensated"))
    if summaries.get("frf_compensated"):
        lines += frf_lines(summaries["frf_compensated"], prefix="frf_compensated/")
    path = os.path.join(out, "report.md")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(summaries, fh, indent=2, default=json_default)
    return path


def table2_lines(est: dict) -> list[str]:
    """Table 2 (``estimation/summary.json``): max and RMS error per axis, ours beside the paper's."""
    lines = ["| | x transl. | y transl. | z transl. | x rot. |", "|---|---|---|---|---|"]
    axes = ["x", "y", "z", "rx"]
    a = est["axes"]
    lines.append("| Max. error (ours) | " + " | ".join(
        f"{_f(a[k]['vs_truth']['max_error'])} {a[k]['unit']}" for k in axes) + " |")
    lines.append("| Max. error (paper) | " + " | ".join(
        f"{_f(a[k]['paper_reported']['max_error'])} {a[k]['unit']}" for k in axes) + " |")
    lines.append("| RMS error (ours) | " + " | ".join(
        f"{_f(a[k]['vs_truth']['rms_error'])} {a[k]['unit']}" for k in axes) + " |")
    lines.append("| RMS error (paper) | " + " | ".join(
        f"{_f(a[k]['paper_reported']['rms_error'])} {a[k]['unit']}" for k in axes) + " |")
    lines.append("| RMS % of peak (ours) | " + " | ".join(
        f"{_f(a[k]['vs_truth']['rms_error_pct'])} %" for k in axes) + " |")
    lines.append("| RMS % of peak (paper) | " + " | ".join(
        f"{_f(a[k]['paper_reported']['rms_error_pct'])} %" for k in axes) + " |")
    lines.append("| RMS vs F/T sensor (ours) | " + " | ".join(
        f"{_f(a[k]['vs_sensor']['rms_error'])} {a[k]['unit']}" for k in axes) + " |")
    lines.append("| F/T sensor vs truth, RMS (ours) | " + " | ".join(
        f"{_f(a[k]['sensor_vs_truth']['rms_error'])} {a[k]['unit']}" for k in axes) + " |")
    if "observer" in est:
        obs = est["observer"]
        kept = ", ".join(map(str, obs["load_joints"])) or "none (eq. 8 on every joint)"
        lines += ["", f"Observer model: `{obs['recipe']}` recipe, `{obs['friction_class']}` "
                  f"friction class of `vdc-lab identify`, load term kept on joints: {kept}."]
    return lines


def drag_lines(drag: dict) -> list[str]:
    """Section 5.2 (``drag/summary.json``): RMS of the estimated minus the eq. 18 force."""
    lines = ["| | x | y | z | x rot. |", "|---|---|---|---|---|"]
    a = drag["axes"]
    lines.append("| ours | " + " | ".join(
        f"{_f(a[k]['rms_est_minus_fit'], 3)} {a[k]['unit']}" for k in ["x", "y", "z", "rx"]) + " |")
    lines.append("| paper | " + " | ".join(
        f"{_f(a[k]['paper_rms'], 3)} {a[k]['unit']}" for k in ["x", "y", "z", "rx"]) + " |")
    return lines


def table3_lines(con: dict) -> list[str]:
    """Table 3 (``contact/summary.json``): the last contact's fit per force source, beside the paper."""
    lines = ["| | M_d (N s²/m) | D_d (N s/m) | K_d (N/m) | max y error in contact | force at deepest point (eq. 18 / measured) |",
             "|---|---|---|---|---|---|"]
    d = con["desired"]
    lines.append(f"| Desired | {_f(d['M'], 1)} | {_f(d['D'], 1)} | {_f(d['K'], 1)} | | |")
    for src in ("sensor", "observer"):
        r = con["runs"].get(src, {})
        t3 = r.get("table3")
        paper = con["paper_reported"][src]
        if t3:
            i, e = t3["identified"], t3["error_pct"]
            dp = r["deepest_point"]
            lines.append(
                f"| Ours, {src} force | {_f(i['M'], 1)} ({_f(e['M'], 1)} %) | {_f(i['D'], 1)} "
                f"({_f(e['D'], 1)} %) | {_f(i['K'], 1)} ({_f(e['K'], 1)} %) | "
                f"{_f(1000 * r['max_y_error_in_contact'], 2)} mm | "
                f"{_f(dp['predicted_force_eq18'])} / {_f(dp['measured_force'])} N |")
        lines.append(f"| Paper, {'measured' if src == 'sensor' else 'estimated'} force | "
                     f"{_f(paper['M'], 1)} | {_f(paper['D'], 1)} | {_f(paper['K'], 1)} | < 2.5 mm | 30.60 N |")
    return lines


def estimation6_lines(est6: dict) -> list[str]:
    """Six-axis interaction (``estimation6/summary.json``): worst seed per axis and recipe."""
    axes = ["fx", "fy", "fz", "nx", "ny", "nz"]
    lines = ["| | " + " | ".join(axes) + " |", "|---" * 7 + "|"]
    for recipe, r in est6["recipes"].items():
        w = r["worst"]
        lines.append(f"| RMS % of peak, {recipe} | " + " | ".join(
            f"{_f(w[a]['rms_error_pct'])} % (seed {r['worst_seed'][a]})" for a in axes) + " |")
        lines.append(f"| max error, {recipe} | " + " | ".join(
            f"{_f(w[a]['max_error'], 3)}" for a in axes) + " |")
    return lines


def _estimation6_lines(est6: dict) -> list[str]:
    """Six-axis interaction: worst model-error seed per axis, both observer recipes."""
    seeds = ", ".join(next(iter(est6["recipes"].values()))["per_seed"])
    lines = ["", "## Six-axis multisine interaction while moving (worst of model-error seeds "
             f"{seeds})", ""] + estimation6_lines(est6)
    lines += ["", f"Better recipe (smaller worst RMS %): **{est6['better_recipe']}**. "
              "Targets: forces <= 3 %, moments <= 5 %.", "",
              "![estimation6](estimation6/estimation6.png)"]
    return lines


def rebuild_report(out: str, robot: str | None = None) -> str:
    """``report.md`` again from the ``summary.json`` files already in ``out``'s
    sub-folders; ``robot`` given: they must be of that arm (``InvalidParameter``)."""
    summaries = {}
    for part in PARTS:
        path = os.path.join(out, part, "summary.json")
        if os.path.exists(path):
            with open(path) as fh:
                summaries[part] = json.load(fh)
    if not summaries:
        raise InvalidParameter(f"no experiment summaries under {out!r}: expected "
                               f"{', '.join(p + '/summary.json' for p in PARTS)}")
    found = summaries_robot(summaries, f"the summaries under {out!r}")
    if robot is not None and found != robot:
        raise InvalidParameter(f"the summaries under {out!r} are of the {found}, not the {robot} "
                               f"(pass --robot {found})")
    return write_report(out, summaries)
