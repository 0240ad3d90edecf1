"""The dashboard's status line (app/dashboard/status.py)."""

from app.dashboard.status import status_markdown
from app.runtime import ControlLoop, LoopConfig
from app.simulation import SimulationConfig


def _snapshot(rendering: str):
    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(rendering=rendering)))
    loop.run_ticks(20)
    return loop.snapshot()


def test_the_status_line_names_the_compensated_rendering_and_not_the_default_one():
    compensated = _snapshot("compensated")
    assert compensated.rendering == "compensated"
    assert "rendering: **compensated**" in status_markdown(compensated, paused=False)
    paper = _snapshot("paper")
    assert "rendering" not in status_markdown(paper, paused=False)
