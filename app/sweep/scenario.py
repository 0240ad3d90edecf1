"""One run of the envelope sweep: approach, contact, a scripted push, release.

A run is one admittance on one axis (``RunSpec``: D_d, Lambda_b = M_d/D_d,
Lambda_a = K_d/D_d), against one environment (free space, or the plant's
horizontal surface of a given stiffness) with one model-error seed. The other
two axes keep the section 5.3 values. The closed loop is the real one
(``app.simulation.Simulation``: MuJoCo plant, momentum observer or F/T
sensor as the force source, VDC + admittance), run headless without the fault
monitor's hold and without the rendering's own refusals, so that what happens
is recorded, not stopped.

Phases (seconds at ``time_scale`` 1; all scale together)::

    settle 0.2   x_d at home
    approach 0.5 x_d moves (cosine ramp, with its velocity and acceleration
                 feed-forward) by -(GAP + depth) along the axis: through the
                 surface GAP below the tool, to ``depth`` beyond it
    dwell 0.4    resting in contact (with K_d > 0, at about TARGET_FORCE)
    push 0.6     a raised-cosine human push of PUSH_FORCE into the surface
    hold 0.5     in contact again (the "contact hold" window, its last 0.4 s)
    release 0.4  x_d back to home: contact breaks
    rest 0.5     free (the "free rest" window, its last 0.4 s)

``depth = min(MAX_DEPTH, TARGET_FORCE / K_d)`` so that the static contact
force is about TARGET_FORCE whatever K_d (K_d = 0: MAX_DEPTH, the force then
comes from the push alone). In free space the same motion and push happen
without a surface.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from controller.errors import InvalidParameter, VdcError
from controller.gains import AdmittanceLimits, VdcGains
from controller.robot import DEFAULT_ROBOT, ROBOTS
from controller.validation import choice, finite_number, whole_number

from app.choices import (CONTROLLER_NAMES, DEFAULT_CONTROLLER, DEFAULT_FORCE_SOURCE,
                         DEFAULT_RENDERING, ENVELOPE_FORCE_SOURCES)

AXES = ("x", "y", "z")
#: Surface below the tool at the start [m].
GAP = 0.01
#: Largest commanded depth beyond the surface [m].
MAX_DEPTH = 0.01
#: Static contact force the commanded depth aims at [N].
TARGET_FORCE = 15.0
#: Peak of the scripted push into the surface [N].
PUSH_FORCE = 15.0
#: Phase names and durations at time_scale 1 [s].
PHASES = (("settle", 0.2), ("approach", 0.5), ("dwell", 0.4), ("push", 0.6), ("hold", 0.5),
          ("release", 0.4), ("rest", 0.5))
#: Length of each classification window at the end of its phase [s] (scaled).
WINDOW = 0.4
#: Joint speed [rad/s] above which the run counts as diverged: the fault
#: monitor's ``FaultLimits.max_joint_speed`` default.
MAX_JOINT_SPEED = 8.0
#: Tool distance from home [m] beyond which the run counts as diverged (run away).
MAX_EXCURSION = 0.5
#: Gains for the sweep: the controller's hand-tuned admittance limits are
#: what the sweep measures, so they are opened wide here.
SWEEP_GAINS_LIMITS = AdmittanceLimits(max_lambda_a=1e9, max_lambda_b=1e9, min_damping=1e-9)


@dataclass(frozen=True)
class RunSpec:
    """What one sweep run is.

    Attributes:
        axis: the swept translational axis, "x", "y" or "z".
        D_d: desired damping on that axis [N s/m], > 0.
        Lambda_b: ``M_d / D_d`` [s], >= 0.
        Lambda_a: ``K_d / D_d`` [1/s], >= 0.
        stiffness: surface stiffness [N/m]; 0 = free space (z only for > 0:
            the plant's surface is horizontal).
        seed: model-error and sensor-noise seed of the plant, >= 0.
        time_scale: all phases scaled by this factor [-], > 0.
        rendering: how the admittance is rendered (``app.rendering``).
        force_source: what feeds the admittance, "observer" or "sensor".
        controller: the control law (``app.choices.CONTROLLER_NAMES``).
        robot: the arm (``controller.robot.ROBOTS``), its own plant, gains and
            home; the Gen3 with its identified observer model, another arm
            with its nominal one (``app.simulation.Simulation``).
    """

    axis: str
    D_d: float
    Lambda_b: float
    Lambda_a: float
    stiffness: float
    seed: int
    time_scale: float = 1.0
    rendering: str = DEFAULT_RENDERING
    force_source: str = DEFAULT_FORCE_SOURCE
    controller: str = DEFAULT_CONTROLLER
    robot: str = DEFAULT_ROBOT

    def __post_init__(self) -> None:
        put = functools.partial(object.__setattr__, self)
        put("robot", choice(self.robot, "robot", ROBOTS))
        put("controller", choice(self.controller, "controller", CONTROLLER_NAMES))
        put("axis", choice(self.axis, "axis", AXES))
        put("D_d", finite_number(self.D_d, "D_d [N s/m]", 0.0, low_open=True))
        put("Lambda_b", finite_number(self.Lambda_b, "Lambda_b = M_d/D_d [s]", 0.0))
        put("Lambda_a", finite_number(self.Lambda_a, "Lambda_a = K_d/D_d [1/s]", 0.0))
        put("stiffness", finite_number(self.stiffness, "surface stiffness [N/m]", 0.0, 2e5))
        put("seed", whole_number(self.seed, "seed", 0))
        put("time_scale", finite_number(self.time_scale, "time_scale", 0.0, 10.0, low_open=True))
        from app.rendering import rendering

        rendering(self.rendering)
        put("force_source", choice(self.force_source, "force source", ENVELOPE_FORCE_SOURCES))
        if self.stiffness > 0 and self.axis != "z":
            raise InvalidParameter(f"a surface exists only for axis 'z' (the plant's obstacle is "
                                   f"horizontal); got axis {self.axis!r} with {self.stiffness:g} N/m")

    @property
    def M_d(self) -> float:
        return self.Lambda_b * self.D_d

    @property
    def K_d(self) -> float:
        return self.Lambda_a * self.D_d

    @property
    def key(self) -> str:
        """A string naming the run, unique within a sweep (resume uses it)."""
        key = (f"{self.axis}|D={self.D_d:.6g}|Lb={self.Lambda_b:.6g}|La={self.Lambda_a:.6g}"
               f"|k={self.stiffness:.6g}|s={self.seed}|ts={self.time_scale:.6g}")
        key = key if self.rendering == DEFAULT_RENDERING else f"{key}|r={self.rendering}"
        key = key if self.force_source == DEFAULT_FORCE_SOURCE else f"{key}|f={self.force_source}"
        key = key if self.controller == DEFAULT_CONTROLLER else f"{key}|c={self.controller}"
        return key if self.robot == DEFAULT_ROBOT else f"{key}|robot={self.robot}"

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def duration(self) -> float:
        """Simulated length of the run [s]."""
        return sum(d for _, d in PHASES) * self.time_scale


@dataclass(frozen=True)
class RunSignals:
    """What a run recorded, for the classifier (one row per 1 ms tick).

    Attributes:
        dt: tick [s].
        contact_force: surface force on the robot along the axis [N] (n,).
        tool_velocity: tool linear velocity, world [m/s] (n, 3).
        tau: commanded motor torque [N m] (n, joints).
        torque_limit: motor torque limit [N m] (joints,).
        windows: name -> (first, last + 1) tick indices of classification windows.
        has_surface: whether the run had a surface (the force is then checked).
        diverged: why the run stopped early (None if it ran to its end).
        diverged_at: simulated time of that [s] (None if it did not).
    """

    dt: float
    contact_force: np.ndarray
    tool_velocity: np.ndarray
    tau: np.ndarray
    torque_limit: np.ndarray
    windows: dict
    has_surface: bool
    diverged: str | None = None
    diverged_at: float | None = None


class _ScriptedApproach:
    """x_d(t): home, down by ``stroke`` along ``axis`` and back (cosine ramps)."""

    def __init__(self, x0: np.ndarray, axis: int, stroke: float, scale: float) -> None:
        self.x0, self.axis, self.stroke = np.asarray(x0, float).copy(), axis, stroke
        ends = np.cumsum([d * scale for _, d in PHASES])
        starts = ends - np.array([d * scale for _, d in PHASES])
        self.t_down = (starts[1], ends[1])
        self.t_up = (starts[5], ends[5])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, v, a = self.x0.copy(), np.zeros(3), np.zeros(3)
        (d0, d1), (u0, u1) = self.t_down, self.t_up
        if t < d0:
            off, dv, da = 0.0, 0.0, 0.0
        elif t < d1:
            off, dv, da = _ramp(t - d0, d1 - d0, -self.stroke)
        elif t < u0:
            off, dv, da = -self.stroke, 0.0, 0.0
        elif t < u1:
            off, dv, da = _ramp(t - u0, u1 - u0, self.stroke)
            off -= self.stroke
        else:
            off, dv, da = 0.0, 0.0, 0.0
        x[self.axis] += off
        v[self.axis], a[self.axis] = dv, da
        return x, v, a


def _ramp(t: float, T: float, delta: float) -> tuple[float, float, float]:
    """Cosine ramp from 0 to ``delta`` over ``T``: position, velocity, acceleration."""
    s = math.pi * t / T
    return (delta * 0.5 * (1.0 - math.cos(s)), delta * 0.5 * math.pi / T * math.sin(s),
            delta * 0.5 * (math.pi / T) ** 2 * math.cos(s))


@functools.lru_cache(maxsize=1)
def _observer_model():
    from app.observer_model import load_observer_model

    return load_observer_model()


def build_simulation(spec: RunSpec):
    """The closed loop of ``spec``: section 5.3 admittance with the swept axis
    replaced, on ``spec.robot``'s plant with its default gains
    (``VdcGains.for_robot``) and the admittance limits opened."""
    from app.plant import load_default_plant_parameters
    from app.plant.parameters import PlantParameters
    from app.simulation import Simulation, SimulationConfig, section53_admittance

    i = AXES.index(spec.axis)
    base = section53_admittance()
    M_d, D_d, K_d = (np.array(v, dtype=float) for v in (base.M_d, base.D_d, base.K_d))
    M_d[i], D_d[i], K_d[i] = spec.M_d, spec.D_d, spec.K_d
    gen3 = spec.robot == DEFAULT_ROBOT
    plant = load_default_plant_parameters() if gen3 else PlantParameters.for_robot(spec.robot)
    plant = plant.replace(model_error=plant.model_error.replace(seed=spec.seed),
                          simulation=plant.simulation.replace(noise_seed=spec.seed))
    config = SimulationConfig(plant=plant, admittance=base.replace(M_d=M_d, D_d=D_d, K_d=K_d),
                              gains=VdcGains.for_robot(spec.robot).replace(limits=SWEEP_GAINS_LIMITS),
                              force_source=spec.force_source, rendering=spec.rendering,
                              rendering_limits=False, controller=spec.controller, robot=spec.robot)
    # Only the Gen3 has an identified observer model; None gives another arm its nominal one.
    return Simulation(config, observer_model=_observer_model() if gen3 else None)


def run_scenario(spec: RunSpec, observe=None, extra_rest: float = 0.0) -> RunSignals:
    """Run ``spec`` closed loop and return its signals (stops early on divergence).

    ``observe(sim, meas)``, if given, is called after every tick (a watch or
    monitor riding along; it changes nothing). ``extra_rest`` [s] >= 0 lets the
    run go on that long in free rest past its last phase; the classification
    windows stay where the sweep has them, so the verdict is the sweep's (what
    comes after is for an observer that needs longer than the run to see it).
    """
    extra_rest = finite_number(extra_rest, "extra_rest [s]", 0.0, 60.0)
    sim = build_simulation(spec)
    i = AXES.index(spec.axis)
    depth = MAX_DEPTH if spec.K_d <= 0 else min(MAX_DEPTH, TARGET_FORCE / spec.K_d)
    home = sim.x_home.copy()
    if spec.stiffness > 0:
        sim.plant.set_obstacle(enabled=True, height=home[2] - GAP, stiffness=spec.stiffness)
    sim.set_scenario("trajectory")  # then the scripted path replaces the default one
    sim.trajectory = _ScriptedApproach(home, i, GAP + depth, spec.time_scale)
    scale = spec.time_scale
    ends = np.cumsum([d * scale for _, d in PHASES])
    push_start, push_len = ends[2], PHASES[3][1] * scale
    n = int(round((spec.duration + extra_rest) / 1e-3))
    force = np.zeros(n)
    vel = np.zeros((n, 3))
    tau = np.zeros((n, sim.robot.n_joints))
    human = np.zeros(6)
    diverged = diverged_at = None
    k = 0
    t0 = sim.meas.t
    try:
        for k in range(n):
            t = sim.meas.t - t0
            s = (t - push_start) / push_len
            human[i] = -PUSH_FORCE * 0.5 * (1.0 - math.cos(2.0 * math.pi * s)) if 0 < s < 1 else 0.0
            meas = sim.step(human)
            if observe is not None:
                observe(sim, meas)
            force[k] = meas.contact_wrench[i]
            vel[k] = meas.tool_velocity[:3]
            tau[k] = sim.tau
            speed = max(np.abs(meas.dq).max(), np.abs(meas.dphi).max())
            if not speed <= MAX_JOINT_SPEED:
                diverged = f"joint speed {speed:.3g} rad/s > {MAX_JOINT_SPEED:g} rad/s"
            elif np.linalg.norm(meas.tool_position - home) > MAX_EXCURSION:
                diverged = f"tool more than {MAX_EXCURSION:g} m from home"
            elif not np.all(np.isfinite(sim.tau)):
                diverged = "non-finite motor torque"
            if diverged:
                break
    except VdcError as exc:  # SimulationDiverged, or the controller refusing a non-finite state
        diverged = f"{type(exc).__name__}: {exc}"
    if diverged is not None:
        diverged_at = float(k * 1e-3)
        n = k + 1
    windows = {}
    for name, phase in (("contact hold", 4), ("free rest", 6)):
        last = int(round(ends[phase] / 1e-3))
        windows[name] = (last - int(round(WINDOW * scale / 1e-3)), last)
    return RunSignals(dt=1e-3, contact_force=force[:n], tool_velocity=vel[:n], tau=tau[:n],
                      torque_limit=np.asarray(sim.plant.params.joints.torque_limit, dtype=float),
                      windows=windows, has_surface=spec.stiffness > 0, diverged=diverged,
                      diverged_at=diverged_at)


def timed_run(spec: RunSpec) -> tuple[RunSignals, float]:
    """``run_scenario`` and its compute time [s] (process time is not used:
    the figure must include what the run waits for inside the process)."""
    start = time.perf_counter()
    signals = run_scenario(spec)
    return signals, time.perf_counter() - start
