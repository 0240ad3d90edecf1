"""The constant push's statics study (``vdc-lab study statics``)."""

import pytest

from studies.statics_study import constant_push, statics_plant
from controller.errors import InvalidParameter


def _robot(robot: int, change: str = "default"):
    return statics_plant(robot, change)


def test_the_hunting_around_f_over_k_d_is_the_motors_static_friction():
    """Robot 1 pushed along x hunts around f / K_d (docs: 1 s means -8 to
    +7 % over 10-30 s, 0.15 Hz); without the motor-side Coulomb and Stribeck friction
    the same arm settles."""
    hunting = constant_push(_robot(1), 0, seconds=20.0)
    settled = constant_push(_robot(1, "no_motor_static_friction"), 0, seconds=20.0)
    print(f"\nrobot 1, x push: {hunting}\nwithout motor static friction: {settled}")
    spread = hunting["one_second_range"][1] - hunting["one_second_range"][0]
    assert spread > 0.05, hunting
    assert settled["one_second_range"][1] - settled["one_second_range"][0] < spread / 4, settled
    assert abs(settled["statics_error"]) < 0.02, settled


@pytest.mark.parametrize("window", [(2.0, 3.0), (1.0, 30.0), (29.0, 30.0)])
def test_a_window_that_does_not_follow_the_push_or_is_too_short_is_refused(window):
    settled_from, seconds = window
    with pytest.raises(InvalidParameter, match="window"):
        constant_push(_robot(0), 0, seconds=seconds, settled_from_s=settled_from)


@pytest.mark.parametrize("axis", [3, -1, 1.5])
def test_an_axis_other_than_x_y_or_z_is_refused_with_the_valid_ones(axis):
    with pytest.raises(InvalidParameter, match="0, 1 or 2"):
        constant_push(_robot(0), axis)
