"""Tables of the tick's cost (instruction counts, solver settings), rendered from their
JSON files for ``vdc_tables``."""

from __future__ import annotations

_STAGES = (("plant_step", "plant step"), ("mj_step", "of it `mj_step` (10 physics steps)"),
           ("observer", "observer"), ("vdc_admittance", "VDC + admittance"),
           ("rest", "rest of `Simulation.step`"), ("whole_tick", "whole tick"))


def tick_instructions(before: dict, after: dict) -> list[str]:
    """`benchmarks.tick_instructions`: thousands of instructions per tick, before and after."""
    lines = ["| stage [k instructions per tick] | before | now | change |",
             "|---|---|---|---|"]
    for key, label in _STAGES:
        b, a = before["instructions_per_tick"][key], after["instructions_per_tick"][key]
        lines.append(f"| {label} | {b / 1e3:.0f} | {a / 1e3:.0f} | {100 * (a - b) / b:+.1f} % |")
    lines.append(f"| ticks counted | {before['ticks']} | {after['ticks']} | |")
    return lines


def tick_bench_before_after(*runs: dict) -> list[str]:
    """`vdc-lab bench` on the parent commit and on this code, alternated (before, now, ...)."""
    from vdc_sweep_tables import tick_bench

    lines = tick_bench(*runs)
    names = [f"{'before' if i % 2 == 0 else 'now'}, round {i // 2 + 1}" for i in range(len(runs))]
    lines[0] = "| median / p99 [µs] | " + " | ".join(names) + " |"
    return lines


def solver_options(result: dict) -> list[str]:
    """`benchmarks.solver_options`: each setting's cost and how far it moves the readings."""
    lines = ["| `model.opt` change | whole tick median [µs] | plant step median [µs] | "
             "solver iterations per step | readings equal to rounding | largest change of "
             "q [rad] / tau_t [N m] / F/T [N] |", "|---|---|---|---|---|---|"]
    for name, e in result["candidates"].items():
        d = e["max_abs"]
        lines.append(f"| {name} | {e['whole_tick_us']:.1f} | {e['plant_step_us']:.1f} | "
                     f"{e['solver_iterations']:.2f} | {'yes' if e['within_rounding'] else '**no**'} | "
                     f"{d['q']:.1e} / {d['tau_t']:.1e} / {d['ft_wrench']:.1e} |")
    lines.append(f"| ticks per run / cost rounds / load average (1 min) at the end | "
                 f"{result['ticks']} / {result['rounds']} / {result['load_average'][0]:.2f} | | | | |")
    return lines


def _largest(diff: dict) -> str:
    f = diff["fields"]
    return (f"{f['q']['max_abs']:.1e} / {f['tau_t']['max_abs']:.1e} / "
            f"{f['ft_force']['max_abs']:.1e} / {f['f_est_force']['max_abs']:.1e}")


def substeps_cost(result: dict) -> list[str]:
    """`benchmarks.substeps`: each physics setting's stability margin, cost and plant tests."""
    shipped = result["settings"][result["shipped"]]
    lines = ["| sub-steps x integrator | h [ms] | omega_max h (diverges at) | `mj_step` "
             "k instructions per tick (/ shipped) | whole tick median [µs] (/ shipped, same "
             "rounds) | plant step median [µs] | plant tests passed |",
             "|---|---|---|---|---|---|---|"]
    for name, e in result["settings"].items():
        tests = e.get("tests")
        failed = "" if not tests or not tests["failed"] else (
            " (failed: " + ", ".join(f"`{t}`" for t in tests["failed"]) + ")")
        lines.append(
            f"| {name} | {1.0 / e['substeps']:.3g} | {e['omega_h']:.2f} ({e['stability_limit']:.2f}) | "
            f"{e['mj_step_instructions'] / 1e3:.0f} "
            f"({e['mj_step_instructions'] / shipped['mj_step_instructions']:.2f}) | "
            f"{e['whole_tick_us']:.0f} ({e['wall_ratio_to_shipped']:.2f}) | {e['plant_step_us']:.0f} | "
            + ("not run" if tests is None else f"{tests['passed']} of {tests['run']}{failed}") + " |")
    lines.append(f"| ticks per run / wall rounds / replayed ticks / load average (1 min) at the end | "
                 f"{result['ticks']} / {result['rounds']} / {result['count_ticks']} / "
                 f"{result['load_average'][0]:.1f} | | | | | |")
    return lines


def substeps_readings(result: dict) -> list[str]:
    """`benchmarks.substeps`: how far each setting moves the readings, against the fine
    reference of its integrator and against the shipped setting."""
    ref = result["reference_substeps"]
    lines = [f"| sub-steps x integrator | largest change against {ref} sub-steps of the same "
             "integrator: q [rad] / tau_t [N m] / F/T force [N] / observer force [N] | "
             f"the same against the shipped {result['shipped']} | worst ratio to the readings' "
             f"tolerance (against {result['shipped']}) |", "|---|---|---|---|"]
    for name, e in result["settings"].items():
        lines.append(f"| {name} | {_largest(e['vs_reference'])} | {_largest(e['vs_shipped'])} | "
                     f"{e['vs_shipped']['worst_ratio']:.1e} |")
    for name, d in result["references"].items():
        lines.append(f"| {name} (the references) | {_largest(d)} | | |")
    return lines


def snapshot_instructions(result: dict) -> list[str]:
    """`benchmarks.snapshot_instructions`: instructions per Measurement, made anew or refilled."""
    ways = result["instructions_per_call"]
    made = ways["made anew"]
    lines = ["| Measurement (one per tick) | instructions each | change |", "|---|---|---|"]
    for way, value in ways.items():
        lines.append(f"| {way} | {value:,.0f} | {100 * (value - made) / made:+.0f} % |")
    lines.append(f"| calls counted | {result['calls']} | |")
    return lines
