"""``benchmarks.substeps`` and its plant setting: the setting reaches the plant it names and
no other, and a moved reading is measured in its own units."""

import mujoco
import numpy as np
import pytest

from app.plant import Gen3Plant
from benchmarks import plant_setting, substeps


def test_the_plugin_puts_the_setting_into_every_plant_built_after_it_and_the_default_stays(monkeypatch):
    default = Gen3Plant()
    assert (default._substeps, default.model.opt.integrator) == (10, mujoco.mjtIntegrator.mjINT_EULER)
    monkeypatch.setattr(Gen3Plant, "__init__", Gen3Plant.__init__)  # restored afterwards
    plant_setting.patch_plant(5, "RK4")
    patched = Gen3Plant()
    assert patched._substeps == 5 and patched.model.opt.timestep == pytest.approx(2e-4)
    assert patched.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    # One tick is still 1 ms of simulated time.
    patched.step(patched.gravity_torque())
    assert patched.data.time == pytest.approx(1e-3)


def test_the_benchmarks_simulation_runs_the_setting_and_its_tare_with_it():
    sim = plant_setting.simulation(4, "implicitfast")
    assert sim.plant._substeps == 4
    assert sim.plant.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert sim.plant.omega_max * sim.plant.model.opt.timestep < 2.0


@pytest.mark.parametrize("text", ["5", "five,Euler", "5,euler", "5,RK45"])
def test_a_malformed_setting_is_refused_with_the_valid_integrators(text):
    with pytest.raises(ValueError, match="Euler, implicitfast, implicit, RK4"):
        plant_setting.parse(text)


def test_differences_are_in_the_readings_own_units_and_relative_to_the_tolerance():
    reference = {"q": np.array([[1.0, -2.0]]), "tau_t": np.array([[30.0, 0.0]])}
    run = {"q": np.array([[1.0 + 1e-6, -2.0]]), "tau_t": np.array([[30.0, 0.0]])}
    d = substeps.differences(run, reference)
    assert d["fields"]["q"]["max_abs"] == pytest.approx(1e-6, rel=1e-9)
    assert d["fields"]["tau_t"]["max_abs"] == 0.0
    # 1e-6 rad against 1e-12 * 1 + 1e-11 * 2 rad.
    assert d["worst_ratio"] == pytest.approx(1e-6 / (1e-12 + 2e-11), rel=1e-6)


def test_every_setting_is_measured_and_the_shipped_one_is_among_them():
    names = [substeps.label(s) for s in substeps.settings()]
    assert substeps.label(substeps.SHIPPED) in names
    assert len(set(names)) == len(substeps.SUBSTEPS) * len(substeps.INTEGRATORS)



def test_a_recorded_tick_replayed_lands_where_the_closed_loops_step_did(tmp_path):
    import functools

    substeps.readings((4, "RK4"), substeps.WARM_UP + 3, 2, str(tmp_path))
    step, ticks = substeps._replay(str(tmp_path), (4, "RK4"))
    assert ticks == 2
    functools.reduce(step, range(ticks), None)  # SystemExit if a replayed step differs
    # A replay from another state does not land there.
    with np.load(tmp_path / "4 x RK4.npz") as saved:
        rows = dict(saved)
    rows["qvel"][1] += 1e-3
    np.savez(tmp_path / "4 x RK4.npz", **rows)
    step, _ = substeps._replay(str(tmp_path), (4, "RK4"))
    with pytest.raises(SystemExit, match="replayed tick 1"):
        functools.reduce(step, range(2), None)
