"""Why an arm's motor saturates in the envelope sweep: ``vdc-lab study saturation_cause``.

The sweep's section 5.3 z point (``app.sweep.scenario``: D_d 200 N s/m,
Lambda_b 0.2 s, Lambda_a 6 1/s, free space, seed 0, observer-fed) for its
first ``SECONDS``: settle 0.2 s at home, then the start of the approach. Each
case changes one thing from a base (the arm's description, or the FR3 with
the Gen3's 25 Hz tau_tid differentiator, the setting before the FR3 was
tuned), in the plant and the controller alike where it is the arm's
stiffness. Recorded per case: when and where a motor first reaches 99 % of
its peak torque, each joint's largest |tau| / peak, and at that first tick
the terms of the commanded torque of that joint (eqs. 38, 39 with the motor
position term, ``controller.flexible_joint``): the plant's gravity torque,
the VDC's required joint torque ``z^T B F_r`` (``tau_link``), the rotor
feed-forward ``Y_b theta_b``, the motor velocity and position feedback. The
oscillation's frequency is read from the zero crossings of the first
saturating joint's velocity after the approach starts.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from controller.gains import FilterSettings

from .study_runner import run_named_studies

log = logging.getLogger(__name__)

FILENAME = "saturation_cause.json"
#: Simulated length of each case [s]: the approach starts at 0.2 s.
SECONDS = 0.5
#: The sweep point: D_d [N s/m], Lambda_b [s], Lambda_a [1/s].
POINT = (200.0, 0.2, 6.0)
#: The tau_tid differentiator's default cut-off [Hz] (the one the Gen3 runs).
DEFAULT_CUTOFF_HZ = FilterSettings().tau_derivative_cutoff_hz


def _cutoff(hz):
    return lambda p, g: (p, g.replace(filters=g.filters.replace(tau_derivative_cutoff_hz=hz)))


def _stiffness(values):
    def change(p, g):
        k = np.asarray(values, dtype=float)
        return (p.replace(joints=p.joints.replace(joint_stiffness=k)),
                g.replace(priors=g.priors.replace(kf_nominal=k, kf_initial=k)))
    return change


def _feedback(**scales):
    def change(p, g):
        fb = g.feedback
        return p, g.replace(feedback=fb.replace(**{k: np.asarray(getattr(fb, k)) * s for k, s in scales.items()}))
    return change


def _no_adaptation(p, g):
    import dataclasses

    ad = g.adaptation
    zero = {f.name: (0.0 if np.ndim(getattr(ad, f.name)) == 0 else np.zeros_like(getattr(ad, f.name)))
            for f in dataclasses.fields(ad) if f.name.startswith("rho")}
    return p, g.replace(adaptation=ad.replace(**zero))


def _bandwidth(beta):
    return lambda p, g: (p, g.replace(feedback=g.feedback.replace(velocity_bandwidth=beta)))


#: name -> (robot, changes applied in order, force source).
CASES = {
    "fr3 as described": ("fr3", (), "observer"),
    "fr3, 25 Hz (the Gen3's)": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ),), "observer"),
    "fr3, 25 Hz, truth-fed": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ),), "truth"),
    "fr3, 25 Hz, no adaptation": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _no_adaptation), "observer"),
    "fr3, 25 Hz, velocity_bandwidth 8 1/s": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _bandwidth(8.0)), "observer"),
    "fr3, 25 Hz, k_vphi x 0.5": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _feedback(k_vphi=0.5)), "observer"),
    "fr3, 25 Hz, k_vphi x 2": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _feedback(k_vphi=2.0)), "observer"),
    "fr3, 25 Hz, k_pphi x 0.5": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _feedback(k_pphi=0.5)), "observer"),
    "fr3, 25 Hz, k_vq x 4": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _feedback(k_vq=4.0)), "observer"),
    "fr3, 25 Hz, k_f 16000 on joints 1-4": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _stiffness([16000.0] * 4 + [7000.0] * 3)), "observer"),
    "fr3, 25 Hz, k_f 16000 on joints 5-7": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _stiffness([7000.0] * 4 + [16000.0] * 3)), "observer"),
    "fr3, 25 Hz, k_f 10000": ("fr3", (_cutoff(DEFAULT_CUTOFF_HZ), _stiffness([10000.0] * 7)), "observer"),
    "fr3, 12 Hz": ("fr3", (_cutoff(12.0),), "observer"),
    "fr3, 50 Hz": ("fr3", (_cutoff(50.0),), "observer"),
    "fr3, 100 Hz": ("fr3", (_cutoff(100.0),), "observer"),
    "gen3 as described": ("gen3", (), "observer"),
    "gen3, k_f 7000 on joints 1-4": ("gen3", (_stiffness([7000.0] * 4 + [7100.0] * 3),), "observer"),
    "gen3, 12 Hz": ("gen3", (_cutoff(12.0),), "observer"),
}


def run_case(robot: str, changes, force_source: str) -> dict:
    """The sweep point's first ``SECONDS`` on ``robot`` with ``changes``; see the module docstring."""
    from app.plant.parameters import PlantParameters
    from app.simulation import Simulation, SimulationConfig, section53_admittance
    from app.sweep import scenario as S
    from controller.gains import VdcGains

    D, Lb, La = POINT
    base = section53_admittance()
    M_d, D_d, K_d = (np.array(v, dtype=float) for v in (base.M_d, base.D_d, base.K_d))
    M_d[2], D_d[2], K_d[2] = Lb * D, D, La * D
    plant = PlantParameters.for_robot(robot)
    plant = plant.replace(model_error=plant.model_error.replace(seed=0),
                          simulation=plant.simulation.replace(noise_seed=0))
    gains = VdcGains.for_robot(robot).replace(limits=S.SWEEP_GAINS_LIMITS)
    for change in changes:
        plant, gains = change(plant, gains)
    sim = Simulation(SimulationConfig(plant=plant, admittance=base.replace(M_d=M_d, D_d=D_d, K_d=K_d),
                                      gains=gains, force_source=force_source, rendering_limits=False,
                                      robot=robot), observer_model=None)
    home = sim.x_home.copy()
    sim.set_scenario("trajectory")
    sim.trajectory = S._ScriptedApproach(home, 2, S.GAP + min(S.MAX_DEPTH, S.TARGET_FORCE / K_d[2]), 1.0)
    c, joints = sim.controller, sim.controller.joints
    peak = np.asarray(sim.plant.params.joints.torque_limit, dtype=float)
    fb, n = gains.feedback, int(round(SECONDS / 1e-3))
    ratio_max, dq = np.zeros(len(peak)), np.zeros((n, len(peak)))
    first = None
    for k in range(n):
        meas = sim.step(np.zeros(6))
        dq[k] = meas.dq
        ratio = np.abs(sim.tau) / peak
        ratio_max = np.maximum(ratio_max, ratio)
        if first is None and (ratio >= 0.99).any():
            j = int(np.argmax(ratio))
            tb = joints.theta_b_hat[j]
            dphi_r = joints.dphi_r[j]
            first = {"t_s": round(k * 1e-3, 3), "joint": j + 1, "terms_Nm": {
                "commanded (before the limit)": float(joints.tau[j]),
                "gravity (plant)": float(sim.plant.gravity_torque()[j]),
                "tau_link (VDC required)": float(c.chain.tau_required[j]),
                "rotor feed-forward Y_b theta_b": float(joints.ddphi_r[j] * tb[0] + dphi_r * tb[1]
                                                       + math.tanh(dphi_r / gains.filters.sign_velocity_scale) * tb[2]),
                "motor velocity feedback": float(fb.k_vphi[j] * (dphi_r - meas.dphi[j])),
                "motor position feedback": float(fb.k_pphi[j] * (joints.phi_r[j] - meas.phi[j]))}}
    out = {"first_saturation": first, "max_tau_over_peak": np.round(ratio_max, 3).tolist(),
           "peak_torque_Nm": peak.tolist(),
           "max_joint_speed_after_approach_rad_s": float(np.abs(dq[200:]).max())}
    if first is not None:
        v = dq[200:, first["joint"] - 1]
        crossings = np.flatnonzero(np.signbit(v[1:]) != np.signbit(v[:-1]))
        if len(crossings) >= 3:
            out["oscillation_hz"] = round(float(1e3 / (2.0 * np.mean(np.diff(crossings)))), 1)
    return out


def _one(name: str) -> dict:
    robot, changes, source = CASES[name]
    log.info("saturation_cause: %s", name)
    return {"robot": robot, "force_source": source, **run_case(robot, changes, source)}


STUDIES = {"cases": lambda: {name: _one(name) for name in CASES}}


def run_study(out: str, studies=tuple(STUDIES), seed: int | None = None) -> dict:
    """The cases into ``out/saturation_cause.json``."""
    from controller.errors import InvalidParameter

    if seed is not None:
        raise InvalidParameter("study saturation_cause runs seed 0 (the sweep's): it takes no --seed")
    header = {"point": {"D_d": POINT[0], "Lambda_b": POINT[1], "Lambda_a": POINT[2], "axis": "z",
                        "environment": "free space", "seed": 0}, "seconds": SECONDS}
    return run_named_studies(out, studies, tuple(STUDIES), lambda n: STUDIES[n](), FILENAME, header)


__all__ = ["CASES", "STUDIES", "run_case", "run_study"]
