"""The nearest admissible envelope node, with and without a margin, on the committed envelope."""

from __future__ import annotations

import numpy as np
import pytest

from app.envelope_assets import measured_envelope
from app.simulation import section53_admittance
from controller.envelope_retreat import nearest_admissible, retreat_description
from controller.errors import InvalidParameter


def z_point(M, D, K):
    base = section53_admittance()
    m, d, k = (np.array(v, float) for v in (base.M_d, base.D_d, base.K_d))
    m[2], d[2], k[2] = M, D, K
    return base.replace(M_d=m, D_d=d, K_d=k)


def z_index(envelope, params):
    """The z grid node (D_d, Lambda_b, Lambda_a indices) ``params`` sits on."""
    z = envelope.axes["z"]
    ratios = z.ratios(params)
    return tuple(int(np.flatnonzero(np.isclose(g, x))[0])
                 for g, x in zip((z.D_d, z.Lambda_b, z.Lambda_a), ratios))


def stable_up_to(envelope, idx, up_to):
    z = envelope.axes["z"]
    use = z.stiffness <= up_to
    return bool(np.all(z.verdict[use][(slice(None), *idx)] == "stable"))


def test_with_a_margin_every_grid_neighbour_of_the_chosen_node_was_stable_too():
    envelope = measured_envelope()
    unstable = z_point(80.0, 200.0, 0.0)
    k = envelope.design_stiffness
    plain = nearest_admissible(envelope, unstable, k)
    inside = nearest_admissible(envelope, unstable, k, margin=1)
    assert retreat_description(unstable, plain) == "z M/D/K 80/200/0 -> 40/200/0"
    assert retreat_description(unstable, inside) == "z M/D/K 80/200/0 -> 20/200/0"
    shape = envelope.axes["z"].verdict.shape[1:]
    for target, wants_margin in ((plain, False), (inside, True)):
        idx = z_index(envelope, target)
        assert stable_up_to(envelope, idx, k)
        neighbours = []
        for axis in range(3):
            for step in (-1, 1):
                n = list(idx)
                n[axis] += step
                if 0 <= n[axis] < shape[axis]:
                    neighbours.append(stable_up_to(envelope, tuple(n), k))
        assert all(neighbours) == wants_margin, (idx, neighbours)


@pytest.mark.parametrize("margin", [-1, 1.5, True, "one"])
def test_a_bad_margin_is_refused(margin):
    with pytest.raises(InvalidParameter, match="margin"):
        nearest_admissible(measured_envelope(), z_point(80.0, 200.0, 0.0), margin=margin)
