"""controller.bound_arrays: kernels called with their arrays bound once compute what the
plain kernels compute, on the same memory."""

import numpy as np
import pytest

from app.bench import human_push
from app.plant.kernels import read_sensors
from app.plant.sensor_models import realistic_readings
from app.simulation import Simulation, SimulationConfig
from controller.bound_arrays import ArrayTable, f8_2d
from controller.errors import InvalidParameter
from controller.vdc_kernels import _chain_step


def test_a_table_refuses_arrays_a_kernel_could_not_rebuild():
    with pytest.raises(InvalidParameter, match="C-contiguous"):
        ArrayTable(np.zeros((3, 4)).T)
    with pytest.raises(InvalidParameter, match="float64 or int64"):
        ArrayTable(np.zeros(3, dtype=np.float32))
    with pytest.raises(InvalidParameter, match="1 to 3 dimensions"):
        ArrayTable(np.zeros((2, 2, 2, 2)))
    table = ArrayTable(np.zeros((2, 3)))
    with pytest.raises(InvalidParameter, match="2-D float64"):
        table.rebind(0, np.zeros(6))


def test_a_bound_view_is_the_arrays_memory_and_follows_a_rebind():
    from numba import njit

    @njit
    def scale_rows(t, factor):
        a = f8_2d(t, 0)
        a *= factor
        return a.sum()

    a, b = np.arange(6.0).reshape(2, 3), np.ones((4, 2))
    table = ArrayTable(a)
    assert scale_rows(table.table, 2.0) == 30.0
    np.testing.assert_array_equal(a, 2.0 * np.arange(6.0).reshape(2, 3))
    table.rebind(0, b)
    assert scale_rows(table.table, 3.0) == 24.0
    np.testing.assert_array_equal(b, 3.0)
    np.testing.assert_array_equal(a, 2.0 * np.arange(6.0).reshape(2, 3))  # untouched


@pytest.fixture(scope="module")
def pushed_simulation():
    sim = Simulation(SimulationConfig())
    for k in range(1100):  # past the first block of noise and drift (1000 ticks)
        sim.step(human_push(k))
    return sim


def _copies(arrays):
    return [a.copy() if isinstance(a, np.ndarray) else a for a in arrays]


def test_the_plants_bound_sensor_kernels_write_what_the_plain_kernels_write(pushed_simulation):
    plant = pushed_simulation.plant
    sensors = plant.sensors
    plant._sense()  # the bound path: the buffer after both sensor kernels
    bound = plant._buf.copy()
    # The plain kernels on copies of the same inputs and state, from the same ideal sample.
    buf = np.zeros_like(plant._buf)
    buf[:] = bound  # inputs read from the buffer (human wrench, contact), then overwritten
    row = plant._tick % 1000
    obs = plant.obstacle
    read_sensors(plant._qpos, plant._qvel, plant._adr, plant._stiffness, plant._site_xpos,
                 plant._site_xmat, plant.tool_site_id, plant._jac, plant._noise_tau,
                 plant._noise_flange, plant._noise_tool, row, obs.enabled, obs.height,
                 obs.stiffness, obs.damping, obs.friction, plant._tool_offset, buf)
    state = _copies([sensors._joint_state, sensors._enc_prev, sensors._enc_filt,
                     sensors._ft_state, sensors._primed])
    realistic_readings(buf, *state, False, sensors._encoder_resolution,
                       sensors._velocity_alpha, sensors._torque_resolution,
                       sensors._drift_decay, sensors._drift_scale, sensors._drift, row,
                       *sensors._grip, *sensors._nominal, sensors._ft_resolution,
                       sensors._ft_alpha, sensors.dt, sensors._tool_offset,
                       np.zeros((11, 6)))
    np.testing.assert_array_equal(buf, bound)
    assert np.abs(bound).max() > 0.1  # a real sample, not an empty buffer


def test_the_controllers_bound_chain_step_computes_what_the_plain_kernel_computes(
        pushed_simulation):
    ctrl = pushed_simulation.controller
    ch = ctrl.chain
    meas = pushed_simulation.meas
    rows = _copies([ch._step_arrays[i] for i in range(len(ch._step_arrays))])
    # The plain kernel on copies: dq inserted at its place (after tool_U).
    assert _chain_step(*rows[:4], meas.dq, *rows[4:])
    ch.step_bound(meas.dq)
    for i, expected in enumerate(rows):
        np.testing.assert_array_equal(ch._step_arrays[i], expected, err_msg=f"row {i}")
    assert np.abs(ch.tau_required).max() > 0.1


def test_a_copied_table_binds_the_copied_arrays_not_the_originals():
    import copy
    import pickle

    a = np.arange(4.0)
    owner = {"a": a, "table": ArrayTable(a)}
    for clone in (copy.deepcopy(owner), pickle.loads(pickle.dumps(owner))):
        assert clone["table"].table[0, 0] == clone["a"].ctypes.data != a.ctypes.data
