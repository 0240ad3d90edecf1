import pytest

from app.choices import DEFAULT_OBSERVER_RECIPE, OBSERVER_RECIPES
from app.cli import build_parser, main

#: The recipe a user has to ask for.
OTHER_RECIPE = next(r for r in OBSERVER_RECIPES if r != DEFAULT_OBSERVER_RECIPE)


def test_defaults_bind_the_dashboard_to_this_machine_only():
    args = build_parser().parse_args([])
    assert args.command is None
    assert args.host == "127.0.0.1"
    assert args.port == 8080


@pytest.mark.parametrize(
    "argv",
    [
        ["--port", "70000"],
        ["--port", "abc"],
        ["experiment", "estimation"],  # --out is required
        ["experiment", "teleport", "--out", "x"],
        ["experiment", "drag", "--out", "x", "--seed", "-1"],
        ["experiment", "drag", "--out", "x", "--time-scale", "nan"],
        ["soak", "--minutes", "0"],
        ["soak", "--minutes", "inf"],
        ["--force-source", "gravity"],
        ["serve", "--force-source", ""],
        ["study", "rendering", "--out", "x", "--only", "weather"],
        ["study", "robustness", "--out", "x", "--only", "observer_friction,weather"],
        ["study", "statics", "--out", "x", "--only", "robots,weather"],
        ["--controller", "pid"],
        ["experiment", "estimation", "--out", "x", "--controller", "vdc_rigid"],
        ["experiment", "estimation", "--out", "x", "--observer-recipe", "vendor"],
        ["soak", "--minutes", "1", "--observer-recipe", "vendor"],
        ["experiment", "frf", "--out", "x", "--observer-recipe", OTHER_RECIPE],
        ["experiment", "estimation6", "--out", "x", "--observer-recipe", OTHER_RECIPE],
    ],
)
def test_bad_flags_are_refused_with_a_message(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert "error:" in capsys.readouterr().err


def test_the_controller_flag_reaches_the_dashboard_loop_and_the_drag_summary(tmp_path):
    import json

    from app.dashboard import dashboard_loop_config

    args = build_parser().parse_args(["--controller", "position_admittance"])
    assert args.controller == "position_admittance"
    config = dashboard_loop_config(False, controller=args.controller)
    assert config.simulation.controller == "position_admittance"
    assert main(["experiment", "drag", "--out", str(tmp_path), "--time-scale", "0.1",
                 "--controller", "vdc_rigid"]) == 0
    assert json.loads((tmp_path / "summary.json").read_text())["controller"] == "vdc_rigid"


def test_an_experiment_that_runs_one_recipe_refuses_another_naming_those_that_take_it(capsys):
    with pytest.raises(SystemExit):
        main(["experiment", "frf", "--out", "x", "--observer-recipe", OTHER_RECIPE])
    err = capsys.readouterr().err
    assert f"observer recipe {OTHER_RECIPE!r}" in err
    assert "estimation, drag, contact" in err


def test_the_observer_recipe_flag_reaches_the_estimation_summary_and_the_soak_report(tmp_path):
    import json

    assert main(["experiment", "estimation", "--out", str(tmp_path), "--time-scale", "0.1",
                 "--observer-recipe", OTHER_RECIPE]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["observer"]["recipe"] == summary["observer_recipe"] == OTHER_RECIPE
    assert summary["observer_model"].endswith(f"recipe {OTHER_RECIPE}")
    report = tmp_path / "soak.json"
    main(["soak", "--minutes", "0.002", "--observer-recipe", OTHER_RECIPE, "--json", str(report)])
    assert json.loads(report.read_text())["observer_recipe"] == OTHER_RECIPE


def test_info_prints_the_robot_parameters(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "k_f" in out or "stiffness" in out


def test_the_dashboard_and_its_benchmark_ask_for_real_time_unless_told_not_to():
    from app.dashboard import dashboard_loop_config
    from app.runtime.realtime import RealtimeConfig

    parser = build_parser()
    assert parser.parse_args([]).no_realtime is False
    assert parser.parse_args(["--no-realtime"]).no_realtime is True
    assert parser.parse_args(["bench", "--browser", "--no-realtime"]).no_realtime is True
    assert dashboard_loop_config().realtime == RealtimeConfig()
    assert dashboard_loop_config(realtime=False).realtime is None


def test_a_refused_command_is_a_message_and_exit_status_2_not_a_traceback(monkeypatch, capsys):
    pytest.importorskip("playwright.sync_api")
    from benchmarks.browser_bench import harness

    monkeypatch.setattr(harness, "chromium_path", lambda: None)
    assert main(["bench", "--browser", "--seconds", "1"]) == 2
    err = capsys.readouterr().err
    assert "vdc-lab bench: bench --browser needs Chromium" in err and "apt-get install" in err


def test_the_dashboard_can_start_fed_by_the_sensor_and_then_reads_the_sensor_fed_envelope():
    from app.dashboard import dashboard_loop_config
    from app.simulation import Simulation, measured_envelope

    args = build_parser().parse_args(["--rendering", "compensated", "--force-source", "sensor"])
    assert (args.rendering, args.force_source) == ("compensated", "sensor")
    assert build_parser().parse_args([]).force_source == "observer"
    config = dashboard_loop_config(False, args.rendering, args.force_source).simulation
    sim = Simulation(config)
    assert sim.force_source == "sensor"
    assert sim.controller.gains.limits.envelope is measured_envelope("compensated", "sensor")


def _without_package(monkeypatch, name):
    """Import ``name`` as where only the wheel is installed: not found."""
    import sys

    class Absent:
        @staticmethod
        def find_spec(fullname, path=None, target=None):
            if fullname == name or fullname.startswith(name + "."):
                raise ModuleNotFoundError(f"No module named {fullname!r}", name=fullname)
            return None

    for key in [k for k in sys.modules if k == name or k.startswith(name + ".")]:
        monkeypatch.delitem(sys.modules, key)
    monkeypatch.setattr(sys, "meta_path", [Absent(), *sys.meta_path])


def test_the_studies_the_cli_offers_are_the_registered_kinds():
    from studies import KINDS

    study = build_parser()._subparsers._group_actions[0].choices["study"]
    kind = next(a for a in study._actions if a.dest == "kind")
    assert tuple(kind.choices) == tuple(KINDS)
    assert set(KINDS) == {"sensing", "saturation", "robustness", "rendering", "statics", "controllers", "arms", "watch", "friction", "friction_baseline",
                          "saturation_cause",
                          "contact_growth", "identified_saturation", "watch_factors",
                          "watch_modes", "identified_prior", "torque_feedback_saturation",
                          "watch_corner", "watch_corner_soak", "stop_windup", "soak_path_firings",
                          "acceleration_cutoff"}


@pytest.mark.parametrize("argv, folder", [
    (["bench", "--browser", "--seconds", "1"], "benchmarks"),
    (["study", "statics", "--out", "x"], "studies"),
])
def test_without_a_source_checkout_a_lab_command_says_how_to_run_it(monkeypatch, capsys, argv,
                                                                    folder):
    _without_package(monkeypatch, folder)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"needs {folder}/" in err and "source checkout" in err
    assert "uv run vdc-lab " + " ".join(argv[:2]) in err


def test_the_dashboard_opens_on_the_compensated_rendering_on_the_gen3_and_the_papers_elsewhere():
    from app.dashboard import dashboard_loop_config

    assert build_parser().parse_args([]).rendering is None  # the arm decides
    rendering = {robot: dashboard_loop_config(False, robot=robot).simulation.rendering
                 for robot in ("gen3", "fr3", "ur5")}
    assert rendering == {"gen3": "compensated", "fr3": "paper", "ur5": "paper"}
    assert dashboard_loop_config(False, "compensated", robot="fr3").simulation.rendering == "compensated"
