"""The whole controller on the MuJoCo plant in repeated contact (section 5.3).

The friction adaptation of eq. (41) alone drifts in contact (the environment,
not friction, holds the joints back) and from the 3rd contact on the arm
chatters at 20-80 Hz; the sigma-modification (``AdaptationRates.leakage_a``) keeps it
bounded.  The reference is the physics: the true contact force of the plant.
"""

import numpy as np
import pytest
from scipy import signal

from app.experiments.contact import OBSTACLE_DEPTH, contact_intervals
from app.plant import load_default_plant_parameters
from app.simulation import Simulation, SimulationConfig, section53_admittance


def _section53_run(seconds, source="observer"):
    sim = Simulation(SimulationConfig(plant=load_default_plant_parameters().with_seed(0),
                                      admittance=section53_admittance(), force_source=source,
                                      scenario="trajectory"))
    sim.plant.set_obstacle(enabled=True, height=sim.x_home[2] - OBSTACLE_DEPTH)
    c = sim.controller
    fz, contact, theta_a = [], [], []
    for _ in range(int(seconds / 1e-3)):
        meas = sim.step()
        fz.append(meas.f_ext_true[2])
        contact.append(meas.in_contact)
        theta_a.append(c.theta_a_hat.copy())
    return sim, np.array(fz), np.array(contact), np.array(theta_a)


def band_rms_per_contact(fz, contact, dt=1e-3, band=(20.0, 80.0)):
    """RMS [N] of the zero-phase band-passed force over each contact interval."""
    sos = signal.butter(4, band, btype="band", fs=1.0 / dt, output="sos")
    fb = signal.sosfiltfilt(sos, fz)
    return [float(np.sqrt(np.mean(fb[a:b] ** 2)))
            for a, b in contact_intervals(contact) if b - a > 50]


def test_band_rms_separates_a_limit_cycle_from_a_decaying_ring():
    t = np.arange(0, 2.0, 1e-3)
    contact = (t > 0.5) & (t < 1.5)
    ring = 30.0 + 5.0 * np.exp(-(t - 0.5).clip(0) / 0.01) * np.sin(2 * np.pi * 40 * t) * contact
    cycle = 30.0 + 2.0 * np.sin(2 * np.pi * 40 * t) * contact
    assert band_rms_per_contact(ring, contact)[0] < 0.5
    assert band_rms_per_contact(cycle, contact)[0] == pytest.approx(2.0 / np.sqrt(2), rel=0.05)


def test_four_observer_fed_contacts_stay_free_of_chatter_and_friction_off_its_bound():
    sim, fz, contact, theta_a = _section53_run(20.0)
    rms = band_rms_per_contact(fz, contact)
    print("\n20-80 Hz band RMS per contact [N]:", np.round(rms, 2))
    assert len(rms) == 4
    assert max(rms) < 0.5  # without the leakage: 0.35, 0.36, 1.76, 5.4 N
    assert rms[-1] < 1.5 * rms[0]  # no growth from contact to contact
    upper = sim.controller.joints.theta_a_bounds.upper
    # The adapted Coulomb friction stays well below its bound (eq. 41 alone: 3.6 N m at 10 s).
    assert np.all(theta_a[:, :, 1] < 0.6 * upper[:, 1])
    assert sim.controller.parameters_within_bounds()
