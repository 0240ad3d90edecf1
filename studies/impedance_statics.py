"""What leaves the impedance baselines off f / K_d: ``vdc-lab study controllers --only residual``.

The push of ``tests/test_controllers.py`` (M_d 2 kg, D_d 100 N s/m, K_d 200
N/m, (8, -8, 8) N, truth-fed) by ``torque_feedback_impedance`` and
``operational_space_impedance``, on a ladder of plants that takes one cause
away at a time (``LADDER``):

1. ``default``: the default plant, ``controllers_study.statics``' window (the
   rest 1 s after the start, the mean over 3-5 s of the push);
2. ``no_static_friction``: no Coulomb, Stribeck or load friction on links and
   motors (``controllers_study.statics``' variant), the same window;
3. ``settled``: the same, the rest taken after 10 s and the push settled 10 s
   before the 2 s mean (the torque loop settles slowly onto the torque
   sensors' bias: a rest taken at 1 s is still moving);
4. ``nominal_robot``: the same on the nominal robot (``model_error.enabled``
   False: the URDF's inertia and the nominal ``k_f`` exactly);
5. ``ideal_sensors``: the same with ideal sensors (``simulation.ideal_sensors``).

The torque-feedback law also runs step 4 at other ``B_th / B``
(``RATIOS``): the torque loop multiplies the torque sensors' errors by
``B / B_th - 1``. Each run records the statics error per axis, the tool's
drift over the mean window (a window on a still-moving tool reads short),
the motor torques' RMS above 80 Hz (a limit cycle of the torque loop) and
the share of ticks at a torque limit; the torque-feedback law also splits
the displacement into its own spring's (``x(q_bar)``) and the joint springs'
in series (``x(q) - x(q_bar)``), against ``J k^-1 J^T f`` with the
plant's true ``k``. The runs are short: they run in this process.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from app.plant import load_default_plant_parameters
from app.simulation import Simulation, SimulationConfig
from controller.admittance import AdmittanceParameters
from controller.torque_feedback import JointTorqueFeedback, TorqueFeedbackSettings

#: The push of tests/test_controllers.py (``controllers_study.statics`` too).
STATICS_SET = AdmittanceParameters(M_d=[2.0] * 3, D_d=[100.0] * 3, K_d=[200.0] * 3)
STATICS_PUSH = np.array([8.0, -8.0, 8.0, 0.0, 0.0, 0.0])

#: The ladder's steps: (name, static friction, model error, realistic sensors,
#: hold before the rest [s], settle of the push before its mean [s]).
LADDER = (("default", True, True, True, 1.0, 3.0),
          ("no_static_friction", False, True, True, 1.0, 3.0),
          ("settled", False, True, True, 10.0, 10.0),
          ("nominal_robot", False, False, True, 10.0, 10.0),
          ("ideal_sensors", False, False, False, 10.0, 10.0))
LAWS = ("torque_feedback_impedance", "operational_space_impedance")
#: ``B_th / B`` of the torque-feedback law's extra runs on the ``nominal_robot`` step
#: (1: no torque feedback; the default is 0.2).
RATIOS = (1.0, 0.5, 0.3)
MEAN_S = 2.0
#: Above this the motor torques are a limit cycle, not the push's response [Hz].
HIGH_BAND_HZ = 80.0


def ladder_plant(static_friction: bool, model_error: bool, realistic_sensors: bool):
    """The default plant with the causes of ``LADDER`` taken away."""
    p = load_default_plant_parameters()
    if not static_friction:
        z = np.zeros(7)
        p = p.replace(friction=p.friction.replace(link_coulomb=z, motor_coulomb=z, motor_stribeck=z,
                                                  link_load_friction=0.0, motor_load_friction=0.0))
    if not model_error:
        p = p.replace(model_error=p.model_error.replace(enabled=False))
    if not realistic_sensors:
        p = p.replace(simulation=p.simulation.replace(ideal_sensors=True))
    return p


def _tool_at(law, q: np.ndarray) -> np.ndarray:
    law.kinematics(q)
    return law.x.copy()


def residual_cell(law: str, step: str, ratio: float | None = None) -> dict:
    """The push by ``law`` on ladder step ``step`` (``B_th / B`` = ``ratio`` if given)."""
    _, friction, error, sensors, hold, settle = next(s for s in LADDER if s[0] == step)
    sim = Simulation(SimulationConfig(plant=ladder_plant(friction, error, sensors), controller=law,
                                      admittance=STATICS_SET, force_source="truth"))
    c = sim.controller
    if ratio is not None:
        c.feedback = JointTorqueFeedback(c.feedback.settings.replace(inertia_ratio=ratio), c._kf)
        m = sim.meas
        c.reset(m.q, m.dq, m.phi, m.dphi, x_d=sim.x_d)
    sim.run(hold)
    rest, q_rest = sim.meas.tool_position.copy(), sim.meas.q.copy()
    q_bar_rest = getattr(c, "q_bar", q_rest).copy()
    sim.run(settle, STATICS_PUSH)
    n = int(MEAN_S * 1000)
    x, tau = np.zeros((n, 3)), np.zeros((n, 7))
    for k in range(n):
        x[k] = sim.step(STATICS_PUSH).tool_position
        tau[k] = sim.tau
    per_f = STATICS_SET.K_d / STATICS_PUSH[:3]
    sos = signal.butter(4, HIGH_BAND_HZ, btype="highpass", fs=1000.0, output="sos")
    high = np.sqrt(np.mean(signal.sosfilt(sos, tau, axis=0)[200:] ** 2, axis=0))
    out = {"law": law, "step": step, "inertia_ratio": ratio, "hold_s": hold, "settle_s": settle,
           "statics_error": ((x.mean(axis=0) - rest) * per_f - 1.0).tolist(),
           "window_drift_mm": (1e3 * (x[-500:].mean(axis=0) - x[:500].mean(axis=0))).tolist(),
           "high_band_torque_rms_nm": float(high.max()),
           "saturated_fraction": float(np.mean(np.any(np.abs(tau) >= sim.gains.torque_limit - 1e-9,
                                                      axis=1)))}
    if hasattr(c, "q_bar"):  # the law's own spring, and the joint springs in series with it
        own = _tool_at(c, c.q_bar) - _tool_at(c, q_bar_rest)
        total = _tool_at(c, sim.meas.q) - _tool_at(c, q_rest)
        out["own_spring_error"] = (own * per_f - 1.0).tolist()
        out["series_springs"] = ((total - own) * per_f).tolist()
        # the same from the model: J k^-1 J^T f at the pushed posture, the true k
        c.kinematics(sim.meas.q)
        k = sim.plant.joint_stiffness
        out["series_springs_model"] = (c.J[:3] @ (c.J.T @ STATICS_PUSH / k) * per_f).tolist()
    return out


def residual() -> dict:
    """Every ``LADDER`` step for both laws, and the ``RATIOS`` runs."""
    runs = [residual_cell(law, step[0]) for law in LAWS for step in LADDER]
    runs += [residual_cell(LAWS[0], "nominal_robot", r) for r in RATIOS]
    return {"push_n": STATICS_PUSH[:3].tolist(), "K_d": STATICS_SET.K_d[0],
            "default_inertia_ratio": TorqueFeedbackSettings().inertia_ratio,
            "high_band_hz": HIGH_BAND_HZ, "mean_s": MEAN_S, "runs": runs}


__all__ = ["LADDER", "LAWS", "RATIOS", "STATICS_PUSH", "STATICS_SET", "ladder_plant", "residual",
           "residual_cell"]
