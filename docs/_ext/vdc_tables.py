"""Result tables rendered from the experiments' summaries when the docs are built.

A page writes::

    ```{vdc-table} table2
    ```

and gets the table that ``app.experiments.report`` writes into ``report.md``,
made from the same ``summary.json``, followed by the file it was read from and
the command that wrote it. No result table on a docs page is typed by hand.
A summary that is missing or lacks a field fails the build (``-W``), naming the
file and the command that makes it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

from app.experiments import report, report_sections, rendering_match

import vdc_cause_tables as causes
import vdc_compare_tables as compare
import vdc_corner_tables as corner
import vdc_estimate_tables as estimates
import vdc_perf_tables as perf
import vdc_push_tables as push
import vdc_recipe_note as recipes
import vdc_robot_tables as robots
import vdc_stop_tables as stop
import vdc_study_tables as study
import vdc_sweep_tables as sweeps
import vdc_switch_tables as switch
import vdc_watch_tables as watch

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ("gen3", "fr3", "ur5")
#: The seeds of the 10-minute soaks on this code (``static/report/soak_kf/seedS_10min.json``).
SOAK_SEEDS = (0, 1, 2)
REPORT = "static/report"
ALL = "uv run vdc-lab experiment all --out static/report --seed 0"


@dataclass(frozen=True)
class Table:
    """One generated table: the summaries it reads, the command that writes them, the formatter.

    Attributes:
        files: summary files, relative to the repository root; ``{r}`` is replaced
            by the rendering's folder suffix ("" or "_compensated").
        command: the command that writes them (``{r}`` as above, ``{rendering}``
            by the rendering's name).
        render: the formatter, given the loaded files in order, returning Markdown lines.
    """

    files: tuple[str, ...]
    command: str
    render: Callable[..., list[str]]


TABLES: dict[str, Table] = {
    "table2": Table((f"{REPORT}/estimation/summary.json",), ALL, report.table2_lines),
    "table2-recipes": Table(
        tuple(f"{REPORT}/estimation_recipes/{r}_seed{s}/summary.json"
              for r in ("nominal_inertia", "identified") for s in (0, 1, 2)),
        "uv run vdc-lab experiment estimation --seed S --observer-recipe R --out "
        "static/report/estimation_recipes/R_seedS (R = nominal_inertia, identified; "
        "S = 0, 1, 2)", estimates.table2_recipes),
    "drag": Table((f"{REPORT}/drag/summary.json",), ALL, report.drag_lines),
    "table3": Table((f"{REPORT}/contact/summary.json",), ALL, report.table3_lines),
    "table3-spread": Table(
        (f"{REPORT}/contact{{r}}/summary.json", f"{REPORT}/frf{{r}}/summary.json"),
        "uv run vdc-lab experiment contact --rendering {rendering} --out static/report/contact{r}",
        report_sections.table3_spread_table),
    "frf-bands": Table((f"{REPORT}/frf{{r}}/summary.json",),
                       "uv run vdc-lab experiment frf --rendering {rendering} --out static/report/frf{r}",
                       report_sections.frf_band_table),
    "frf-fits": Table((f"{REPORT}/frf{{r}}/summary.json",),
                      "uv run vdc-lab experiment frf --rendering {rendering} --out static/report/frf{r}",
                      report_sections.frf_fit_table),
    "frf-held": Table((f"{REPORT}/frf{{r}}/summary.json",),
                      "uv run vdc-lab experiment frf --rendering {rendering} --out static/report/frf{r}",
                      report_sections.held_table),
    "frf-force-read": Table((f"{REPORT}/frf{{r}}/summary.json",),
                            "uv run vdc-lab experiment frf --rendering {rendering} --out static/report/frf{r}",
                            report_sections.force_read_table),
    "long-contact": Table((f"{REPORT}/contact_long/summary.json",),
                          "uv run vdc-lab experiment contact --duration 60 --out static/report/contact_long",
                          lambda s: report_sections.long_contact_table(s) + [""]
                          + report_sections.long_contact_notes(s)),
    "estimation6": Table((f"{REPORT}/estimation6/summary.json",),
                         "uv run vdc-lab experiment estimation6 --out static/report/estimation6 --seed 0",
                         report.estimation6_lines),
    "saturation": Table((f"{REPORT}/saturation.json",),
                        "uv run vdc-lab study saturation --out static/report", sweeps.saturation),
    "montecarlo-contact": Table(
        (f"{REPORT}/montecarlo/contact/montecarlo.json",
         f"{REPORT}/montecarlo/contact_compensated/montecarlo.json"),
        "uv run vdc-lab sweep montecarlo contact --seeds 8 (and --rendering compensated)",
        sweeps.montecarlo_contact),
    "montecarlo-estimation": Table((f"{REPORT}/montecarlo/estimation/montecarlo.json",),
                                   "uv run vdc-lab sweep montecarlo estimation --seeds 8",
                                   sweeps.montecarlo_estimation),
    "envelope": Table((f"{REPORT}/envelope{{r}}/summary.json",),
                      "uv run vdc-lab sweep envelope{flags} --out static/report/envelope{r}", sweeps.envelope),
    "browser-bench": Table(
        ("static/bench_browser.json", "static/bench_browser_run2.json", "static/bench_browser_run3.json",
         "static/bench_browser_no_realtime.json"),
        "uv run vdc-lab bench --browser --json FILE (three runs; the last with --no-realtime)",
        sweeps.browser_bench),
    "tick-instructions": Table(
        ("static/tick_instructions_before.json", "static/tick_instructions.json"),
        "uv run python -m benchmarks.tick_instructions --ticks 200 --json FILE (now: this code; "
        "before: commit 6000758, the kernels before their arrays were bound once)",
        perf.tick_instructions),
    "tick-bench-before-after": Table(
        ("static/bench_before.json", "static/bench.json", "static/bench_before_run2.json",
         "static/bench_run2.json"),
        "uv run vdc-lab bench --json FILE, alternated: commit 6000758 (before), this code (now), "
        "before, now", perf.tick_bench_before_after),
    "solver-options": Table(("static/solver_options.json",),
                            "uv run python -m benchmarks.solver_options --ticks 3000 --rounds 2 "
                            "--json static/solver_options.json", perf.solver_options),
    "tick-instructions-pool": Table(
        ("static/tick_instructions_parent.json", "static/tick_instructions_pool.json"),
        "uv run python -m benchmarks.tick_instructions --ticks 200 --json FILE (before: commit "
        "0f851cd, each Measurement made anew; now: this code)", perf.tick_instructions),
    "snapshot-instructions": Table(
        ("static/snapshot_instructions.json",),
        "uv run python -m benchmarks.snapshot_instructions --calls 2000 "
        "--json static/snapshot_instructions.json", perf.snapshot_instructions),
    "tick-bench-pool": Table(
        ("static/bench_pool_before.json", "static/bench_pool.json"),
        "uv run vdc-lab bench --json FILE, one run each, one after the other: commit 0f851cd "
        "(before), this code (now)", perf.tick_bench_before_after),
    "substeps-cost": Table(("static/substeps.json",),
                           "uv run python -m benchmarks.substeps --ticks 3000 --rounds 2 "
                           "--count-ticks 100 --json static/substeps.json", perf.substeps_cost),
    "substeps-readings": Table(("static/substeps.json",),
                               "uv run python -m benchmarks.substeps --ticks 3000 --rounds 2 "
                               "--count-ticks 100 --json static/substeps.json",
                               perf.substeps_readings),
    "foxglove-bench": Table(
        ("static/bench_foxglove.json", "static/bench_foxglove_run2.json", "static/bench_foxglove_run3.json"),
        "uv run vdc-lab bench --foxglove --json FILE (three runs, one after the other)",
        sweeps.foxglove_bench),
    "rendering-ablation": Table(
        tuple(f"{REPORT}/rendering{d}/rendering_study.json" for d in ("", "_seed1", "_seed2")),
        "uv run vdc-lab study rendering --out static/report/rendering (and --seed 1, --seed 2)",
        study.rendering_ablation),
    "statics": Table((f"{REPORT}/statics/statics_study.json",),
                     "uv run vdc-lab study statics --out static/report/statics", study.statics),
    "statics-friction": Table((f"{REPORT}/statics/statics_study.json",),
                              "uv run vdc-lab study statics --out static/report/statics",
                              study.statics_friction),
    "friction-scale": Table((f"{REPORT}/robustness/robustness_study.json",),
                            "uv run vdc-lab study robustness --only friction_scale --out static/report/robustness",
                            study.friction_scale),
    "joint-springs": Table(
        tuple(f"{REPORT}/robustness{d}/robustness_study.json" for d in ("", "_seed1")),
        "uv run vdc-lab study robustness --only joint_springs --out static/report/robustness (and --seed 1)",
        study.joint_springs),
    "observer-friction": Table(
        tuple(f"{REPORT}/robustness{d}/robustness_study.json" for d in ("", "_seed1", "_seed2")),
        "uv run vdc-lab study robustness --only observer_friction --out static/report/robustness "
        "(and --seed 1, --seed 2)", study.observer_friction),
    "robot-oscillation": Table((f"{REPORT}/robustness/robustness_study.json",),
                               "uv run vdc-lab study robustness --only robot_oscillation --out "
                               "static/report/robustness", study.robot_oscillation),
    "sensing-wrench-filter": Table((f"{REPORT}/sensing/sensing_study.json",),
                                   "uv run vdc-lab study sensing --out static/report/sensing --seed 0",
                                   study.sensing_wrench_filter),
    "sensing-friction-six-axis": Table((f"{REPORT}/sensing/sensing_study.json",),
                                       "uv run vdc-lab study sensing --out static/report/sensing --seed 0",
                                       lambda s: study.sensing_friction_budget(s, "six_axis_truth_fed")),
    "sensing-friction-table2": Table((f"{REPORT}/sensing/sensing_study.json",),
                                     "uv run vdc-lab study sensing --out static/report/sensing --seed 0",
                                     lambda s: study.sensing_friction_budget(s, "table2")),
    "kf-soak": Table(
        tuple(f"{REPORT}/soak_kf/seed{s}_10min.json" for s in SOAK_SEEDS),
        "uv run vdc-lab soak --minutes 10 --seed S --json static/report/soak_kf/seedS_10min.json "
        f"(S = {', '.join(map(str, SOAK_SEEDS))})", estimates.kf_soak),
    "kf-soak-before-refusal": Table(
        tuple(f"{REPORT}/soak_kf/seed{s}_10min_before_refusal.json" for s in range(3)),
        "uv run vdc-lab soak --minutes 10 --seed S --json static/report/soak_kf/seedS_10min.json "
        "(S = 0, 1, 2; on the soft limits' re-solution, before the refusals beside the map, "
        "stopped early; committed in 274ac59, kept as "
        "seedS_10min_before_refusal.json)", estimates.kf_soak),
    "kf-soak-before-resolve": Table(
        tuple(f"{REPORT}/soak_kf/seed{s}_10min_before_resolve.json" for s in range(3)),
        "uv run vdc-lab soak --minutes 10 --seed S --json static/report/soak_kf/seedS_10min.json "
        "(S = 0, 1, 2; at commit 8e1f805, before the soft limits' re-solution; kept as "
        "seedS_10min_before_resolve.json)", estimates.kf_soak),
    "kf-soak-before": Table(
        tuple(f"{REPORT}/soak_kf/seed{s}.json" for s in range(3)),
        "uv run vdc-lab soak --minutes M --seed S --json static/report/soak_kf/seedS.json "
        "(S = 0, 1, 2; M = 10, 3, 3; before k_f_hat was kept through holds)", estimates.kf_soak),
    **{name: Table((f"{REPORT}/soak_kf/drift_{law}_seed0.json",),
                   f"uv run python -m benchmarks.kf_drift --minutes 1 --seed 0 --kf-law {law} "
                   f"--json static/report/soak_kf/drift_{law}_seed0.json", estimates.kf_drift)
       for name, law in (("kf-drift", "eq40"), ("kf-drift-dead-zone", "dead_zone"))},
    "kf-push": Table(tuple(f"{REPORT}/soak_kf/drift_push_{law}_seed0.json"
                           for law in ("eq40", "dead_zone")),
                     "uv run python -m benchmarks.kf_drift --minutes 1 --use push --kf-law L "
                     "--json static/report/soak_kf/drift_push_L_seed0.json (L = eq40, dead_zone)",
                     estimates.kf_laws),
    **{f"static-friction-{name}": Table(
        (f"{REPORT}/sensing/sensing_study.json",),
        "uv run vdc-lab study sensing --out static/report/sensing --seed 0 --only static_friction",
        lambda s, run=run: estimates.static_friction(s, run))
       for name, run in (("table2", "table2"), ("six-axis", "six_axis_truth_fed"))},
    **{f"friction-{name}": Table(
        (f"{REPORT}/friction/friction_study.json",),
        "uv run vdc-lab study friction --out static/report/friction --seed 0", render)
       for name, render in (("models", estimates.friction_models),
                            ("held-out", estimates.friction_held_out))},
    "friction-baseline": Table(
        (f"{REPORT}/friction_baseline/friction_baseline.json",),
        "uv run vdc-lab study friction_baseline --out static/report/friction_baseline "
        "--only robot_0,robot_1,robot_2,robot_3,robot_4", estimates.friction_baseline),
    "friction-baseline-quick": Table(
        (f"{REPORT}/friction_baseline/quick/friction_baseline.json",),
        "uv run vdc-lab study friction_baseline --out static/report/friction_baseline/quick "
        "--only quick", lambda s: estimates.friction_baseline(s, quick=True)),
    "frf-given-force": Table((f"{REPORT}/frf_compensated/summary.json",),
                             "uv run vdc-lab experiment frf --rendering compensated --out "
                             "static/report/frf_compensated", study.given_force_read),
    "controllers-tuning": Table((f"{REPORT}/controllers/controllers_study.json",),
                                "uv run vdc-lab study controllers --out static/report/controllers",
                                study.controllers_tuning),
    "controllers-statics": Table((f"{REPORT}/controllers/controllers_study.json",),
                                 "uv run vdc-lab study controllers --out static/report/controllers",
                                 study.controllers_statics),
    "controllers-residual": Table((f"{REPORT}/controllers/controllers_study.json",),
                                  "uv run vdc-lab study controllers --out static/report/controllers "
                                  "--only residual", study.controllers_residual),
    "controllers-tf-saturation": Table(
        (f"{REPORT}/controllers/torque_feedback_saturation/torque_feedback_saturation.json",),
        "uv run vdc-lab study torque_feedback_saturation --out "
        "static/report/controllers/torque_feedback_saturation --only node,cases",
        causes.torque_feedback_saturation),
    "controllers-tf-nodes": Table(
        (f"{REPORT}/controllers/torque_feedback_saturation/torque_feedback_saturation.json",),
        "uv run vdc-lab study torque_feedback_saturation --out "
        "static/report/controllers/torque_feedback_saturation --only nodes",
        causes.torque_feedback_nodes),
    "rendering-match": Table((f"{REPORT}/frf/summary.json", f"{REPORT}/frf_compensated/summary.json"),
                             "uv run vdc-lab experiment frf --rendering paper --out static/report/frf "
                             "(and --rendering compensated --out static/report/frf_compensated)",
                             rendering_match.match_table),
    "watch-presets": Table((f"{REPORT}/watch/watch_study.json",),
                           "uv run vdc-lab study watch --out static/report/watch",
                           study.watch_presets),
    "watch-settings": Table((f"{REPORT}/watch/watch_study.json",),
                            "uv run vdc-lab study watch --out static/report/watch",
                            study.watch_settings),
    "watch-soak": Table(tuple(f"{REPORT}/soak_kf/seed{s}_10min.json" for s in SOAK_SEEDS),
                        "uv run vdc-lab soak --minutes 10 --seed S --json "
                        f"static/report/soak_kf/seedS_10min.json (S = "
                        f"{', '.join(map(str, SOAK_SEEDS))})",
                        lambda *runs: watch.soak_seeds(SOAK_SEEDS, *runs)),
    "watch-soak-blend0.05": Table(
        tuple(f"{REPORT}/soak_kf/seed{s}_10min_blend0.05.json" for s in range(3)),
        "uv run vdc-lab soak --minutes 10 --seed S --json static/report/soak_kf/seedS_10min.json "
        "(S = 0, 1, 2; on the blended re-solution at resolve_blend 0.05 rad/s, committed in "
        "235af88, kept as seedS_10min_blend0.05.json)",
        lambda *runs: watch.soak_seeds((0, 1, 2), *runs)),
    "watch-soak-before-refusal": Table(
        tuple(f"{REPORT}/soak_kf/seed{s}_10min_before_refusal.json" for s in range(3)),
        "uv run vdc-lab soak --minutes 10 --seed S --json static/report/soak_kf/seedS_10min.json "
        "(S = 0, 1, 2; on the soft limits' re-solution, before the refusals beside the map, "
        "stopped early; committed in 274ac59, kept as "
        "seedS_10min_before_refusal.json)", lambda *runs: watch.soak_seeds((0, 1, 2), *runs)),
    "watch-soak-stops": Table(tuple(f"{REPORT}/soak_kf/seed{s}_10min.json" for s in SOAK_SEEDS),
                              "uv run vdc-lab soak --minutes 10 --seed S --json "
                              f"static/report/soak_kf/seedS_10min.json (S = "
                              f"{', '.join(map(str, SOAK_SEEDS))})",
                              lambda *runs: corner.soak_stops(SOAK_SEEDS, *runs)),
    "watch-corner-soak": Table((f"{REPORT}/watch/watch_corner_soak_seed1.json",),
                               "uv run vdc-lab study watch_corner_soak --out static/report/watch "
                               "--seed 1", corner.corner_soak),
    "watch-joint6-rest": Table((f"{REPORT}/watch/watch_corner_soak_seed1.json",),
                               "uv run vdc-lab study watch_corner_soak --out static/report/watch "
                               "--seed 1 --only joint6_rest", corner.joint6_rest),
    "watch-stop-windup": Table((f"{REPORT}/watch/stop/stop_windup.json",),
                               "uv run vdc-lab study stop_windup --out static/report/watch/stop",
                               corner.stop_windup),
    "watch-stop-seed0-120s": Table((f"{REPORT}/watch/stop/stop_windup.json",),
                                   "uv run vdc-lab study stop_windup --out static/report/watch/stop "
                                   "--only seed0_120s", corner.stop_soak_window("seed0_120s")),
    **{f"watch-stop-{name.replace('_', '-')}": Table(
        (f"{REPORT}/watch/stop/stop_windup.json",),
        f"uv run vdc-lab study stop_windup --out static/report/watch/stop --only {name}",
        corner.stop_soak_window(name))
       for name in ("seed0_120s_before", "seed0_120s_no_resolve", "seed2_280s",
                    "seed2_280s_before", "seed2_280s_blend0.5", "seed2_280s_blend0.2",
                    "seed0_598s", "seed0_598s_blend0.2", "seed2_394s", "seed2_394s_blend0.2",
                    "seed2_392s")},
    "watch-stop-blends": Table((f"{REPORT}/watch/stop/stop_windup.json",),
                               "uv run vdc-lab study stop_windup --out static/report/watch/stop "
                               "--only W,W_before,W_blend0.2,W_blend0.5 (W = seed0_120s, "
                               "seed2_280s, seed0_598s, seed2_394s)", watch.stop_blends),
    "watch-stop-seed2-392s-causes": Table(
        (f"{REPORT}/watch/stop/stop_windup.json",),
        "uv run vdc-lab study stop_windup --out static/report/watch/stop --only "
        "seed2_392s,seed2_392s_V (V = each variant of the table)",
        stop.stop_causes("seed2_392s", ("default", "joint6_stop_out", "joint6_free", "obstacle_soft",
                                        "obstacle_off", "truth_fed", "no_inertia", "damped",
                                        "no_resolve", "margin0.25", "margin0.5", "margin1",
                                        "band0.25", "band0.5", "band1", "rdamp0.1", "rdamp0.2",
                                        "band0.5_rdamp0.1"), 392.0)),
    "watch-stop-geometry": Table((f"{REPORT}/watch/stop/stop_windup.json",),
                                 "uv run vdc-lab study stop_windup --out static/report/watch/stop "
                                 "--only seed0_120s_blend0.2,seed0_598s_blend0.2,"
                                 "seed2_280s_blend0.2,seed2_394s_blend0.2,seed2_392s",
                                 stop.stop_geometry),
    **{name: Table(
        (f"{REPORT}/watch/stop/stop_windup.json", f"{REPORT}/watch/stop/soak_path_firings.json"),
        "uv run vdc-lab study stop_windup --out static/report/watch/stop --only "
        "seed2_392s,seed2_392s_V; uv run vdc-lab study soak_path_firings --out "
        "static/report/watch/stop --only seed1_38s,seed1_207s,seed1_38s_V,seed1_207s_V "
        "(V = each variant of the table)", stop.firing_candidates(variants))
       for name, variants in (
           ("watch-firing-candidates", ("default", "sr0.12_0.05", "sr0.12_0.1", "sr0.2_0.1",
                                        "sr0.25_0.15", "speed1.2218", "speed2", "acc_lp4",
                                        "acc_lp3.5", "acc_lp2.5")),
           ("watch-firing-probes", ("default", "kb_half", "kb_double", "kvphi_half",
                                    "kvphi_double", "acc_lp10", "acc_lp4", "acc_lp2.5",
                                    "no_inertia")))},
    "watch-acceleration-cutoff": Table(
        (f"{REPORT}/watch/stop/acceleration_cutoff.json",
         *(f"{REPORT}/watch/stop/seed{s}/acceleration_cutoff.json" for s in (1, 2))),
        "uv run vdc-lab study acceleration_cutoff --out static/report/watch/stop --only "
        "cutoff5,cutoff4,cutoff3.5,cutoff2.5; the same with --seed S --out "
        "static/report/watch/stop/seedS --only cutoff5,cutoff4 (S = 1, 2)", stop.acceleration_cutoff),
    "watch-acceleration-cutoff-soaks": Table(
        (f"{REPORT}/watch/stop/acceleration_cutoff.json",
         *(f"{REPORT}/soak_kf/seed{s}_10min.json" for s in SOAK_SEEDS)),
        "uv run vdc-lab study acceleration_cutoff --out static/report/watch/stop --only "
        "soak_seed0_cutoff4,soak_seed1_cutoff4,soak_seed2_cutoff4", stop.acceleration_cutoff_soaks),
    "watch-path-seed1-38s": Table((f"{REPORT}/watch/stop/soak_path_firings.json",),
                                  "uv run vdc-lab study soak_path_firings --out "
                                  "static/report/watch/stop --only seed1_38s",
                                  corner.stop_soak_window("seed1_38s")),
    "watch-path-seed1-207s": Table((f"{REPORT}/watch/stop/soak_path_firings.json",),
                                   "uv run vdc-lab study soak_path_firings --out "
                                   "static/report/watch/stop --only seed1_207s",
                                   corner.stop_soak_window("seed1_207s")),
    "watch-path-from-home": Table((f"{REPORT}/watch/stop/soak_path_firings.json",),
                                  "uv run vdc-lab study soak_path_firings --out "
                                  "static/report/watch/stop", corner.path_from_home),
    "watch-corner": Table(tuple(f"{REPORT}/watch/watch_corner_seed{s}.json" for s in range(2)),
                          "uv run vdc-lab study watch_corner --out static/report/watch --seed S "
                          "(S = 0, 1)", corner.corner),
    "watch-soak-before-resolve": Table(
        tuple(f"{REPORT}/soak_kf/seed{s}_10min_before_resolve.json" for s in range(3)),
        "uv run vdc-lab soak --minutes 10 --seed S --json static/report/soak_kf/seedS_10min.json "
        "(S = 0, 1, 2; at commit 8e1f805, before the soft limits' re-solution; kept as "
        "seedS_10min_before_resolve.json)", lambda *runs: watch.soak_seeds((0, 1, 2), *runs)),
    "watch-soak-before": Table(("static/soak10_watch.json",),
                               "uv run vdc-lab soak --minutes 10 --seed 0 --json "
                               "static/soak10_watch.json (at commit 47903fe, the z map before "
                               "its re-sweep)", lambda seed0: watch.soak_seeds((0,), seed0)),
    "watch-soft-limit": Table((f"{REPORT}/watch/causes_soft_limit.json",),
                              "uv run python -m studies.watch_causes soft_limit", watch.soft_limit),
    "watch-soft-limit-inertia": Table((f"{REPORT}/watch/causes_soft_limit_inertia.json",),
                                      "uv run python -m studies.watch_causes soft_limit_inertia",
                                      watch.soft_limit_inertia),
    "watch-soak-firings": Table((f"{REPORT}/watch/causes_soak.json",),
                                "uv run python -m studies.watch_causes soak 2.55 (these figures: its "
                                "recorder run as a script before it became the module, over the "
                                "seed-0 soak's first 150 s, each firing summarised by "
                                "firing_summary)", watch.soak_firings),
    **{f"watch-factors-{part}": Table(
        (f"{REPORT}/watch/watch_factors_seed0.json",),
        "uv run vdc-lab study watch_factors --out static/report/watch --seed 0" + (
            "" if part == "soak" else f" --only {'xy_in_sweep' if part == 'xy' else part}"),
        function) for part, function in (("soak", watch.factors_soak), ("xy", watch.factors_xy),
                                         ("path", watch.factors_path))},
    "watch-modes": Table(
        tuple(f"{REPORT}/watch/watch_modes_seed{s}.partial.json" for s in range(3)),
        "uv run vdc-lab study watch_modes --out static/report/watch --seed S (S = 0, 1, 2; on "
        "commit 5755fb7's loop, before the soft limits' re-solution; stopped early: the "
        "firings reached)", watch.firing_modes),
    "watch-modes-resolved": Table(
        (f"{REPORT}/watch/watch_modes_resolved_seed0.json",),
        "uv run vdc-lab study watch_modes --out static/report/watch --seed 0 (on this code, to "
        "the last firing of the re-run soak's partial report; written to "
        "watch_modes_resolved_seed0.json)", watch.firing_modes),
    "watch-modes-refusal": Table(
        (f"{REPORT}/watch/refusal/watch_modes_seed2.json",),
        "uv run vdc-lab study watch_modes --out static/report/watch/refusal --seed 2 (on this "
        "code, the y refusal in force)", watch.firing_modes),
    "envelope-xy": Table((f"{REPORT}/envelope_xy/summary.json",),
                         "uv run python -m studies.xy_envelope", watch.xy_envelope),
    "watch-soak-3min": Table(("static/soak3_watch.json",),
                             "uv run vdc-lab soak --minutes 3 --seed 0 --json static/soak3_watch.json",
                             study.watch_soak),
    "watch-soak-2min": Table(("static/soak_watch.json",),
                             "uv run vdc-lab soak --minutes 2 --json static/soak_watch.json (as "
                             "committed in 6d15123: the watch before, 0.5 s unbroken)", study.watch_soak),
    "watch-soak-sustain0.1": Table(
        ("static/soak10_watch_sustain0.1.json",),
        "uv run vdc-lab soak --minutes 10 --json static/soak10_watch.json (at commit d6aa932, "
        "with OscillationWatchParameters.sustain_s = 0.1 s)", study.watch_soak),
    "throughput": Table((f"{REPORT}/envelope/throughput.json",),
                        "uv run vdc-lab sweep throughput --runs 4 --json static/report/envelope/throughput.json",
                        sweeps.throughput),
    "switch-drag": Table(("static/report/switch_drag.json",),
                         "uv run python -m benchmarks.switch_drag --json static/report/switch_drag.json",
                         switch.switch_drag),
    "push-step": Table(tuple(f"{REPORT}/push/step_{run}.json"
                             for run in ("observer_0.3", "observer_10", "truth_0.3")),
                       "uv run vdc-lab push --axis fz --shape step --amplitude 10 --duration 2 "
                       "--mdk 20,300,1500 --force-source S --settle T --json "
                       "static/report/push/step_S_T.json (S T = observer 0.3, observer 10, truth 0.3)",
                       push.push_step),
    "robots": Table(tuple(f"assets/robots/{r}.json" for r in ("gen3", "fr3", "ur5")),
                    "uv run vdc-lab info --robot NAME (which prints what the plant reads from "
                    "these hand-written data files, every number with its source)",
                    robots.descriptions),
    **{f"robot-sources-{r}": Table((f"assets/robots/{r}.json",),
                                   f"uv run vdc-lab info --robot {r} (which prints what the plant reads "
                                   "from this hand-written data file)", robots.sources)
       for r in ("gen3", "fr3", "ur5")},
    "robots-push": Table((f"{REPORT}/arms/arms_study.json",),
                         "uv run vdc-lab study arms --out static/report/arms", robots.push),
    "robots-frf": Table(tuple(f"{REPORT}/arms/frf_{r}/summary.json" for r in ("fr3", "ur5")),
                        "uv run vdc-lab experiment frf --robot NAME --sets section53,light "
                        "--conditions free --sources observer,truth --out "
                        "static/report/arms/frf_NAME (NAME = fr3, ur5)", robots.frf),
    **{f"robot-{r}-push": Table((f"{REPORT}/arms/arms_study.json",),
                                "uv run vdc-lab study arms --out static/report/arms",
                                lambda study, r=r: robots.push(study, r)) for r in ROBOTS},
    "robot-fr3-saturation-cause": Table(
        (f"{REPORT}/robots/fr3/saturation_cause/saturation_cause.json",),
        "uv run vdc-lab study saturation_cause --out static/report/robots/fr3/saturation_cause",
        robots.saturation_cause),
    "robot-identified-saturation": Table(
        (f"{REPORT}/robots/identified_saturation/identified_saturation.json",),
        "uv run vdc-lab study identified_saturation --out static/report/robots/identified_saturation",
        causes.identified_saturation),
    "identified-prior": Table(
        (f"{REPORT}/identified_prior/identified_prior.json",),
        "uv run vdc-lab study identified_prior --out static/report/identified_prior",
        estimates.identified_prior),
    "identified-prior-weight": Table(
        ("assets/observer_model.json", "assets/observer_models/fr3.json",
         "assets/observer_models/ur5.json", "assets/observer_model_ideal.json"),
        "uv run vdc-lab identify --seed 0 (--robot fr3, --robot ur5; the ideal plant's: "
        "run_identification(plant_parameters=load_ideal_plant_parameters()))",
        estimates.identified_prior_weight),
    "robot-ur5-contact-growth": Table(
        (f"{REPORT}/robots/ur5/contact_growth/contact_growth.json",),
        "uv run vdc-lab study contact_growth --out static/report/robots/ur5/contact_growth",
        causes.contact_growth),
    **{f"robot-{r}-frf-stiff": Table(
        (f"{REPORT}/robots/{r}/frf_stiff/summary.json",),
        "uv run vdc-lab experiment frf --sets stiff_la20 --conditions free --sources truth "
        f"--robot {r} --out static/report/robots/{r}/frf_stiff", robots.arm_frf)
       for r in robots.ARMS},
    "robot-fr3-frf-preset": Table(
        (f"{REPORT}/robots/fr3/frf_preset/summary.json",),
        "uv run vdc-lab experiment frf --sets section53_lb01 --conditions free --sources truth "
        "--robot fr3 --out static/report/robots/fr3/frf_preset", robots.arm_frf),
    **{f"robot-{r}-identified": Table((f"assets/observer_models/{r}.json",),
                                      f"uv run vdc-lab identify --robot {r}", robots.identified)
       for r in robots.ARMS},
    **{f"robot-{r}-{part}": Table(
        (f"{REPORT}/robots/{r}/{folder}/summary.json",),
        f"uv run vdc-lab experiment {args} --robot {r} --out static/report/robots/{r}/{folder}",
        render) for r in robots.ARMS for part, folder, args, render in robots.PER_ARM_PARTS},
    **{name + arm: Table((f"static/report/{folder}/comparison.json",),
                         f"uv run vdc-lab compare{flag} --out static/report/{folder} --grid {grid}",
                         render)
       for name, render in (("comparison", compare.comparison), ("comparison-frf", compare.comparison_frf),
                            ("comparison-claim", compare.comparison_claim),
                            ("comparison-laws", compare.comparison_laws))
       for arm, flag, folder, grid in (("", "", "compare_docs", "docs"),
                                       ("-ur5", " --robot ur5", "compare_ur5", "quick"))},
}

#: The coarser envelope grid of the FR3 and the UR5 (docs/envelope.md, "Every arm's map").
ARM_ENVELOPE_GRID = (" --D-d 50,100,200,400,800 --Lambda-b 0,0.1,0.2,0.4 --Lambda-a 0,2,6,20 "
                     "--stiffness 0,5000 --seeds 0")

#: The ``:variant:`` option: folder suffix and command-line flags per measured variant.
VARIANTS = {
    "fr3": {"r": "_fr3", "rendering": "paper", "flags": " --robot fr3" + ARM_ENVELOPE_GRID},
    "ur5": {"r": "_ur5", "rendering": "paper", "flags": " --robot ur5" + ARM_ENVELOPE_GRID},
    "paper": {"r": "", "rendering": "paper", "flags": ""},
    "compensated": {"r": "_compensated", "rendering": "compensated",
                    "flags": " --rendering compensated"},
    "compensated-sensor": {"r": "_compensated_sensor", "rendering": "compensated",
                           "flags": " --rendering compensated --force-source sensor"},
}


def render_table(name: str, variant: str = "paper") -> tuple[list[str], list[str], str]:
    """The Markdown lines of table ``name``, the files read and the command that wrote them.

    The lines end with a note when an observer-fed summary ran another observer
    recipe than the default (``vdc_recipe_note``).

    Raises:
        KeyError: ``name`` or ``variant`` is not known (the message lists the known ones).
        FileNotFoundError: a summary is missing (the message names the command that makes it).
    """
    if name not in TABLES:
        raise KeyError(f"unknown vdc-table {name!r}; known: {', '.join(TABLES)}")
    if variant not in VARIANTS:
        raise KeyError(f"unknown variant {variant!r}; known: {', '.join(VARIANTS)}")
    table, subst = TABLES[name], VARIANTS[variant]
    files = [f.format(**subst) for f in table.files]
    command = table.command.format(**subst)
    loaded = []
    for f in files:
        path = ROOT / f
        if not path.is_file():
            raise FileNotFoundError(f"{f} is missing: run `{command}`")
        loaded.append(json.loads(path.read_text()))
    return (table.render(*loaded) + recipes.recipe_note(name, loaded, command, variant), files,
            command)


class VdcTable(SphinxDirective):
    """``{vdc-table} NAME`` with an optional ``:variant:`` (paper, compensated, compensated-sensor)."""

    required_arguments = 1
    option_spec = {"variant": directives.unchanged}

    def run(self) -> list[nodes.Node]:
        name = self.arguments[0]
        try:
            lines, files, command = render_table(name, self.options.get("variant", "paper"))
        except (KeyError, FileNotFoundError) as exc:
            raise self.error(str(exc)) from exc
        except (TypeError, ValueError, IndexError) as exc:  # a summary of another format
            raise self.error(f"vdc-table {name}: cannot read {exc!r}") from exc
        for f in files:
            self.env.note_dependency(str(ROOT / f))
        source = ", ".join(f"`{f}`" for f in files)
        lines = lines + ["", f"*Generated when the docs are built, from {source}, written by "
                         f"`{command}`.*"]
        container = nodes.container(classes=["vdc-table"])
        self.state.nested_parse(StringList(lines, source=f"vdc-table {name}"), self.content_offset,
                                container)
        return [container]


def setup(app) -> dict:
    app.add_directive("vdc-table", VdcTable)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
