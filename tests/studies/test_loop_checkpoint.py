"""``studies.loop_checkpoint``: a copied loop runs on exactly as the original does."""

from __future__ import annotations

import numpy as np

from app.runtime import ControlLoop
from studies.loop_checkpoint import clone


def _arrays_by_path(root) -> dict[str, np.ndarray]:
    """Every NumPy array reachable from ``root`` through attributes, dict values and
    list/tuple items, by its path from ``root`` (the first path found)."""
    out, seen, stack = {}, set(), [("", root)]
    while stack:
        path, o = stack.pop()
        if id(o) in seen or isinstance(o, (str, bytes, int, float, type, type(None))):
            continue
        seen.add(id(o))
        if isinstance(o, np.ndarray):
            out[path] = o
        elif isinstance(o, dict):
            stack += [(f"{path}[{k!r}]", v) for k, v in o.items()]
        elif isinstance(o, (list, tuple)):
            stack += [(f"{path}[{i}]", v) for i, v in enumerate(o)]
        else:
            names = list(getattr(o, "__dict__", {}))
            names += [n for c in type(o).__mro__ for n in getattr(c, "__slots__", ())
                      if isinstance(n, str) and hasattr(o, n)]
            stack += [(f"{path}.{n}", getattr(o, n)) for n in names]
    return out


def _drag_and_run(loop: ControlLoop) -> tuple[np.ndarray, ...]:
    loop.set_drag_target(loop.snapshot().tool_position + np.array([0.05, 0.0, 0.0]))
    loop.run_ticks(400)
    s = loop.snapshot()
    return s.q.copy(), np.asarray(s.kf_hat).copy(), s.tool_position.copy(), loop.sim.tau.copy()


def test_a_copied_loop_runs_on_like_the_original_and_apart_from_it():
    loop = ControlLoop()
    loop.run_ticks(100)
    copied = clone(loop)
    # A read-only array stays read-only: numba compiles a kernel again for a
    # writeable argument where it was read-only.
    frozen = [p for p, a in _arrays_by_path(loop).items() if not a.flags.writeable]
    copies = _arrays_by_path(copied)
    assert len(frozen) > 50 and [p for p in frozen if copies[p].flags.writeable] == []
    after_copy = _drag_and_run(copied)
    after_original = _drag_and_run(loop)
    # The same ticks from the same state give the same state (one process, one machine):
    # the views into MuJoCo's memory and into the kernels' blocks were made again.
    for a, b in zip(after_copy, after_original):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(after_original[2] - loop.sim.x_home) > 0.005  # the drag moved it
    # Apart: running the original on did not move the copy.
    np.testing.assert_allclose(copied.snapshot().q, after_copy[0])
    assert copied.sim.plant.data is not loop.sim.plant.data
