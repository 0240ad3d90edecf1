"""What the plant reports each tick: ``Measurement`` and the buffer behind it.

The plant writes one tick's sample into one preallocated float buffer (the
compiled kernels of ``app.plant.kernels`` address it by the offsets below);
each ``Measurement`` is a read-only copy of that buffer, its fields views
into the copy (``app.plant.snapshots`` refills one that nothing holds any more
instead of allocating a new one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False, slots=True)
class Measurement:
    """Everything the plant reports at time ``t`` (one tick's sample).

    All arrays are read-only views of one buffer holding this sample; the
    plant never writes to it again while anything holds the Measurement or
    one of its arrays (``app.plant.snapshots``). Wrenches ``[f; n]`` "at {E},
    world axes" have the moment about the tool point.

    Attributes:
        t: simulated time [s].
        q, dq: link encoders [rad], [rad/s] (n,).
        phi, dphi: motor encoders [rad], [rad/s] (n,).
        tau_t: joint torque sensors ``k_f (phi - q)`` + noise [N m] (eq. 6).
        tau_t_true: the same without noise [N m].
        tau_motor: motor torque applied over the last tick, after saturation
            [N m] (zero right after ``reset``).
        ft_wrench: wrist F/T sensor reading, re-expressed at {E} in world axes
            [N, N m]: the external wrench that reaches the flange plus noise.
            Like the Axia80 with tool-load compensation, the gripper's own
            weight and inertia are compensated, so the ideal reading is the
            external wrench on the gripper.
        ft_flange: the raw F/T reading, flange {T_O} axes, moment about the
            flange origin [N, N m]; the noise (std ``ft_sensor.force_noise``,
            ``ft_sensor.torque_noise`` per axis) is added here.
        f_ext_true: ground-truth external wrench at {E}, world axes [N, N m]
            (``human_wrench + contact_wrench``).
        human_wrench: the human wrench at {E}, world axes [N, N m] (the one
            passed to the last ``step``, held).
        contact_wrench: the obstacle's wrench at {E}, world axes [N, N m]
            (from the state at ``t``; it acts over the next tick).
        in_contact: whether {E} penetrates the enabled obstacle.
        tool_position: {E} in world [m] (3,).
        tool_rotation: world_R_E [-] (3, 3).
        tool_velocity: ``[v; w]`` of {E} in world axes [m/s, rad/s] (6,).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    tau_t: np.ndarray
    tau_t_true: np.ndarray
    tau_motor: np.ndarray
    ft_wrench: np.ndarray
    ft_flange: np.ndarray
    f_ext_true: np.ndarray
    human_wrench: np.ndarray
    contact_wrench: np.ndarray
    in_contact: bool
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    tool_velocity: np.ndarray


#: Joints the per-tick buffer has room for: an arm of n <= MAX_JOINTS joints
#: uses the first n entries of each per-joint field.
MAX_JOINTS = 7
#: Layout of the per-tick buffer: (field, size) in buffer order.
LAYOUT = (
    ("q", MAX_JOINTS), ("phi", MAX_JOINTS), ("dq", MAX_JOINTS), ("dphi", MAX_JOINTS),
    ("tau_t", MAX_JOINTS), ("tau_t_true", MAX_JOINTS), ("tau_motor", MAX_JOINTS), ("ft_wrench", 6), ("ft_flange", 6), ("f_ext_true", 6),
    ("human_wrench", 6), ("contact_wrench", 6), ("tool_position", 3),
    ("tool_rotation", 9), ("tool_velocity", 6),
)


def _slices(layout) -> tuple[dict[str, slice], int]:
    out, offset = {}, 0
    for name, size in layout:
        out[name] = slice(offset, offset + size)
        offset += size
    return out, offset


#: Field name -> slice of the buffer; the buffer's length.
SLICES, BUFFER_SIZE = _slices(LAYOUT)
_JOINT_FIELDS = ("q", "phi", "dq", "dphi", "tau_t", "tau_t_true", "tau_motor")


def vector_fields(n_joints: int = MAX_JOINTS) -> tuple[slice, ...]:
    """Slices of Measurement's vector fields from q to contact_wrench, in field
    order, for an arm of ``n_joints`` (the first entries of each per-joint field)."""
    return tuple(
        slice(SLICES[name].start, SLICES[name].start + n_joints) if name in _JOINT_FIELDS
        else SLICES[name]
        for name in ("q", "dq", "phi", "dphi", "tau_t", "tau_t_true", "tau_motor", "ft_wrench",
                     "ft_flange", "f_ext_true", "human_wrench", "contact_wrench")
    )


#: The slices for a 7-joint arm.
VECTOR_FIELDS = vector_fields()


def measurement_from_buffer(t: float, buf: np.ndarray, in_contact: bool,
                            fields: tuple[slice, ...] = VECTOR_FIELDS) -> Measurement:
    """A ``Measurement`` whose arrays are views of a read-only copy of ``buf``
    (``fields``: ``vector_fields(n)`` of the arm)."""
    b = buf.copy()
    b.flags.writeable = False
    return Measurement(
        t, *[b[s] for s in fields], in_contact,
        b[SLICES["tool_position"]], b[SLICES["tool_rotation"]].reshape(3, 3),
        b[SLICES["tool_velocity"]],
    )
