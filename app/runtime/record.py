"""THE per-tick record: one schema of named fields, and the ring buffers that hold it.

Contract
    ``TICK_FIELDS`` lists every quantity any tick log carries: its name, unit,
    shape of one sample and meaning. Every log is a subset of it, in its
    order:

    * the loop's full-rate record ring (``RECORD_FIELDS``; the dashboard's
      "record" download and :meth:`ControlLoop.record`);
    * the loop's 100 Hz history ring for plots (``HISTORY_FIELDS``);
    * the experiments' ``log.npz`` (``EXPERIMENT_FIELDS``,
      :func:`app.experiments.common.run_protocol`);
    * the README's ``log.npz`` table (:func:`markdown_table`;
      ``tests/test_record.py`` checks that the README shows it).

    Fields with a ``sample`` function are read from the tick's measurement
    and the simulation (``sample(meas, sim)``); the others (``rot``) are
    derived by the log that carries them. Field names are stable: replay and
    export code reads them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from app.choices import CONTROLLER_NAMES

#: Samples per joint in the schema's shapes: the Gen3's 7, as the README
#: prints them; a ring for another arm sizes ``PER_JOINT`` fields by its joints.
N_JOINTS = 7
#: Fields with one value per joint.
PER_JOINT = frozenset({"q", "dq", "phi", "tau_t", "tau_motor", "kf_hat"})

#: A law's number in the ``controller`` field: its index in ``CONTROLLER_NAMES``.
CONTROLLER_INDEX = {name: float(i) for i, name in enumerate(CONTROLLER_NAMES)}


@dataclass(frozen=True)
class TickField:
    """One field of the tick record.

    Attributes:
        name: key in every log (``log.npz``, the record download).
        unit: unit in brackets, as the README prints it.
        shape: shape of one sample (``()`` for a scalar).
        description: what it is, frames included.
        dtype: ``"float"`` or ``"bool"`` (stored as float in the rings).
        sample: ``sample(meas, sim) -> value`` for this tick, or None for a
            field derived by the log that carries it.
    """

    name: str
    unit: str
    shape: tuple[int, ...]
    description: str
    dtype: str = "float"
    sample: Callable | None = None

    def shape_text(self) -> str:
        """``N x 6`` style, as the README writes it (N = samples)."""
        if self.dtype == "bool":
            return "N, bool"
        return "N" if not self.shape else "N x " + " x ".join(map(str, self.shape))


def _f(name, unit, shape, description, sample=None, dtype="float") -> TickField:
    return TickField(name, unit, shape, description, dtype, sample)


#: Every field of a tick, in log order.
TICK_FIELDS: tuple[TickField, ...] = (
    _f("t", "s", (), "time", lambda m, s: m.t),
    _f("f_true", "N, N m", (6,), "ground-truth external wrench at {E}, world axes",
       lambda m, s: m.f_ext_true),
    _f("f_sensor", "N, N m", (6,), "wrist F/T sensor reading at {E}, world axes",
       lambda m, s: m.ft_wrench),
    _f("f_est", "N, N m", (6,), "observer estimate at {E}, world axes", lambda m, s: s.f_est),
    _f("f_human", "N, N m", (6,), "human (drag or scripted) wrench at {E}, world axes",
       lambda m, s: s.human),
    _f("x", "m", (3,), "tool position {E}, world", lambda m, s: m.tool_position),
    _f("x_d", "m", (3,), "desired tool position, world", lambda m, s: s.x_d),
    _f("v", "m/s", (3,), "tool linear velocity from the encoders (J dq), world",
       lambda m, s: m.tool_velocity[:3]),
    _f("a_ctrl", "m/s^2", (3,), "the controller's filtered tool acceleration (the x_ddot of eq. 19)",
       lambda m, s: s.controller.tool_acceleration[:3]),
    _f("xd_dot", "m/s", (3,), "desired tool velocity", lambda m, s: s.v_d),
    _f("xd_ddot", "m/s^2", (3,), "desired tool acceleration", lambda m, s: s.a_d),
    _f("rot", "rad", (3,), "tool rotation vector from the start orientation, world"),
    _f("contact", "-", (), "tool touches the obstacle", lambda m, s: m.in_contact, "bool"),
    _f("contact_force", "N", (3,), "contact force on the tool from the obstacle, world",
       lambda m, s: m.contact_wrench[:3]),
    _f("q", "rad", (N_JOINTS,), "link-side joint angles", lambda m, s: m.q),
    _f("dq", "rad/s", (N_JOINTS,), "link-side joint velocities", lambda m, s: m.dq),
    _f("phi", "rad", (N_JOINTS,), "motor-side joint angles", lambda m, s: m.phi),
    _f("tau_t", "N m", (N_JOINTS,), "measured joint torques", lambda m, s: m.tau_t),
    _f("tau_motor", "N m", (N_JOINTS,), "commanded motor torques", lambda m, s: s.tau),
    _f("kf_hat", "N m/rad", (N_JOINTS,), "adapted joint stiffness",
       lambda m, s: s.controller.kf_hat),
    _f("controller", "-", (), "the control law that ran, as its index in "
       "app.choices.CONTROLLER_NAMES (0 = vdc)", lambda m, s: CONTROLLER_INDEX[s.controller_name]),
)
FIELDS: dict[str, TickField] = {f.name: f for f in TICK_FIELDS}

#: The loop's full-rate record (the dashboard's download).
RECORD_FIELDS = ("t", "q", "dq", "phi", "tau_t", "tau_motor", "f_true", "f_sensor", "f_est",
                 "f_human", "x", "x_d", "contact", "controller")
#: The loop's 100 Hz history (plots).
HISTORY_FIELDS = ("t", "f_est", "f_true", "f_sensor", "x", "x_d", "contact_force", "kf_hat")
#: The experiments' ``log.npz``.
EXPERIMENT_FIELDS = ("t", "f_true", "f_sensor", "f_est", "f_human", "x", "x_d", "v", "a_ctrl",
                     "xd_dot", "xd_ddot", "rot", "contact", "q", "dq", "phi", "tau_t",
                     "tau_motor", "kf_hat", "controller")


def select(names) -> tuple[TickField, ...]:
    """The fields called ``names``, in schema order (KeyError names the unknown one)."""
    names = tuple(names)
    for n in names:
        FIELDS[n]  # noqa: B018 - raises KeyError on an unknown name
    return tuple(f for f in TICK_FIELDS if f.name in names)


def markdown_table(names=EXPERIMENT_FIELDS) -> str:
    """The README's ``log.npz`` table of ``names`` (field | meaning)."""
    rows = ["| field | meaning |", "|---|---|"]
    for f in select(names):
        unit = f" [{f.unit}]" if f.unit != "-" else ""
        rows.append(f"| `{f.name}` | {f.description}{unit} ({f.shape_text()}) |")
    return "\n".join(rows)


class TickRing:
    """Fixed-size ring buffers of schema fields, written one tick at a time.

    ``n_joints`` sizes the ``PER_JOINT`` fields (the arm's joints).
    ``write(meas, sim)`` stores one row (every field's ``sample``); it
    allocates nothing. ``latest(n)`` returns copies of the last ``n`` rows,
    oldest first, booleans as bool.
    """

    def __init__(self, names, length: int, n_joints: int = N_JOINTS) -> None:
        self.fields = select(names)
        if any(f.sample is None for f in self.fields):
            raise KeyError("a ring holds sampled fields only")
        self.length = int(length)
        # np.full touches every page now: np.zeros would commit them lazily,
        # i.e. page faults inside the 1 kHz tick and a resident size that
        # grows until the ring is full (the soak would see it as a leak).
        self.data = {f.name: np.full((self.length, *((n_joints,) if f.name in PER_JOINT
                                                       else f.shape)), 0.0)
                     for f in self.fields}
        self._writers = tuple((self.data[f.name], f.sample) for f in self.fields)
        self.count = 0

    def clear(self) -> None:
        """Forget every row (time restarts: old rows would run backwards)."""
        self.count = 0

    def write(self, meas, sim) -> None:
        i = self.count % self.length
        self.count += 1
        for array, sample in self._writers:
            array[i] = sample(meas, sim)

    def latest(self, n: int) -> dict[str, np.ndarray]:
        n = int(min(n, self.count, self.length))
        end = self.count % self.length
        idx = np.arange(end - n, end) % self.length
        out = {k: v[idx] for k, v in self.data.items()}  # fancy indexing copies
        for f in self.fields:
            if f.dtype == "bool":
                out[f.name] = out[f.name].astype(bool)
        return out


__all__ = ["EXPERIMENT_FIELDS", "FIELDS", "HISTORY_FIELDS", "N_JOINTS", "PER_JOINT", "RECORD_FIELDS", "TICK_FIELDS",
           "TickField", "TickRing", "markdown_table", "select"]
