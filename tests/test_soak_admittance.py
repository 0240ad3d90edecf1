"""The soak's random admittances: z as drawn, x and y inside the measured x/y envelope."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controller.admittance import AdmittanceParameters
from controller.envelope import AdmittanceEnvelope
from controller.errors import InvalidParameter

from app import soak_admittance
from app.soak_admittance import (D_D_RANGE, K_D_CHOICES, LAMBDA_B_RANGE, random_admittance,
                                 xy_envelope)


def _raw_draws(n: int) -> list[AdmittanceParameters]:
    rng = np.random.default_rng(1)
    out = []
    for _ in range(n):
        d = rng.uniform(*D_D_RANGE, 3)
        out.append(AdmittanceParameters(M_d=d * rng.uniform(*LAMBDA_B_RANGE, 3), D_d=d,
                                        K_d=np.full(3, rng.choice(K_D_CHOICES))))
    return out


def test_the_x_y_envelope_covers_x_and_y_and_refuses_part_of_the_drawn_ranges():
    envelope = xy_envelope()
    assert envelope.covers == ("x", "y")
    refused = sum(not envelope.verdict(p).accepted for p in _raw_draws(300))
    # Else keeping the draws inside it would change nothing and the tests below prove nothing.
    assert refused > 0


def test_every_drawn_x_and_y_lies_where_the_sweep_found_every_node_around_it_stable():
    envelope = xy_envelope()
    rng = np.random.default_rng(0)
    draws = [random_admittance(rng) for _ in range(300)]
    for p in draws:
        for axis in ("x", "y"):
            env = envelope.axes[axis]
            i = "xyz".index(axis)
            point = (p.D_d[i], p.Lambda_b[i], p.Lambda_a[i])
            # Every grid node bracketing the value, looked up in the sweep's verdicts directly.
            nodes = [np.flatnonzero((g <= x * (1 + 1e-9)))[-1:].tolist()
                     + np.flatnonzero(g >= x * (1 - 1e-9))[:1].tolist()
                     for g, x in zip((env.D_d, env.Lambda_b, env.Lambda_a), point)]
            for a in nodes[0]:
                for b in nodes[1]:
                    for c in nodes[2]:
                        assert env.verdict[0, a, b, c] == "stable", (axis, point)
    # z is drawn over its whole range (the controller's own envelope judges it).
    z_damping = np.array([p.D_d[2] for p in draws])
    assert z_damping.min() < D_D_RANGE[0] + 30 and z_damping.max() > D_D_RANGE[1] - 30


def test_the_same_seed_draws_the_same_admittances():
    a = [random_admittance(np.random.default_rng(3)) for _ in range(2)]
    assert np.array_equal(a[0].M_d, a[1].M_d) and np.array_equal(a[0].D_d, a[1].D_d)


def test_an_envelope_that_accepts_nothing_drawn_is_a_clear_error(monkeypatch):
    refusing = xy_envelope().axes["x"]
    verdict = np.full_like(refusing.verdict, "limit_cycle")
    axes = {"x": dataclasses.replace(refusing, verdict=verdict),
            "y": xy_envelope().axes["y"]}
    monkeypatch.setattr(soak_admittance, "xy_envelope",
                        lambda: AdmittanceEnvelope(axes, xy_envelope().design_stiffness))
    with pytest.raises(InvalidParameter, match="no x/y admittance drawn"):
        random_admittance(np.random.default_rng(0))
