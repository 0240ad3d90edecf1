"""Export a recorded run to MCAP with Foxglove schemas (``vdc-lab export LOG --mcap OUT``).

Contract: one message per exported tick (every ``every``-th tick of the
log) on each topic, stamped with the log's time ``t`` [s] (log time and
header stamp, nanoseconds from t = 0):

=====================  ===========================  ===========================================
topic                  schema                       contents
=====================  ===========================  ===========================================
``/tf``                ``foxglove.FrameTransforms``  world -> ``base_link``, the seven links and
                                                    ``E`` (the tool point {E}), as
                                                    ``recording.ArmKinematics`` places them
``/wrench/<name>``     ``vdc_lab.Wrench`` (JSON)     ``estimate``, ``truth``, ``sensor``,
                                                    ``human``: force [N] and torque [N m] at
                                                    {E} in world axes
``/joint_states``      ``foxglove.JointStates``      link side: q [rad], dq [rad/s], tau_t [N m]
``/motor_states``      ``foxglove.JointStates``      motor side: phi [rad], tau_motor [N m]
``/series/<field>``    ``vdc_lab.Series`` (JSON)     every other field of the log, as ``value``
=====================  ===========================  ===========================================

The file opens in Foxglove (3D panel on ``/tf``, Plot panel on the rest).
"""

from __future__ import annotations

import io
import json
import os

import numpy as np

from controller.errors import InvalidParameter
from controller.model import JOINT_NAMES, LINK_NAMES, N_JOINTS
from controller.validation import whole_number

from app.runtime.recording import ArmKinematics, RunLog, load_log

#: Topic of each wrench field.
WRENCH_TOPICS = {"f_est": "/wrench/estimate", "f_true": "/wrench/truth",
                 "f_sensor": "/wrench/sensor", "f_human": "/wrench/human"}
#: Frames on ``/tf``: the published links and the tool point.
FRAMES = ("base_link", *LINK_NAMES, "E")
_JOINT_FIELDS = ("t", "q", "dq", "phi", "dphi", "tau_t", "tau_motor")
_VECTOR = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
WRENCH_SCHEMA = {
    "title": "vdc_lab.Wrench", "type": "object",
    "properties": {"timestamp": {"type": "object", "properties": {
        "sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
        "frame_id": {"type": "string"}, "point": {"type": "string"},
        "force": _VECTOR, "torque": _VECTOR},
}
SERIES_SCHEMA = {
    "title": "vdc_lab.Series", "type": "object",
    "properties": {"value": {"oneOf": [{"type": "number"},
                                       {"type": "array", "items": {"type": "number"}}]}},
}


def _schema(definition: dict):
    import foxglove

    return foxglove.Schema(name=definition["title"], encoding="jsonschema",
                           data=json.dumps(definition).encode())


def export_mcap(run: RunLog, out, *, every: int = 1, overwrite: bool = False) -> dict[str, int]:
    """Write ``run`` to ``out`` (a path or a binary file object); returns messages per topic.

    Args:
        every: export every ``every``-th tick (1: all).
        overwrite: replace an existing file at ``out``.
    """
    import foxglove
    from foxglove.channels import FrameTransformsChannel, JointStatesChannel
    from foxglove.messages import (FrameTransform, FrameTransforms, JointState, JointStates,
                                   Quaternion, Timestamp, Vector3)
    from viser.transforms import SO3

    every = whole_number(every, "every", 1, 1_000_000)
    if isinstance(out, (str, os.PathLike)) and os.path.exists(out) and not overwrite:
        raise InvalidParameter(f"{out} exists; choose another name or pass overwrite")
    kinematics = ArmKinematics()
    rows = np.arange(0, len(run), every)
    t = run.t[rows]
    q = run.get("q", N_JOINTS)[rows]
    poses = np.zeros((len(rows), len(FRAMES), 4, 4))
    for k, qk in enumerate(q):
        links, tool = kinematics.poses(qk)
        poses[k, :-1], poses[k, -1] = links, tool
    wxyz = SO3.from_matrix(poses[..., :3, :3]).wxyz
    xyz = poses[..., :3, 3]
    series = [k for k in run.fields if k not in _JOINT_FIELDS and k not in WRENCH_TOPICS]
    counts = {}
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(out, allow_overwrite=overwrite, context=ctx)
    try:
        tf = FrameTransformsChannel("/tf", context=ctx)
        joints = JointStatesChannel("/joint_states", context=ctx)
        motors = JointStatesChannel("/motor_states", context=ctx)
        wrench_schema, series_schema = _schema(WRENCH_SCHEMA), _schema(SERIES_SCHEMA)
        wrenches = {f: (foxglove.Channel(topic, schema=wrench_schema, message_encoding="json",
                                         context=ctx), run.get(f, 6)[rows])
                    for f, topic in WRENCH_TOPICS.items() if f in run.fields}
        scalars = {f: (foxglove.Channel(f"/series/{f}", schema=series_schema,
                                        message_encoding="json", context=ctx,
                                        metadata=_units(f)),
                       np.asarray(run.fields[f], float).reshape(len(run), -1)[rows])
                   for f in series}
        if run.controller_names:  # which control law(s) ran, in order
            writer.write_metadata("vdc-lab", {"controllers": ",".join(run.controller_names)})
        side = {name: run.get(name, N_JOINTS)[rows] if name in run.fields else None
                for name in ("dq", "tau_t", "phi", "dphi", "tau_motor")}
        for k in range(len(rows)):
            ns = int(round(float(t[k]) * 1e9))
            stamp = Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)
            tf.log(FrameTransforms(transforms=[
                FrameTransform(timestamp=stamp, parent_frame_id="world", child_frame_id=name,
                               translation=Vector3(x=xyz[k, j, 0], y=xyz[k, j, 1], z=xyz[k, j, 2]),
                               rotation=Quaternion(w=wxyz[k, j, 0], x=wxyz[k, j, 1],
                                                   y=wxyz[k, j, 2], z=wxyz[k, j, 3]))
                for j, name in enumerate(FRAMES)]), log_time=ns)
            joints.log(_joint_states(JointStates, JointState, stamp, q[k], side["dq"],
                                     side["tau_t"], k), log_time=ns)
            if side["phi"] is not None:
                motors.log(_joint_states(JointStates, JointState, stamp, side["phi"][k],
                                         side["dphi"], side["tau_motor"], k), log_time=ns)
            sec = {"sec": stamp.sec, "nsec": stamp.nsec}
            for channel, w in wrenches.values():
                channel.log({"timestamp": sec, "frame_id": "world", "point": "E",
                             "force": dict(zip("xyz", map(float, w[k, :3]))),
                             "torque": dict(zip("xyz", map(float, w[k, 3:])))}, log_time=ns)
            for channel, v in scalars.values():
                value = v[k]
                channel.log({"value": float(value[0]) if value.size == 1 else value.tolist()},
                            log_time=ns)
    finally:
        writer.close()
    n = len(rows)
    counts.update({"/tf": n, "/joint_states": n})
    if side["phi"] is not None:
        counts["/motor_states"] = n
    counts.update({WRENCH_TOPICS[f]: n for f in wrenches})
    counts.update({f"/series/{f}": n for f in scalars})
    return counts


def _units(name: str) -> dict[str, str]:
    """The field's unit and meaning from the tick-record schema, as channel metadata."""
    from app.runtime.record import FIELDS

    field = FIELDS.get(name)
    return {} if field is None else {"unit": field.unit, "description": field.description}


def _joint_states(JointStates, JointState, stamp, position, velocity, effort, k):
    return JointStates(timestamp=stamp, joints=[
        JointState(name=name, position=float(position[i]),
                   velocity=None if velocity is None else float(velocity[k, i]),
                   effort=None if effort is None else float(effort[k, i]))
        for i, name in enumerate(JOINT_NAMES)])


def mcap_bytes(run: RunLog, every: int = 1) -> bytes:
    """``run`` as MCAP file content (the dashboard's download)."""
    buf = io.BytesIO()
    export_mcap(run, buf, every=every)
    return buf.getvalue()


def export(log_path: str, out: str, every: int = 1, overwrite: bool = False) -> dict[str, int]:
    """``vdc-lab export LOG --mcap OUT``: read ``log_path``, write ``out``, print a summary."""
    counts = export_mcap(load_log(log_path), out, every=every, overwrite=overwrite)
    print(f"wrote {out}: {len(counts)} topics, {sum(counts.values())} messages")
    return counts


__all__ = ["FRAMES", "SERIES_SCHEMA", "WRENCH_SCHEMA", "WRENCH_TOPICS", "export", "export_mcap",
           "mcap_bytes"]
