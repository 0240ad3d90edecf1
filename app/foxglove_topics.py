"""The tick record as Foxglove topics: channels, schemas and messages.

One definition for both writers of Foxglove data: the MCAP export
(``app.export_mcap``, a log row by row) and the live stream
(``app.foxglove_live``, the loop's snapshots). Each message is stamped with
the tick's simulated time ``t`` [s] (log time and header stamp, nanoseconds
from t = 0):

=====================  ===========================  ===========================================
topic                  schema                       contents
=====================  ===========================  ===========================================
``/tf``                ``foxglove.FrameTransforms``  world -> the base link, the n links and
                                                    ``E`` (the tool point {E}): ``frame_names``
``/wrench/<name>``     ``vdc_lab.Wrench`` (JSON)     ``estimate``, ``truth``, ``sensor``,
                                                    ``human``: force [N] and torque [N m] at
                                                    {E} in world axes
``/joint_states``      ``foxglove.JointStates``      link side: q [rad], dq [rad/s], tau_t [N m]
``/motor_states``      ``foxglove.JointStates``      motor side: phi [rad], dphi [rad/s],
                                                    tau_motor [N m]
``/series/<field>``    ``vdc_lab.Series`` (JSON)     every other field, as ``value``
=====================  ===========================  ===========================================

Which topics exist follows the fields a source carries (a wrench topic per
wrench field, ``/motor_states`` with ``phi``, a series per other field), so a
source with the loop's record fields (``app.runtime.record.RECORD_FIELDS``)
has the same topics and schemas whichever writer it goes to.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Iterable, Mapping

import numpy as np

from controller.robot import DEFAULT_ROBOT, load_robot

#: Topic of each wrench field.
WRENCH_TOPICS = {"f_est": "/wrench/estimate", "f_true": "/wrench/truth",
                 "f_sensor": "/wrench/sensor", "f_human": "/wrench/human"}


def frame_names(robot=DEFAULT_ROBOT) -> tuple[str, ...]:
    """Frames on ``/tf`` of ``robot`` (``controller.robot``): its base link,
    the n published links (``Snapshot.link_poses`` order) and the tool point ``E``."""
    robot = load_robot(robot)
    return (robot.base_link, *robot.links, "E")


#: Frames on ``/tf`` of the default arm.
FRAMES = frame_names()
#: Fields carried by ``/joint_states`` and ``/motor_states`` (and ``t``, the stamp).
JOINT_FIELDS = ("t", "q", "dq", "phi", "dphi", "tau_t", "tau_motor")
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


def series_fields(fields: Iterable[str]) -> list[str]:
    """The fields that go to ``/series/<field>``, in the given order."""
    return [f for f in fields if f not in JOINT_FIELDS and f not in WRENCH_TOPICS]


def frame_arrays(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translations [m] (..., 3) and unit quaternions wxyz (..., 4) of 4x4 poses (..., 4, 4)."""
    from viser.transforms import SO3

    poses = np.asarray(poses, float)
    return poses[..., :3, 3], SO3.from_matrix(poses[..., :3, :3]).wxyz


def nanoseconds(t: float) -> int:
    """Simulated time ``t`` [s] as the messages' log time [ns]."""
    return int(round(float(t) * 1e9))


def _schema(definition: dict):
    import foxglove

    return foxglove.Schema(name=definition["title"], encoding="jsonschema",
                           data=json.dumps(definition).encode())


def _units(name: str) -> dict[str, str]:
    """The field's unit and meaning from the tick-record schema, as channel metadata."""
    from app.runtime.record import FIELDS

    field = FIELDS.get(name)
    return {} if field is None else {"unit": field.unit, "description": field.description}


@dataclass
class TickChannels:
    """The channels of one source's fields in a ``foxglove.Context``.

    Each ``log_*`` method takes one tick: ``ns`` its log time
    (:func:`nanoseconds`) and ``row`` a mapping from field name to that
    tick's value. A channel nobody listens to (no MCAP writer, no subscribed
    client) builds no message.
    """

    tf: object
    joints: object
    motors: object | None
    wrenches: dict[str, object]
    series: dict[str, object]
    #: ``/tf``'s frames and the joint names of the arm (``frame_names``, ``joint_1 ..``).
    frames: tuple[str, ...] = field(default_factory=frame_names)
    joint_names: tuple[str, ...] = field(default_factory=lambda: load_robot().joint_names)

    @classmethod
    def open(cls, fields: Iterable[str], context, robot=DEFAULT_ROBOT) -> "TickChannels":
        """Create the channels of ``fields`` (a source's field names) of ``robot``'s
        record (``controller.robot``) in ``context``."""
        import foxglove
        from foxglove.channels import FrameTransformsChannel, JointStatesChannel

        fields = list(fields)
        wrench_schema, series_schema = _schema(WRENCH_SCHEMA), _schema(SERIES_SCHEMA)
        return cls(
            tf=FrameTransformsChannel("/tf", context=context),
            joints=JointStatesChannel("/joint_states", context=context),
            motors=JointStatesChannel("/motor_states", context=context) if "phi" in fields else None,
            wrenches={f: foxglove.Channel(topic, schema=wrench_schema, message_encoding="json",
                                          context=context)
                      for f, topic in WRENCH_TOPICS.items() if f in fields},
            series={f: foxglove.Channel(f"/series/{f}", schema=series_schema,
                                        message_encoding="json", context=context,
                                        metadata=_units(f))
                    for f in series_fields(fields)},
            frames=frame_names(robot), joint_names=load_robot(robot).joint_names,
        )

    def groups(self) -> dict[str, list]:
        """The channels by topic group: transforms, joints, wrenches, series."""
        return {"transforms": [self.tf],
                "joints": [self.joints] + ([self.motors] if self.motors is not None else []),
                "wrenches": list(self.wrenches.values()), "series": list(self.series.values())}

    def all(self) -> list:
        """Every channel, ``/tf`` first."""
        return [c for group in self.groups().values() for c in group]

    def topics(self) -> list[str]:
        return [c.topic() for c in self.all()]

    def close(self) -> None:
        for c in self.all():
            c.close()

    def log_transforms(self, ns: int, xyz: np.ndarray, wxyz: np.ndarray) -> None:
        """``/tf``: ``xyz`` (len(frames), 3) [m] and ``wxyz`` (len(frames), 4) in world."""
        if not self.tf.has_sinks():
            return
        from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Vector3

        stamp = _stamp(ns)
        self.tf.log(FrameTransforms(transforms=[
            FrameTransform(timestamp=stamp, parent_frame_id="world", child_frame_id=name,
                           translation=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                           rotation=Quaternion(w=float(r[0]), x=float(r[1]), y=float(r[2]),
                                               z=float(r[3])))
            for name, p, r in zip(self.frames, xyz, wxyz)]), log_time=ns)

    def log_joint_states(self, ns: int, row: Mapping[str, np.ndarray]) -> None:
        """``/joint_states`` (q, dq, tau_t) and ``/motor_states`` (phi, dphi, tau_motor)."""
        if self.joints.has_sinks():
            self.joints.log(_joint_states(ns, self.joint_names, row["q"], row.get("dq"),
                                          row.get("tau_t")), log_time=ns)
        if self.motors is not None and self.motors.has_sinks():
            self.motors.log(_joint_states(ns, self.joint_names, row["phi"], row.get("dphi"),
                                          row.get("tau_motor")), log_time=ns)

    def log_wrenches(self, ns: int, row: Mapping[str, np.ndarray]) -> None:
        """``/wrench/<name>``: force [N] and torque [N m] at {E}, world axes."""
        sec = None
        for field, channel in self.wrenches.items():
            if not channel.has_sinks():
                continue
            if sec is None:
                sec = {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
            w = row[field]
            channel.log({"timestamp": sec, "frame_id": "world", "point": "E",
                         "force": dict(zip("xyz", map(float, w[:3]))),
                         "torque": dict(zip("xyz", map(float, w[3:6])))}, log_time=ns)

    def log_series(self, ns: int, row: Mapping[str, np.ndarray]) -> None:
        """``/series/<field>``: a scalar as a number, a vector as a list."""
        for field, channel in self.series.items():
            if channel.has_sinks():
                value = np.asarray(row[field], float).ravel()
                channel.log({"value": float(value[0]) if value.size == 1 else value.tolist()},
                            log_time=ns)


def _stamp(ns: int):
    from foxglove.messages import Timestamp

    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _joint_states(ns: int, names, position, velocity, effort):
    from foxglove.messages import JointState, JointStates

    return JointStates(timestamp=_stamp(ns), joints=[
        JointState(name=name, position=float(position[i]),
                   velocity=None if velocity is None else float(velocity[i]),
                   effort=None if effort is None else float(effort[i]))
        for i, name in enumerate(names)])


__all__ = ["FRAMES", "JOINT_FIELDS", "frame_names", "SERIES_SCHEMA", "TickChannels", "WRENCH_SCHEMA",
           "WRENCH_TOPICS", "frame_arrays", "nanoseconds", "series_fields"]
