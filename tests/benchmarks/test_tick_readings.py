"""benchmarks.tick_readings: a saved run compares equal to itself, and a change beyond the
plant tests' tolerance is caught."""

import numpy as np

from benchmarks import tick_readings


def test_a_run_compares_within_tolerance_with_its_own_saved_readings(tmp_path, capsys):
    path = tmp_path / "readings.npz"
    assert tick_readings.main(["--ticks", "20", "--save", str(path)]) == 0
    assert tick_readings.main(["--ticks", "20", "--against", str(path)]) == 0
    assert "worst ratio to the tolerance: 0 (within)" in capsys.readouterr().out


def test_a_reading_moved_beyond_one_part_in_1e12_is_reported():
    before = {"q": np.array([[1.0, -2.0]]), "tau_t": np.array([[30.0, 0.0]])}
    now = {"q": np.array([[1.0 + 1e-9, -2.0]]), "tau_t": np.array([[30.0, 1e-13]])}
    result = tick_readings.compare(now, before)
    assert result["q"][1] > 1.0  # 1e-9 rad against 1e-12 * 1 + 1e-11 * 2
    assert result["tau_t"][1] < 1.0  # 1e-13 N m against 1e-11 * 30
