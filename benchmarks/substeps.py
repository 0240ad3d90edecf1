"""Physics sub-steps and integrator of the default plant: what each setting costs, how far it
moves the readings, its stability margin, and whether the plant's tests pass with it.

A benchmark, not a test; the plant's default (10 Euler steps of 0.1 ms per tick) is not
changed. Every setting (``SUBSTEPS`` x ``INTEGRATORS``) is put into the bench's closed loop
(``app.bench.human_push``, the default :class:`~app.simulation.Simulation`) by
``benchmarks.plant_setting``, and measured for:

* **readings**: ``--ticks`` ticks from reset, every reading of ``benchmarks.tick_readings``
  recorded and compared field by field with the same integrator at ``REFERENCE_SUBSTEPS``
  sub-steps (the fine reference) and with the shipped setting's run: the largest difference
  [rad, N m, N, m] and its ratio to the plant tests' tolerance (1e-12 relative plus 1e-11
  of the field's scale);
* **stability margin**: ``omega_max * h`` (``app.plant.build.stiffest_mode`` at home;
  the explicit springs diverge at 2 for Euler and implicitfast, at 2.83 for RK4);
* **cost**: instructions per tick (whole tick and ``mj_step``) over ``--count-ticks``
  ticks by callgrind (``benchmarks.tick_instructions``' counted ticks, every setting in one
  valgrind run; counts do not depend on the machine's load), and ``app.bench.bench_tick``'s medians in ``--rounds``
  interleaved rounds (so that the load hits every setting alike);
* **tests**: the plant's sensor and friction tests (``TESTS``, in a child pytest with the
  ``benchmarks.plant_setting`` plugin) passed and failed.

::

    uv run python -m benchmarks.substeps [--ticks 3000] [--rounds 2] [--count-ticks 100] [--json PATH]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ElementTree

import numpy as np

from benchmarks import callgrind, plant_setting, tick_instructions, tick_readings

SUBSTEPS = (10, 8, 5, 4)
INTEGRATORS = ("Euler", "implicitfast", "RK4")
#: Sub-steps of the fine reference (same integrator).
REFERENCE_SUBSTEPS = 50
SHIPPED = (10, "Euler")
#: ``omega h`` at which explicit springs diverge (semi-implicit Euler 2, RK4 2 sqrt 2).
STABILITY_LIMIT = {"Euler": 2.0, "implicitfast": 2.0, "RK4": 2.0 * np.sqrt(2.0)}
#: The plant's sensor and friction tests, and the one left out (60 s of simulation).
TESTS = ("tests/plant/test_sensor_models.py", "tests/plant/test_sensors.py",
         "tests/plant/test_plant.py")
TESTS_LEFT_OUT = "60_s"


def label(setting: tuple[int, str]) -> str:
    return f"{setting[0]} x {setting[1]}"


def settings() -> list[tuple[int, str]]:
    return [(n, integrator) for integrator in INTEGRATORS for n in SUBSTEPS]


def readings(setting: tuple[int, str], ticks: int) -> tuple[dict[str, np.ndarray], float]:
    """The run's readings (``tick_readings.record`` plus the force parts ``ft_force``,
    ``f_est_force`` [N]) and ``omega_max * h``."""
    sim = plant_setting.simulation(*setting)
    run = tick_readings.record(ticks, sim)
    run["ft_force"], run["f_est_force"] = run["ft_wrench"][:, :3], run["f_est"][:, :3]
    return run, sim.plant.omega_max * sim.plant.model.opt.timestep


def differences(run: dict, reference: dict) -> dict:
    """Field -> largest |difference| and its ratio to the plant tests' tolerance, and the worst ratio."""
    compared = tick_readings.compare(run, reference)
    fields = {name: {"max_abs": d, "ratio": r} for name, (d, r) in compared.items()}
    return {"fields": fields, "worst_ratio": max(r for _, r in compared.values())}


def instructions(ticks: int) -> list[dict]:
    """Per setting of ``settings()``: instructions per tick (whole tick, plant step,
    ``mj_step``) by callgrind, all counted in one child (``_counted_settings``)."""
    out = []
    for annotated in callgrind.annotate_each("benchmarks.substeps", ["--ticks", str(ticks)],
                                             len(settings())):
        counted = tick_instructions.per_tick(annotated, ticks, total="functools_reduce")
        out.append({key: counted[key] for key in ("whole_tick", "plant_step", "mj_step")})
    return out


def _counted_settings(ticks: int, go: str) -> None:
    """The child of ``instructions``: each setting's ticks counted in turn, on one
    simulation switched from setting to setting (``plant_setting.switch``; building one
    under valgrind takes minutes)."""
    from app.simulation import Simulation, SimulationConfig

    sim = Simulation(SimulationConfig())
    for k, setting in enumerate(settings()):
        plant_setting.switch(sim, *setting)
        tick_instructions._counted_ticks(ticks, f"{go}.{k}", sim)
        for obj, name in ((sim.plant, "step"), (sim.observer, "update"),
                          (sim.observer, "wrench"), (sim.controller, "update")):
            del obj.__dict__[name]  # the stage wrappers _counted_ticks put on
        callgrind.wait_for_go(f"{go}.{k}.dumped", say="done")


def wall(setting: tuple[int, str], ticks: int) -> dict:
    from app.bench import bench_tick

    tick = bench_tick(ticks, plant_setting.simulation(*setting))
    return {"whole_tick_us": tick["whole_tick"]["median_us"],
            "plant_step_us": tick["plant_step"]["median_us"]}


def plant_tests(setting: tuple[int, str]) -> dict:
    """``TESTS`` run with the setting: counts and the failed tests' names."""
    with tempfile.TemporaryDirectory() as tmp:
        report = os.path.join(tmp, "junit.xml")
        env = dict(os.environ, **{plant_setting.ENV: f"{setting[0]},{setting[1]}"})
        subprocess.run([sys.executable, "-m", "pytest", "-n", "0", "-q", "-p", "no:cacheprovider",
                        "-p", "benchmarks.plant_setting", "-k", f"not {TESTS_LEFT_OUT}",
                        f"--junitxml={report}", *TESTS], env=env, capture_output=True, check=False)
        cases = ElementTree.parse(report).getroot().iter("testcase")
        failed = [case.get("name") for case in cases
                  if case.find("failure") is not None or case.find("error") is not None]
        total = sum(1 for _ in ElementTree.parse(report).getroot().iter("testcase"))
    return {"run": total, "passed": total - len(failed), "failed": failed}


def measure(ticks: int, rounds: int, count_ticks: int, run_tests: bool = True) -> dict:
    candidates = settings()
    shipped, _ = readings(SHIPPED, ticks)  # (compiles the kernels, for the counting child)
    # The counting child and the tests (two at a time) run beside the readings.
    counting = concurrent.futures.ThreadPoolExecutor(1).submit(instructions, count_ticks)
    testing = concurrent.futures.ThreadPoolExecutor(2)
    tests = {s: testing.submit(plant_tests, s) for s in candidates} if run_tests else {}
    references, result = {}, {}
    for integrator in INTEGRATORS:
        references[integrator], _ = readings((REFERENCE_SUBSTEPS, integrator), ticks)
    for setting in candidates:
        run, omega_h = readings(setting, ticks)
        result[label(setting)] = {
            "substeps": setting[0], "integrator": setting[1], "omega_h": omega_h,
            "stability_limit": STABILITY_LIMIT[setting[1]],
            "vs_reference": differences(run, references[setting[1]]),
            "vs_shipped": differences(run, shipped),
            "rounds": []}
    for setting, future in tests.items():
        result[label(setting)]["tests"] = future.result()
    for setting, count in zip(candidates, counting.result()):
        result[label(setting)]["instructions_per_tick"] = count
    for _ in range(rounds):
        for setting in candidates:
            result[label(setting)]["rounds"].append(wall(setting, ticks))
    base = result[label(SHIPPED)]
    for entry in result.values():
        for key in ("whole_tick_us", "plant_step_us"):
            entry[key] = float(np.median([r[key] for r in entry["rounds"]]))
    for entry in result.values():
        entry["wall_ratio_to_shipped"] = float(np.median(
            [r["whole_tick_us"] / s["whole_tick_us"] for r, s in zip(entry["rounds"], base["rounds"])]))
    between = {f"{REFERENCE_SUBSTEPS} x {a} vs {REFERENCE_SUBSTEPS} x {b}":
               differences(references[a], references[b])
               for a, b in (("Euler", "RK4"), ("implicitfast", "Euler"))}
    return {"ticks": ticks, "rounds": rounds, "count_ticks": count_ticks,
            "reference_substeps": REFERENCE_SUBSTEPS, "shipped": label(SHIPPED),
            "tests": list(TESTS), "tests_left_out": TESTS_LEFT_OUT,
            "load_average": list(os.getloadavg()), "settings": result, "references": between}


def format_report(result: dict) -> str:
    lines = [f"{'setting':<18}{'omega h':>8}{'k instr':>9}{'mj_step':>9}{'whole us':>10}"
             f"{'ratio':>7}  vs reference q [rad] / tau_t [N m] / F/T [N]; vs shipped; tests"]
    for name, e in result["settings"].items():
        ref, shp = e["vs_reference"]["fields"], e["vs_shipped"]["fields"]
        count = e["instructions_per_tick"]
        tests = e.get("tests")
        lines.append(
            f"{name:<18}{e['omega_h']:>8.2f}{count['whole_tick'] / 1e3:>9.0f}"
            f"{count['mj_step'] / 1e3:>9.0f}{e['whole_tick_us']:>10.1f}"
            f"{e['wall_ratio_to_shipped']:>7.2f}  "
            f"{ref['q']['max_abs']:.1e} / {ref['tau_t']['max_abs']:.1e} / "
            f"{ref['ft_force']['max_abs']:.1e}; {shp['q']['max_abs']:.1e} / "
            f"{shp['tau_t']['max_abs']:.1e} / {shp['ft_force']['max_abs']:.1e}; "
            + ("-" if tests is None else f"{tests['passed']}/{tests['run']} {tests['failed']}"))
    for name, d in result["references"].items():
        f = d["fields"]
        lines.append(f"{name}: q {f['q']['max_abs']:.1e} rad, tau_t {f['tau_t']['max_abs']:.1e} "
                     f"N m, F/T {f['ft_force']['max_abs']:.1e} N")
    lines.append(f"{result['ticks']} ticks per run, {result['rounds']} interleaved rounds, "
                 f"{result['count_ticks']} counted ticks; load average "
                 f"{result['load_average'][0]:.2f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000, help="ticks per run (default 3000)")
    parser.add_argument("--rounds", type=int, default=2, help="interleaved wall rounds (default 2)")
    parser.add_argument("--count-ticks", type=int, default=100,
                        help="ticks counted by callgrind per setting (default 100)")
    parser.add_argument("--no-tests", action="store_true", help="skip the plant's tests")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--go", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _counted_settings(args.ticks, args.go)
        return 0
    if args.ticks < 1 or args.rounds < 1 or args.count_ticks < 1:
        parser.error("--ticks, --rounds and --count-ticks must be >= 1")
    if callgrind.missing_tools():
        print(callgrind.missing_tools(), file=sys.stderr)
        return 2
    result = measure(args.ticks, args.rounds, args.count_ticks, not args.no_tests)
    print(format_report(result))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
