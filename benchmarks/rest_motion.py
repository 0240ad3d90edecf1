"""The arm at rest, per rendering and force source: how fast it moves, at what frequency, and why.

Nobody pushes (the free-drag scenario, Table 1's admittance, the default
plant); the loop runs ``REST_S`` after ``SETTLE_S``. Reported per case: the
tool speed (mean, 99th percentile and largest, and per ``CHUNK_S`` chunk, so
that a motion that starts late shows when), the peak of the tool velocity's
spectrum, the share of the tare's 0.1 s windows in which the arm stays under
``app.tare``'s rest speeds (``REST_TOOL_SPEED``, ``REST_JOINT_SPEED``), and
the observer's estimated wrench (the true one is zero). Then one replay:
the compensated rendering fed, instead of the observer, the observer's own
estimate recorded truth-fed at rest over the first ``REPLAY_S`` (the
estimation error at rest, without the observer in the loop). The level the
dashboard's dead band decides on (``controller.wrench_dead_band``: the norm
of the force and of the moment low-passed at its cut-off) is reported as its
largest value over the first ``REPLAY_S`` of each case; the last case is the
dashboard's own loop (``app.dashboard.server.dashboard_loop_config``, with
the band). Also per chunk: how far the adapted link Coulomb friction
(``theta_a_hat``) has moved since the record began, and one more case, the
compensated rendering truth-fed with the virtual model tracked at
``k_t = 20 1/s`` instead of 45. Then, to tell the adaptation's part in the
motion that starts late truth-fed: the same case with the link Coulomb
friction adapted only above ``COULOMB_SPEED``
(``AdaptationRates.coulomb_adaptation_speed``), with every adaptation frozen
(the rates zeroed in place after the build), and frozen on two plants:
ideal sensors, and no link or motor Coulomb friction::

    uv run python -m benchmarks.rest_motion --json /tmp/rest_motion.json

A measurement, not a test; docs/dashboard.md ("Tare") states its figures.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from benchmarks.output import report

#: (rendering, force source) pairs measured; the first is the dashboard's.
CASES = (("compensated", "observer"), ("compensated", "truth"), ("compensated", "sensor"),
         ("paper", "observer"), ("paper", "truth"))
#: Settling after reset, time recorded at rest, its chunks, and the replayed span [s].
SETTLE_S, REST_S, CHUNK_S, REPLAY_S = 0.5, 20.0, 2.0, 8.0
#: Ticks of one tare window (``app.tare.DEFAULT_TARE_S``).
WINDOW = 100
#: The Coulomb adaptation speed tried [rad/s]: 4-9 times the standard
#: deviation of ``dq_r`` at rest truth-fed before the motion (docs/dashboard.md, "Tare").
COULOMB_SPEED = 2e-3


def _frozen(sim) -> None:
    """Every adaptation of ``sim``'s VDC off: the rate arrays zeroed in place
    (``FlexibleJointController``: its rate attributes are views of the kernel's table)."""
    c = sim.controller
    for rates in (c.joints.rho_a, c.joints.rho_b, c.joints.rho_kf, c.rho_theta):
        rates[...] = 0.0


def _gated(sim) -> None:
    sim.controller.joints.coulomb_adaptation_speed = COULOMB_SPEED


def _replaying_simulation(config, wrenches: np.ndarray):
    """A ``Simulation`` whose admittance reads ``wrenches`` (ticks, 6) one per tick."""
    from app.simulation import Simulation

    class Replay(Simulation):
        def control(self, meas):
            self.observer.update(meas.q, meas.dq, meas.tau_t - self.torque_offset)
            self.f_est = self.observer.wrench(meas.q)
            self.f_e = wrenches[min(self._k, len(wrenches) - 1)].copy()
            self._k += 1
            x_d, v_d, a_d = self.desired(meas.t)
            self.x_d, self.v_d, self.a_d = x_d, v_d, a_d
            self.tau = self.controller.update(meas.q, meas.dq, meas.phi, meas.dphi, self.f_e,
                                              x_d, v_d, a_d, tau_t=meas.tau_t)
            return self.tau

    Replay._k = 0
    return Replay(config)


def record(sim, seconds: float) -> dict[str, np.ndarray]:
    n = int(round(seconds * 1000))
    out = {"v": np.empty((n, 3)), "joint": np.empty(n), "f_est": np.empty((n, 6)),
           "f_true": np.empty(n), "coulomb": []}
    coulomb0 = sim.controller.theta_a_hat[:, 1].copy()
    chunk = int(CHUNK_S * 1000)
    for k in range(n):
        if k % chunk == chunk - 1:  # how far the adapted link Coulomb friction has moved [N m]
            out["coulomb"].append(float(np.abs(sim.controller.theta_a_hat[:, 1] - coulomb0).max()))
        m = sim.step()
        out["v"][k] = m.tool_velocity[:3]
        out["joint"][k] = max(np.abs(m.dq).max(), np.abs(m.dphi).max())
        out["f_est"][k] = sim.f_est
        out["f_true"][k] = np.abs(m.f_ext_true).max()
    return out


def summarise(rec: dict[str, np.ndarray]) -> dict:
    from scipy.signal import welch

    from app.tare import REST_JOINT_SPEED, REST_TOOL_SPEED

    speed = np.linalg.norm(rec["v"], axis=1)
    chunk = int(CHUNK_S * 1000)
    freq, psd = welch(rec["v"], fs=1000.0, nperseg=4096, axis=0)
    psd = psd.sum(axis=1)
    band = freq > 0.2
    still = (speed <= REST_TOOL_SPEED) & (rec["joint"] <= REST_JOINT_SPEED)
    windows = still[: len(still) // WINDOW * WINDOW].reshape(-1, WINDOW).all(axis=1)
    f = rec["f_est"]
    force = np.linalg.norm(f[:, :3], axis=1)
    return {
        "speed_mm_s": {"mean": 1e3 * speed.mean(), "p99": 1e3 * np.percentile(speed, 99),
                       "max": 1e3 * speed.max()},
        "chunk_mean_mm_s": [1e3 * speed[i:i + chunk].mean() for i in range(0, len(speed), chunk)],
        "velocity_peak_hz": float(freq[band][np.argmax(psd[band])]),
        "rest_windows_percent": 100.0 * windows.mean(),
        "f_est_mean_n": f[:, :3].mean(axis=0).tolist(), "f_est_std_n": f[:, :3].std(axis=0).tolist(),
        "f_est_norm_p99_n": float(np.percentile(force, 99)),
        "f_true_max": float(rec["f_true"].max()),
        "coulomb_change_nm": rec["coulomb"],
    }


def levels(f_est: np.ndarray) -> tuple[float, float]:
    """Largest norm of the force [N] and moment [N m] of ``f_est`` (ticks, 6)
    low-passed as the dashboard's dead band does, over the first ``REPLAY_S``."""
    from scipy.signal import lfilter

    from app.rendering import COMPENSATED_OBSERVER_DEAD_BAND

    alpha = np.exp(-2 * np.pi * COMPENSATED_OBSERVER_DEAD_BAND.cutoff_hz * 1e-3)
    level = lfilter([1 - alpha], [1, -alpha], f_est[: int(REPLAY_S * 1000)], axis=0)
    return (float(np.linalg.norm(level[:, :3], axis=1).max()),
            float(np.linalg.norm(level[:, 3:], axis=1).max()))


def line(name: str, s: dict) -> str:
    sp = s["speed_mm_s"]
    chunks = " ".join(f"{c:.2f}" for c in s["chunk_mean_mm_s"])
    return (f"{name:<22} speed mean {sp['mean']:.2f} p99 {sp['p99']:.2f} max {sp['max']:.2f} mm/s, "
            f"peak {s['velocity_peak_hz']:.1f} Hz, tare windows at rest {s['rest_windows_percent']:.0f} %; "
            f"f_est mean {np.round(s['f_est_mean_n'], 2)} std {np.round(s['f_est_std_n'], 2)} N, "
            f"|f| p99 {s['f_est_norm_p99_n']:.2f} N (true max {s['f_true_max']:.1g}), "
            f"band level max {s['level_force_n']:.2f} N, {s['level_moment_nm']:.2f} N m\n"
            f"{'':<22} mean speed per {CHUNK_S:g} s [mm/s]: {chunks}\n"
            f"{'':<22} adapted link Coulomb friction moved by [N m]: "
            + " ".join(f"{c:.3f}" for c in s["coulomb_change_nm"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the figures here")
    args = parser.parse_args(argv)

    from app.plant import load_default_plant_parameters
    from app.simulation import Simulation, SimulationConfig

    from app.dashboard.server import dashboard_loop_config
    from app.rendering import RENDERINGS

    result, lines, noise = {}, [], None
    configs = [(f"{r}/{s}", SimulationConfig(rendering=r, force_source=s), None)
               for r, s in CASES]
    configs.append(("compensated k_t=20/truth", SimulationConfig(
        rendering=dataclasses.replace(RENDERINGS["compensated"], virtual_tracking_gain=20.0),
        force_source="truth"), None))
    configs.append(("dashboard (band)", dashboard_loop_config(realtime=False).simulation, None))
    truth = SimulationConfig(rendering="compensated", force_source="truth")
    plant = load_default_plant_parameters()
    ideal = dataclasses.replace(plant, simulation=dataclasses.replace(plant.simulation,
                                                                      ideal_sensors=True))
    n = len(plant.friction.link_coulomb)
    stiction_free = dataclasses.replace(plant, friction=dataclasses.replace(
        plant.friction, link_coulomb=np.zeros(n), motor_coulomb=np.zeros(n)))
    configs += [(f"compensated/truth v_c={COULOMB_SPEED:g}", truth, _gated),
                ("compensated/truth frozen", truth, _frozen),
                ("  ideal sensors", dataclasses.replace(truth, plant=ideal), _frozen),
                ("  no plant Coulomb", dataclasses.replace(truth, plant=stiction_free), _frozen)]
    for name, config, setup in configs:
        sim = Simulation(config)
        if setup is not None:
            setup(sim)
        sim.run(SETTLE_S)
        rec = record(sim, REST_S)
        result[name] = summarise(rec)
        result[name]["level_force_n"], result[name]["level_moment_nm"] = levels(rec["f_est"])
        lines.append(line(name, result[name]))
        if name == "compensated/truth":
            noise = rec["f_est"][: int(REPLAY_S * 1000)]
    sim = _replaying_simulation(SimulationConfig(rendering="compensated", force_source="truth"), noise)
    sim.run(SETTLE_S)
    sim._k = 0
    name = "compensated/replayed"
    rec = record(sim, REPLAY_S)
    result[name] = summarise(rec)
    result[name]["level_force_n"], result[name]["level_moment_nm"] = levels(rec["f_est"])
    lines.append(line(name, result[name]))
    text = ("At rest, nobody pushing (replayed: the compensated loop fed the observer's estimate "
            "recorded truth-fed at rest)\n" + "\n".join(lines))
    return report(text, result, args.json)


if __name__ == "__main__":
    raise SystemExit(main())
