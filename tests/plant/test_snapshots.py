"""The plant's Measurements: refilled in place only when nothing can see them, and then
with exactly what a new one would hold."""

from __future__ import annotations

import dataclasses

import numpy as np

from app.plant import Gen3Plant
from app.plant import snapshots

PUSH = np.array([6.0, -4.0, 3.0, 0.2, 0.0, 0.1])


def _fields(meas) -> dict:
    return {f.name: np.copy(getattr(meas, f.name)) for f in dataclasses.fields(meas)}


def test_a_measurement_or_any_of_its_arrays_still_held_is_never_changed_by_later_ticks():
    plant = Gen3Plant()
    tau = plant.gravity_torque()
    held = plant.step(tau, PUSH)                 # the Measurement itself
    q_only = plant.step(tau + 0.3, PUSH).q        # one of its arrays
    row = plant.step(tau - 0.3, PUSH).tool_rotation[1]  # a view of one of its arrays
    replaced = dataclasses.replace(plant.step(tau, PUSH), q=np.zeros(7))  # shares the rest
    saved = _fields(held), q_only.copy(), row.copy(), _fields(replaced)
    for k in range(3 * snapshots.POOL_SIZE):
        plant.step(tau + 0.1 * k, -PUSH)
    for name, value in saved[0].items():
        np.testing.assert_array_equal(getattr(held, name), value)
    np.testing.assert_array_equal(q_only, saved[1])
    np.testing.assert_array_equal(row, saved[2])
    for name, value in saved[3].items():
        np.testing.assert_array_equal(getattr(replaced, name), value)


def test_a_measurement_nothing_holds_is_refilled_with_what_a_new_one_would_hold(monkeypatch):
    made = []
    make = snapshots.measurement_from_buffer

    def counted(*args):
        made.append(1)
        return make(*args)

    monkeypatch.setattr(snapshots, "measurement_from_buffer", counted)

    def run(keep: bool) -> list:
        plant = Gen3Plant()
        tau = plant.gravity_torque()
        kept, out = [], []
        for k in range(60):
            meas = plant.step(tau + 0.05 * k, PUSH * np.sin(k / 9.0))
            out.append(_fields(meas))
            if keep:
                kept.append(meas)
        return out

    fresh = run(keep=True)   # every tick's Measurement held: each one new
    # reset's (which nothing keeps) is refilled by the third tick; the other 59 are new.
    assert len(made) == 60
    made.clear()
    refilled = run(keep=False)
    assert len(made) <= snapshots.POOL_SIZE + 1
    for a, b in zip(fresh, refilled):
        assert a.keys() == b.keys()
        for name in a:
            np.testing.assert_array_equal(b[name], a[name], err_msg=name)
