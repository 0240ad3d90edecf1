"""Export a recorded run to MCAP with Foxglove schemas (``vdc-lab export LOG --mcap OUT``).

Contract: one message per exported tick (every ``every``-th tick of the
log) on each topic of the log's fields (``app.foxglove_topics``: ``/tf``
with the links as ``recording.ArmKinematics`` places them at the logged q,
``/joint_states``, ``/motor_states``, ``/wrench/<name>``, ``/series/<field>``),
stamped with the log's time ``t``; the metadata record ``vdc-lab`` names
the arm (``robot``) and the control laws that ran (``controllers``). The
file opens in Foxglove (3D panel on ``/tf``, Plot panel on the rest).
"""

from __future__ import annotations

import io
import os

import numpy as np

from controller.errors import InvalidParameter
from controller.validation import whole_number

from app.foxglove_topics import (FRAMES, SERIES_SCHEMA, WRENCH_SCHEMA, WRENCH_TOPICS, TickChannels,
                                 frame_arrays, nanoseconds)
from app.runtime.recording import ArmKinematics, RunLog, load_log


def export_mcap(run: RunLog, out, *, every: int = 1, overwrite: bool = False) -> dict[str, int]:
    """Write ``run`` to ``out`` (a path or a binary file object); returns messages per topic.

    Args:
        every: export every ``every``-th tick (1: all).
        overwrite: replace an existing file at ``out``.
    """
    import foxglove

    every = whole_number(every, "every", 1, 1_000_000)
    if isinstance(out, (str, os.PathLike)) and os.path.exists(out) and not overwrite:
        raise InvalidParameter(f"{out} exists; choose another name or pass overwrite")
    kinematics = ArmKinematics(run.robot)
    rows = np.arange(0, len(run), every)
    columns = {f: np.asarray(v, float).reshape(len(run), -1)[rows] for f, v in run.fields.items()}
    poses = np.zeros((len(rows), kinematics.robot.n_joints + 2, 4, 4))
    for k, qk in enumerate(columns["q"]):
        links, tool = kinematics.poses(qk)
        poses[k, :-1], poses[k, -1] = links, tool
    xyz, wxyz = frame_arrays(poses)
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(out, allow_overwrite=overwrite, context=ctx)
    try:
        channels = TickChannels.open(run.fields, ctx,
                                     robot=kinematics.robot)
        # The arm the log was made on, and which control law(s) ran, in order.
        metadata = {"robot": run.robot}
        if run.controller_names:
            metadata["controllers"] = ",".join(run.controller_names)
        writer.write_metadata("vdc-lab", metadata)
        for k in range(len(rows)):
            ns = nanoseconds(columns["t"][k, 0])
            row = {f: v[k] for f, v in columns.items()}
            channels.log_transforms(ns, xyz[k], wxyz[k])
            channels.log_joint_states(ns, row)
            channels.log_wrenches(ns, row)
            channels.log_series(ns, row)
    finally:
        writer.close()
    return {topic: len(rows) for topic in channels.topics()}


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
