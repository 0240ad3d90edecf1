"""Synthetic n-link chains of Gen3-like links, to measure how VDC scales with n.

The paper claims a cost linear in the number of links; ``vdc-lab bench``
times one tick on chains of 7, 14, 28 and 56 links with
``synthetic_chain_benchmark``.
"""

from __future__ import annotations

import time

import numpy as np

from .errors import InvalidParameter
from .model import ArmModel
from .vdc import VdcChain, _arm_placements


def synthetic_chain(n: int, arm: ArmModel) -> tuple[VdcChain, np.ndarray, np.ndarray]:
    """A chain of ``n`` Gen3-like links (the 7 Gen3 links repeated) and its parameters."""
    if n < 1:
        raise InvalidParameter(f"n must be >= 1, got {n}")
    rp, pp, flange, tool = _arm_placements(arm)
    idx = [i % rp.shape[0] for i in range(n)]
    chain = VdcChain(rp[idx], pp[idx], flange, tool)
    theta = np.stack([arm.links[i].theta() for i in idx])
    return chain, theta, arm.obj.theta()


def synthetic_chain_benchmark(n: int, ticks: int = 1000, seed: int = 0) -> float:
    """Median wall time [s] of one VDC tick (kinematics with the Jacobian of
    eq. 3, both recursions, regressors and the projection update) on a
    synthetic ``n``-link chain; the median keeps other processes' load out."""
    from .adaptation import project_step
    from .model import nominal_arm_model

    if ticks < 1:
        raise InvalidParameter(f"ticks must be >= 1, got {ticks}")
    chain, theta, theta_obj = synthetic_chain(n, nominal_arm_model())
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1.0, 1.0, (16, 4, n))
    k_links = np.full((n, 6), 10.0)
    k_obj = np.full(6, 10.0)
    zero6 = np.zeros(6)
    th = np.vstack([theta, theta_obj])
    th_links, th_obj = th[:n], th[n]
    lower, upper = th - 0.5 * np.abs(th) - 1e-3, th + 0.5 * np.abs(th) + 1e-3
    rho = np.full_like(th, 1e-3)
    times = np.empty(ticks)
    clock = time.perf_counter
    for k in range(ticks):
        q, dq, dq_r, ddq_r = states[k % 16]
        t0 = clock()
        chain.kinematics(q)
        chain.forward(dq, ddq_r, dq_r, ddq_r)
        chain.backward(th_links, th_obj, k_links, k_obj, zero6, zero6)
        project_step(th, chain.s, rho, lower, upper, 1e-3, th)
        times[k] = clock() - t0
    return float(np.median(times))


__all__ = ["synthetic_chain", "synthetic_chain_benchmark"]
