"""The dashboard's status line (app/dashboard/status.py)."""

from app.dashboard.status import status_markdown
from app.runtime import ControlLoop, LoopConfig
from app.simulation import SimulationConfig


def _snapshot(rendering: str, controller: str = "vdc"):
    loop = ControlLoop(LoopConfig(simulation=SimulationConfig(rendering=rendering,
                                                              controller=controller)))
    loop.run_ticks(20)
    return loop.snapshot()


def test_the_status_line_names_the_running_controller_and_its_rendering():
    compensated = _snapshot("compensated")
    assert compensated.rendering == "compensated"
    text = status_markdown(compensated, paused=False)
    assert "controller: **vdc** · rendering: **compensated**" in text
    rigid = _snapshot("paper", "vdc_rigid")
    assert "controller: **vdc_rigid** · rendering: **paper**" in status_markdown(rigid, paused=False)
