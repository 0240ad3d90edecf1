"""Every option given to ``vdc-lab`` is honoured or refused, before or after the command."""

from __future__ import annotations

import os
import subprocess
import sys
import time
import urllib.request

import pytest

import app.cli._parser as cli_parser
from app.cli import build_parser, main
from app.cli_options import parse_command_line

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse(*argv: str):
    return parse_command_line(build_parser, list(argv))[1]


def refusal(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit) as exc:
        parse(*argv)
    assert exc.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ("--port", "8123", "replay", "LOG"),
    ("replay", "LOG", "--port", "8123"),
    ("--port", "8123", "replay", "LOG", "--port", "8123"),
    ("--port", "8123"),
    ("--port", "8123", "serve"),
    ("serve", "--port", "8123"),
])
def test_a_serving_option_before_or_after_the_command_is_the_commands_own(argv):
    args = parse(*argv)
    assert args.port == 8123
    assert args.command == ("replay" if "replay" in argv else "serve")


def test_every_serving_option_before_serve_is_honoured():
    args = parse("--host", "0.0.0.0", "--rendering", "compensated", "--force-source", "sensor",
                 "--token", "t" * 20, "--recordings", "/data/rec", "--no-realtime", "serve")
    assert (args.host, args.rendering, args.force_source, args.token, args.recordings,
            args.no_realtime) == ("0.0.0.0", "compensated", "sensor", "t" * 20, "/data/rec", True)
    assert parse("--token", "t" * 20, "replay", "LOG").token == "t" * 20


def test_an_option_shared_with_other_commands_goes_to_the_one_given():
    assert parse("--rendering", "compensated", "soak", "--minutes", "1").rendering == "compensated"
    assert parse("--rendering", "compensated", "experiment", "frf", "--out", "x").rendering == \
        "compensated"
    assert parse("--force-source", "sensor", "sweep", "envelope", "--out", "x").force_source == \
        "sensor"
    assert parse("--no-realtime", "bench", "--browser").no_realtime is True
    assert parse("--log-level", "DEBUG", "info").log_level == "DEBUG"  # global: every command


@pytest.mark.parametrize("argv, says", [
    (("--rendering", "compensated", "replay", "LOG"),
     "--rendering does not apply to 'vdc-lab replay' (it is an option of: experiment, push, serve, soak"),
    (("--port", "8123", "export", "LOG", "--mcap", "x"),
     "--port does not apply to 'vdc-lab export' (it is an option of: replay, serve)"),
    (("--host", "0.0.0.0", "experiment", "drag", "--out", "x"), "--host does not apply"),
    (("--no-realtime", "replay", "LOG"), "--no-realtime does not apply to 'vdc-lab replay'"),
    (("--token", "t" * 20, "info"), "--token does not apply to 'vdc-lab info'"),
    (("--force-source", "sensor", "sweep", "montecarlo", "drag", "--seeds", "2"),
     "--force-source does not apply to 'vdc-lab sweep montecarlo' (it is an option of: push, serve, "
     "sweep envelope)"),
    (("--port", "8123", "replay", "LOG", "--port", "9000"),
     "--port given twice with different values: 8123 before 'replay' and 9000 after it"),
    (("--force-source", "truth", "sweep", "envelope", "--out", "x"),
     "--force-source 'truth' does not apply to 'vdc-lab sweep envelope' (choose from observer, "
     "sensor)"),
    (("bench", "--seconds", "5"), "apply to 'bench --browser' or 'bench --foxglove' only"),
    (("--no-realtime", "bench"), "apply to 'bench --browser' or 'bench --foxglove' only"),
    (("bench", "--browser", "--ticks", "10"), "--ticks applies to 'bench' without --browser"),
])
def test_an_option_the_command_does_not_take_is_refused_naming_who_takes_it(argv, says, capsys):
    if argv[0] == "bench" or "bench" in argv:
        with pytest.raises(SystemExit) as exc:
            main(list(argv))
        assert exc.value.code == 2
        err = capsys.readouterr().err
    else:
        err = refusal(capsys, *argv)
    assert says in err


def test_the_foxglove_option_is_serves_own_before_or_after_and_refused_for_replay(capsys):
    assert parse("--foxglove", "8765").foxglove == 8765
    assert parse("--foxglove", "8765", "serve").foxglove == 8765
    assert parse("serve", "--foxglove", "9000").foxglove == 9000
    assert "--foxglove does not apply to 'vdc-lab replay' (it is an option of: bench, serve)" in \
        refusal(capsys, "--foxglove", "8765", "replay", "LOG")


def test_the_rule_covers_an_option_added_to_serving_later(monkeypatch, capsys):
    serve_args = cli_parser._add_serve_args

    def with_camera(p):
        serve_args(p)
        p.add_argument("--camera-fov", type=int, default=None)

    monkeypatch.setattr(cli_parser, "_add_serve_args", with_camera)
    assert parse("--camera-fov", "60").camera_fov == 60
    assert parse("--camera-fov", "60", "serve").camera_fov == 60
    assert "--camera-fov does not apply to 'vdc-lab replay' (it is an option of: serve)" in \
        refusal(capsys, "--camera-fov", "60", "replay", "LOG")


def test_the_real_command_serves_a_replay_on_the_port_given_before_replay(tmp_path):
    from app.runtime.loop import ControlLoop

    loop = ControlLoop()
    loop.run_ticks(50)
    log = tmp_path / "run.npz"
    log.write_bytes(loop.record(0.03))
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())",
         "--port", str(port), "replay", str(log)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = ""
        end = time.monotonic() + 300
        while "vdc-lab replay:" not in line and time.monotonic() < end and proc.poll() is None:
            line = proc.stdout.readline()
        assert line.strip() == f"vdc-lab replay: http://127.0.0.1:{port}", line
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=60) as page:
            assert page.status == 200  # loopback: no token
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_a_robot_a_command_cannot_run_is_refused_with_the_commands_that_can(capsys):
    assert main(["sweep", "montecarlo", "drag", "--seeds", "2", "--robot", "ur5"]) == 2
    err = capsys.readouterr().err
    assert "'vdc-lab sweep' runs the gen3 only (the Monte Carlo and throughput sweeps" in err
    assert ("the commands that run any arm are serve, soak, info, compare, identify, bench, "
            "experiment, sweep envelope") in err


def test_serve_takes_any_robot():
    assert parse("--robot", "ur5", "serve").robot == "ur5"
    assert parse("serve", "--robot", "fr3").robot == "fr3"


def test_a_report_of_one_arm_is_not_rebuilt_as_another_arms(capsys, tmp_path):
    (tmp_path / "drag").mkdir()
    (tmp_path / "drag" / "summary.json").write_text('{"experiment": "drag", "robot": "fr3"}')
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "report", "--out", str(tmp_path), "--robot", "ur5"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"the summaries under {str(tmp_path)!r} are of the fr3, not the ur5" in err
    assert not (tmp_path / "report.md").exists()


def test_robot_before_a_command_without_it_is_refused(capsys):
    assert "--robot does not apply to 'vdc-lab replay'" in refusal(capsys, "--robot", "fr3",
                                                                   "replay", "LOG")


def test_info_describes_the_robot_asked_for(capsys):
    assert main(["info", "--robot", "ur5"]) == 0
    out = capsys.readouterr().out
    assert "Universal Robots UR5" in out and "6 flexible joints" in out
