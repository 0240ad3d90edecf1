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
* **cost**: ``mj_step``'s instructions per tick by callgrind (counts do not depend on the
  machine's load): ``--count-ticks`` ticks of each run after ``WARM_UP`` are recorded (what
  their ``mj_step`` starts from) and stepped again in one valgrind child that imports
  numpy and MuJoCo only, each checked to land where the loop's step did (the rest of the
  tick does not depend on the setting: ``benchmarks.tick_instructions`` counts it); and
  ``app.bench.bench_tick``'s medians in ``--rounds`` interleaved rounds (so that the load
  hits every setting alike);
* **tests**: the plant's sensor and friction tests (``TESTS``, in a child pytest with the
  ``benchmarks.plant_setting`` plugin) passed and failed.

::

    uv run python -m benchmarks.substeps [--ticks 3000] [--rounds 2] [--count-ticks 100] [--json PATH]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ElementTree

import mujoco
import numpy as np

from benchmarks import callgrind, output, plant_setting, tick_readings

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


#: The state ``mj_step`` starts a tick from (MjData fields) and the friction levels the
#: plant sets on the model before it (``StribeckLoadFriction``).
_STATE = ("qpos", "qvel", "qacc_warmstart", "time")
_INPUTS = ("ctrl", "qfrc_applied")
#: Warm-up ticks before the replayed ones (as ``benchmarks.tick_instructions``).
WARM_UP = 200


def readings(setting: tuple[int, str], ticks: int, replay: int = 0,
             folder: str | None = None) -> tuple[dict[str, np.ndarray], float]:
    """The run's readings (``tick_readings.record`` plus the force parts ``ft_force``,
    ``f_est_force`` [N]) and ``omega_max * h``.

    ``replay`` > 0: also save into ``folder`` the model and, for ``replay`` ticks after
    ``WARM_UP``, what each tick's ``mj_step`` starts from (``_replayed_steps``).
    """
    sim = plant_setting.simulation(*setting)
    if replay:
        mujoco.mj_saveModel(sim.plant.model, os.path.join(folder, f"{label(setting)}.mjb"), None)
        d, m = sim.plant.data, sim.plant.model
        rows = {name: [] for name in (*_STATE, *_INPUTS, "frictionloss", "after")}
        original, tick = sim.plant.step, [0]

        def step(*args):
            # The state before tick k is what its mj_step starts from; its inputs and
            # friction levels are set before its mj_step and not changed by it.
            k = tick[0] = tick[0] + 1
            state = {name: np.copy(getattr(d, name)) for name in _STATE}
            meas = original(*args)
            if WARM_UP < k <= WARM_UP + replay:
                for name in _STATE:
                    rows[name].append(state[name])
                for name in _INPUTS:
                    rows[name].append(np.copy(getattr(d, name)))
                rows["frictionloss"].append(m.dof_frictionloss.copy())
                rows["after"].append(d.qpos.copy())
            return meas

        sim.plant.step = step
    run = tick_readings.record(ticks, sim)
    if replay:
        np.savez(os.path.join(folder, f"{label(setting)}.npz"),
                 substeps=setting[0], **{k: np.array(v) for k, v in rows.items()})
    run["ft_force"], run["f_est_force"] = run["ft_wrench"][:, :3], run["f_est"][:, :3]
    return run, sim.plant.omega_max * sim.plant.model.opt.timestep


def differences(run: dict, reference: dict) -> dict:
    """Field -> largest |difference| and its ratio to the plant tests' tolerance, and the worst ratio."""
    compared = tick_readings.compare(run, reference)
    fields = {name: {"max_abs": d, "ratio": r} for name, (d, r) in compared.items()}
    return {"fields": fields, "worst_ratio": max(r for _, r in compared.values())}


def instructions(folder: str) -> list[float]:
    """Per setting of ``settings()``: ``mj_step``'s instructions per tick by callgrind,
    replaying in one child (numpy and MuJoCo only) what each tick's ``mj_step`` started
    from in the closed loop (``readings(..., replay=...)``)."""
    out = []
    for annotated in callgrind.annotate_each("benchmarks.substeps", ["--folder", folder],
                                             len(settings())):
        with np.load(os.path.join(folder, f"{label(settings()[len(out)])}.npz")) as saved:
            ticks = len(saved["qpos"])
        out.append(callgrind.inclusive(annotated, "mj_step") / ticks)
    return out


def _replay(folder: str, setting: tuple[int, str]):
    """``(step, ticks)``: ``step(_, i)`` runs the recorded tick i's ``mj_step`` again
    (``SystemExit`` if it does not land where the loop's did)."""
    m = mujoco.MjModel.from_binary_path(os.path.join(folder, f"{label(setting)}.mjb"))
    d = mujoco.MjData(m)
    with np.load(os.path.join(folder, f"{label(setting)}.npz")) as saved:
        rows = {name: saved[name] for name in saved.files}
    n = int(rows["substeps"])

    def step(_, i):
        for name in (*_STATE, *_INPUTS):
            if name == "time":
                d.time = float(rows["time"][i])
            else:
                getattr(d, name)[:] = rows[name][i]
        m.dof_frictionloss[:] = rows["frictionloss"][i]
        mujoco.mj_step(m, d, n)
        if not np.array_equal(d.qpos, rows["after"][i]):
            raise SystemExit(f"{label(setting)}: replayed tick {i} differs from the loop's")

    return step, len(rows["qpos"])


def _replayed_steps(folder: str, go: str) -> None:
    """The child of ``instructions``: each setting's recorded ticks stepped again, counted
    in turn (collection is on inside ``functools.reduce``)."""
    import functools

    for k, setting in enumerate(settings()):
        step, ticks = _replay(folder, setting)
        callgrind.wait_for_go(f"{go}.{k}")
        functools.reduce(step, range(ticks), None)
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
    shipped, _ = readings(SHIPPED, ticks)
    # The tests (two at a time) run beside the readings.
    testing = concurrent.futures.ThreadPoolExecutor(2)
    tests = {s: testing.submit(plant_tests, s) for s in candidates} if run_tests else {}
    references, result = {}, {}
    for integrator in INTEGRATORS:
        references[integrator], _ = readings((REFERENCE_SUBSTEPS, integrator), ticks)
    with tempfile.TemporaryDirectory() as folder:
        for setting in candidates:
            run, omega_h = readings(setting, ticks, count_ticks, folder)
            result[label(setting)] = {
                "substeps": setting[0], "integrator": setting[1], "omega_h": omega_h,
                "stability_limit": STABILITY_LIMIT[setting[1]],
                "vs_reference": differences(run, references[setting[1]]),
                "vs_shipped": differences(run, shipped),
                "rounds": []}
        counting = concurrent.futures.ThreadPoolExecutor(1).submit(instructions, folder)
        for _ in range(rounds):
            for setting in candidates:
                result[label(setting)]["rounds"].append(wall(setting, ticks))
        for setting, count in zip(candidates, counting.result()):
            result[label(setting)]["mj_step_instructions"] = count
    for setting, future in tests.items():
        result[label(setting)]["tests"] = future.result()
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
    lines = [f"{'setting':<18}{'omega h':>8}{'mj_step':>9}{'whole us':>10}"
             f"{'ratio':>7}  vs reference q [rad] / tau_t [N m] / F/T [N]; vs shipped; tests"]
    for name, e in result["settings"].items():
        ref, shp = e["vs_reference"]["fields"], e["vs_shipped"]["fields"]
        tests = e.get("tests")
        lines.append(
            f"{name:<18}{e['omega_h']:>8.2f}{e['mj_step_instructions'] / 1e3:>9.0f}"
            f"{e['whole_tick_us']:>10.1f}"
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
                        help="ticks replayed under callgrind per setting (default 100)")
    parser.add_argument("--no-tests", action="store_true", help="skip the plant's tests")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--go", help=argparse.SUPPRESS)
    parser.add_argument("--folder", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _replayed_steps(args.folder, args.go)
        return 0
    if args.ticks < 1 or args.rounds < 1 or args.count_ticks < 1:
        parser.error("--ticks, --rounds and --count-ticks must be >= 1")
    if callgrind.missing_tools():
        print(callgrind.missing_tools(), file=sys.stderr)
        return 2
    result = measure(args.ticks, args.rounds, args.count_ticks, not args.no_tests)
    return output.report(format_report(result), result, args.json)


if __name__ == "__main__":
    sys.exit(main())
