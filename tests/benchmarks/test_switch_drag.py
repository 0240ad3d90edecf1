import numpy as np
import pytest

from benchmarks.switch_drag import LEAD, TRAVEL, line_fit_figures, topped_up_target


def test_the_mouse_tops_the_gizmo_up_once_the_tool_has_caught_up_half_the_lead():
    assert topped_up_target(0.5 + 0.6 * LEAD, 0.5, 0.4, 1) == (0.5 + 0.6 * LEAD, 1)  # still ahead: no move
    assert topped_up_target(0.5 + 0.4 * LEAD, 0.5, 0.4, 1) == (pytest.approx(0.5 + LEAD), 1)
    assert topped_up_target(0.5 - 0.4 * LEAD, 0.5, 0.6, -1) == (pytest.approx(0.5 - LEAD), -1)


def test_the_drag_turns_back_beyond_its_travel_from_the_start():
    tool = 0.4 + TRAVEL + 0.01
    assert topped_up_target(tool + LEAD, tool, 0.4, 1) == (pytest.approx(tool - LEAD), -1)
    assert topped_up_target(tool - LEAD, tool, 0.4, -1) == (tool - LEAD, -1)  # already on the way back


def test_a_path_that_keeps_its_line_has_no_motion_and_its_speed_is_the_lines():
    t = np.arange(0.0, 0.4, 1e-3)
    v = np.array([0.003, -0.004, 0.012])
    x = np.array([0.4, 0.0, 0.3]) + np.outer(t, v)
    speed, motion = line_fit_figures(t, x, 200)
    assert speed == pytest.approx(np.linalg.norm(v)) and motion < 1e-12


def test_a_tool_that_stops_at_the_switch_tick_is_the_lines_distance_away_a_tenth_of_a_second_later():
    t = np.arange(0.0, 0.4, 1e-3)
    x = np.zeros((len(t), 3))
    x[:, 2] = 0.02 * np.minimum(t, t[200])  # 20 mm/s up, then still from tick 200 on
    speed, motion = line_fit_figures(t, x, 200)
    assert speed == pytest.approx(0.02) and motion == pytest.approx(0.02 * 0.1, rel=1e-6)
