"""The README's front door: its Python example runs as printed, and does what it says."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parent.parent / "README.md"


def _library_example() -> str:
    text = README.read_text()
    section = text[text.index("## Using the library from Python"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_library_example_runs_and_a_10_n_push_moves_the_tool_along_x():
    scope: dict = {}
    exec(compile(_library_example(), "README.md", "exec"), scope)
    moved = scope["meas"].tool_position - scope["x_d"]
    # 10 N on an admittance of D_d = 250 N s/m for 1 s: about 4 cm along x,
    # less while the mass M_d = 25 kg gets going; y and z stay put.
    assert 0.02 < moved[0] < 0.045
    assert np.all(np.abs(moved[1:]) < 0.005)
