"""The torque tare's steps in ``tests/test_tare.py``, per tick: what a window in a settling loop takes in.

The test wipes the torque sensors' offset on a running loop (so that there is
something to zero), waits 0.2 s and zeroes them over 0.2 s. Observer-fed, the
wiped offset is a torque the observer reads as a push; the loop answers it.
Reported per recipe and force source, over four 0.2 s spans (before the wipe,
wipe to tare, the tare's window, the 0.2 s after): how far joint 1 (a
vertical axis: no gravity on it) moves, its measured and true torque, the
tool's speed; then the residual the test asserts on (the mean reading after
the tare minus the offset and the model's gravity) and the window's trend
(``app.tare.REST_TORQUE_TREND``), computed here from the readings so that it
is reported also where the tare now refuses. Before all that, the largest
trend at rest: ``REST_S`` of the loop at rest cut into windows of the
default 0.1 s and of the test's 0.2 s, every joint::

    uv run python -m benchmarks.tare_settling --json /tmp/tare_settling.json

A measurement, not a test; docs/dashboard.md ("Tare") states its figures.
"""

from __future__ import annotations

import argparse

import numpy as np

from benchmarks.output import report

#: (observer recipe, force source) pairs measured.
CASES = (("identified", "observer"), ("nominal_inertia", "observer"), ("identified", "truth"))
#: Ticks of each span [1 ms]: wipe to tare, the tare's window, after it.
WAIT, WINDOW, AFTER = 200, 200, 200
#: Time at rest [s] cut into windows for the trend at rest, and those windows [ticks].
REST_S, REST_WINDOWS = 8.0, (100, 200)


def trend_sigmas(tau: np.ndarray, noise: float, resolution: np.ndarray) -> np.ndarray:
    """|mean of the second half - mean of the first| per joint of a window
    ``tau`` (ticks, n), in standard deviations of that difference under white
    noise ``noise`` [N m] and quantisation ``resolution`` [N m] (n,)."""
    h = len(tau) // 2
    change = np.abs(tau[h:].mean(axis=0) - tau[:h].mean(axis=0))
    sigma = np.sqrt(noise ** 2 + resolution ** 2 / 12.0) * np.sqrt(1 / h + 1 / (len(tau) - h))
    return change / sigma


def measure(recipe: str, source: str) -> dict:
    from app.simulation import Simulation, SimulationConfig

    sim = Simulation(SimulationConfig(observer_recipe=recipe, force_source=source))
    sim.run(0.5)
    n = sim.arm.nv
    sensors = sim.plant.params.torque_sensors
    resolution = np.asarray(sensors.resolution, dtype=float)[:n]
    rows = []

    def span(ticks):
        out = []
        for _ in range(ticks):
            m = sim.step()
            out.append((m.q[0], m.tau_t[0], m.tau_t_true[0],
                        np.linalg.norm(m.tool_velocity[:3]), *m.tau_t[:n], *m.q[:n]))
        return np.array(out)

    rest = np.array([sim.step().tau_t[:n] for _ in range(int(REST_S * 1000))])
    rest_trend = {w: max(float(trend_sigmas(rest[k:k + w], sensors.noise, resolution).max())
                         for k in range(0, len(rest) - w + 1, w)) for w in REST_WINDOWS}
    spans = {"before the wipe": span(WAIT)}
    sim.torque_offset = np.zeros(n)
    spans["wipe to tare"] = span(WAIT)
    spans["tare window"] = window = span(WINDOW)
    tau_window, q_window = window[:, 4:4 + n], window[:, 4 + n:]
    offset = tau_window.mean(axis=0) - sim.observer_gravity(q_window.mean(axis=0))
    sim.torque_offset = offset  # what the tare takes (``app.tare.apply_tare``)
    spans["after"] = after = span(AFTER)
    residual = after[:, 4:4 + n].mean(axis=0) - offset - sim.observer_gravity(sim.meas.q)
    for name, x in spans.items():
        rows.append({"span": name, "q1_moves_mrad": 1e3 * float(x[-1, 0] - x[0, 0]),
                     "tau1_mean": float(x[:, 1].mean()), "tau1_true_mean": float(x[:, 2].mean()),
                     "tool_speed_mean_mm_s": 1e3 * float(x[:, 3].mean()),
                     "tool_speed_max_mm_s": 1e3 * float(x[:, 3].max())})
    return {"recipe": recipe, "force_source": source, "spans": rows,
            "residual": residual.tolist(), "residual_max": float(np.abs(residual).max()),
            "window_trend_sigmas": trend_sigmas(tau_window, sensors.noise, resolution).tolist(),
            "rest_trend_max_sigmas": {str(w): v for w, v in rest_trend.items()}}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.tare_settling",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--json", help="also write the figures here")
    args = parser.parse_args(argv)
    results = [measure(recipe, source) for recipe, source in CASES]
    lines = []
    for r in results:
        lines.append(f"{r['recipe']}, {r['force_source']}-fed: residual max {r['residual_max']:.3f} N m "
                     f"(joint 1 {r['residual'][0]:+.3f}); window trend max "
                     f"{max(r['window_trend_sigmas']):.1f} sigma; at rest ({REST_S:g} s, every "
                     f"joint) at most " + ", ".join(f"{v:.1f} sigma over {int(w) / 1000:g} s windows"
                                                    for w, v in r["rest_trend_max_sigmas"].items()))
        for s in r["spans"]:
            lines.append(f"  {s['span']:16s} joint 1 moves {s['q1_moves_mrad']:+.3f} mrad, "
                         f"tau_t {s['tau1_mean']:+.3f} (true {s['tau1_true_mean']:+.3f}) N m, "
                         f"tool {s['tool_speed_mean_mm_s']:.2f} mm/s mean, "
                         f"{s['tool_speed_max_mm_s']:.2f} max")
    return report("\n".join(lines), {"cases": results}, args.json)


if __name__ == "__main__":
    raise SystemExit(main())
