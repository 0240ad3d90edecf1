"""The numbered scripts in examples/ run as a user runs them and show what their docstrings say.

Each runs in a subprocess with ``sys.executable``, shortened with ``--quick``,
writing into ``tmp_path``; its printed figures are checked against physics
(the desired admittance's own response, the force actually applied) and the
FRF experiment's 1 dB / 5 deg target, not against a previous run. Bad flags
and refused inputs are checked in this process (``parse_args``, ``main``),
which saves a start-up per case.
"""

import importlib.util
import re
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(script: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True,
                          text=True, timeout=300, cwd=EXAMPLES.parent)
    if check:
        assert done.returncode == 0, done.stderr[-3000:]
    return done


def _line(text: str, label: str) -> str:
    """What is printed after ``label:`` on its line."""
    return re.search(rf"^{re.escape(label)}:(.*)$", text, re.M).group(1)


def _vector(text: str, label: str) -> np.ndarray:
    """The numbers printed after ``label:`` on its line."""
    return np.array([float(v) for v in _line(text, label).split()])


def test_the_push_example_estimates_the_push_and_the_tool_yields_along_it():
    out = _run("01_closed_loop_push.py", "--quick").stdout
    true, estimate = _vector(out, "true force [N]"), _vector(out, "estimated force [N]")
    moved = _vector(out, "tool displacement [mm]")
    ideal = _vector(out, "admittance's own displacement along x [mm]")[0]
    np.testing.assert_allclose(true, [10.0, 0.0, 0.0], atol=1e-9)
    # The observer (K_I = 100 1/s) settles in a few tens of ms; what is left
    # after 0.5 s is the model's error (friction, inertia): within 15 % of 10 N.
    assert abs(estimate[0] - 10.0) < 1.5 and np.all(np.abs(estimate[1:]) < 1.0)
    # 10 N on M_d = 25 kg, D_d = 250 N s/m for 0.5 s moves x by ~16 mm; the
    # rendered admittance within 25 % of that, and little across the push.
    assert ideal == pytest.approx(10.0 / 250.0 * (0.5 - 0.1 * (1 - np.exp(-5.0))) * 1e3, rel=1e-3)
    assert moved[0] == pytest.approx(ideal, rel=0.25)
    assert np.all(np.abs(moved[1:]) < 0.2 * moved[0])


def test_the_step_example_plots_the_response_and_settles_at_f_over_k(tmp_path):
    png = tmp_path / "step.png"
    out = _run("02_custom_admittance_step.py", "--quick", "--out", str(png)).stdout
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    final = _vector(out, "final displacement [mm]")[0]
    # 10 N on K_d = 1000 N/m: 10 mm; critically damped (M = 10, D = 200), it
    # has settled to 0.05 % by 1 s. Observer-fed, the estimate's error of a few
    # per cent (see the push example) is the rendered offset: within 10 %.
    assert _vector(out, "F / K_d [mm]")[0] == pytest.approx(10.0)
    assert final == pytest.approx(10.0, rel=0.10)
    assert _vector(out, "rms difference from the desired response [mm]")[0] < 1.0


def test_the_frf_example_renders_the_desired_admittance_at_its_lowest_line(tmp_path):
    png = tmp_path / "frf.png"
    out = _run("03_frequency_response.py", "--quick", "--out", str(png)).stdout
    assert png.stat().st_size > 10_000
    # The stiff set in x, observer-fed, lines every 0.5 Hz. Against the 1 dB /
    # 5 deg target of the FRF experiment: both renderings meet it in magnitude
    # at the lowest line (there the spring K_d dominates); the compensated one
    # in phase too, and on every line up to at least 1 Hz.
    for rendering in ("paper", "compensated"):
        assert _vector(out, f"{rendering}: lowest line [Hz]")[0] == pytest.approx(0.5)
        db, deg = _vector(out, f"{rendering}: error at the lowest line [dB, deg]")
        assert abs(db) < 1.0
    assert abs(deg) < 5.0
    assert _vector(out, "compensated: within 1 dB and 5 deg up to [Hz]")[0] >= 1.0


def _ctrl_c_as_in_a_terminal():
    # An xdist worker ignores SIGINT and a child inherits an ignored signal, so
    # Python in the child would never raise KeyboardInterrupt: give it the
    # default disposition a shell gives it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_the_replay_example_reads_back_every_sample_it_recorded_and_serves_them(tmp_path):
    with subprocess.Popen([sys.executable, str(EXAMPLES / "04_replay_log.py"), "--quick",
                           "--out", str(tmp_path), "--serve", "--port", "0", "--open-seconds", "600"],
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                          cwd=EXAMPLES.parent, preexec_fn=_ctrl_c_as_in_a_terminal) as proc:
        lines = []
        for line in proc.stdout:  # until the replay prints its address (or the script ends)
            lines.append(line)
            if line.startswith("vdc-lab replay: "):
                break
        out = "".join(lines)
        assert lines and lines[-1].startswith("vdc-lab replay: "), out
        with urllib.request.urlopen(lines[-1].split(": ", 1)[1].strip(), timeout=60) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
        proc.send_signal(signal.SIGINT)  # Ctrl-C: the replay stops its server and returns 0
        # Well before --open-seconds, so that only the Ctrl-C can have ended it (a loaded
        # machine took more than 60 s to shut the server down).
        assert proc.wait(timeout=240) == 0
    with np.load(tmp_path / "log.npz") as written:
        rows = {name: len(written[name]) for name in written.files}
    # 1 s of 1 ms ticks, every field one row per tick, all of them read back.
    assert set(rows.values()) == {1000}
    assert _vector(out, "samples")[0] == 1000
    assert _line(out, "fields").split() == sorted(rows)
    assert (tmp_path / "log.png").stat().st_size > 10_000
    # The replay poses the arm from the logged q: its {E} is the logged tool
    # position to the encoders' resolution (micrometres at the tool).
    assert _vector(out, "tool posed from q vs logged x at the end [mm]")[0] < 0.05
    peak = _vector(out, "largest tool displacement [mm]")
    assert peak[0] > 2.0 and np.all(peak[1:] < 0.3 * peak[0])  # out along the push, x


def test_the_replay_example_refuses_a_file_that_is_not_a_log(tmp_path, capsys):
    bad = tmp_path / "notes.npz"
    bad.write_text("not a log")
    with pytest.raises(SystemExit, match="refused: log notes.npz is not a readable .npz"):
        _module("04_replay_log.py").main(["--log", str(bad), "--out", str(tmp_path)])


def _module(script: str):
    """The example as a module (its flags are checked in this process: no start-up per case)."""
    spec = importlib.util.spec_from_file_location(script[:-3], EXAMPLES / script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_step_example_reports_an_admittance_the_envelope_refuses(tmp_path):
    png = tmp_path / "x.png"
    with pytest.raises(SystemExit, match="refused: D_d"):
        _module("02_custom_admittance_step.py").main(
            ["--quick", "--damping", "5", "--mass", "0.5", "--out", str(png)])
    assert not png.exists()


@pytest.mark.parametrize("script, args, message", [
    ("01_closed_loop_push.py", ["--force", "100"], "--force must satisfy"),
    ("01_closed_loop_push.py", ["--axis", "w"], "--axis: invalid choice"),
    ("02_custom_admittance_step.py", ["--damping", "-1"], "D_d must be > 0"),
    ("02_custom_admittance_step.py", ["--stiffness", "0"], "--stiffness must be > 0"),
    ("03_frequency_response.py", ["--periods", "2"], "--periods must be 3-10"),
    ("03_frequency_response.py", ["--period", "2.0005"], "whole number of ms"),
    ("03_frequency_response.py", ["--rendering", "vendor"], "--rendering: invalid choice"),
    ("04_replay_log.py", ["--seconds", "0.1"], "--seconds must be within 1-20 s"),
    ("04_replay_log.py", ["--port", "70000"], "--port must be 0-65535"),
])
def test_an_example_given_a_bad_flag_exits_with_a_message_naming_it(script, args, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        _module(script).parse_args(args)
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err
