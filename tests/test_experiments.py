"""The experiment commands reproduce their headline figures, each held to a target.

The tests run the protocols of ``vdc-lab experiment all --out static/report
--seed 0`` (full length: they cost about as much as a 3x shortened run, ~40 s
on one core) and hold every pinned figure to the limit in ``PINS``.  Each
limit is a target, never the last run plus a margin: an issue's target
(Table 2 RMS <= 3 % of the peak force, 5 % of the peak moment; Table 3
sensor-fed M / D / K within 5 / 2 / 1 %, observer-fed 10 / 4 / 2 %; y error
in contact < 1 mm; chatter band RMS < 0.5 N; FRF within 1 dB and 5 deg),
or where this code misses that target, the paper's own value, when it
meets that.  A figure that meets neither is not pinned (``UNPINNED`` says
which and why): a test must not fail on a known miss, nor pass a limit
made to fit it.
"""

import json
from dataclasses import dataclass

import numpy as np
import pytest

from app.cli import main
from app.experiments.common import LOG_FIELDS
from app.experiments.report import write_report
from controller.errors import InvalidParameter

SEED = 0


@dataclass(frozen=True)
class Pin:
    """One headline figure's limit and where it comes from.

    ``seeds`` is the spread measured over seeds 0-2 with the same command
    (min, max): the target holds on each of them.
    """

    limit: float
    source: str
    seeds: tuple[float, float]


#: Limit, its source and the seed 0-2 spread (`vdc-lab experiment all --seed 0`,
#: `--seed 1`, `--seed 2`) of each pinned figure.
PINS = {
    # Table 2: observer vs ground truth, RMS error as % of the peak force; the seeds'
    # spread on the identified recipe (`vdc-lab experiment estimation --seed S`,
    # static/report/estimation_recipes).
    "estimation x rms %": Pin(5.27, "paper, Table 2 (the 3 % target is missed)", (4.256, 4.513)),
    "estimation y rms %": Pin(3.0, "target: 3 % of the peak force", (1.384, 1.474)),
    "estimation z rms %": Pin(9.25, "paper, Table 2 (the 3 % target is missed)", (4.834, 4.952)),
    "estimation rx rms %": Pin(5.60, "paper, Table 2 (the 5 % target is missed)",
                               (5.095, 5.452)),
    # Section 5.2: RMS of estimated minus fitted (eq. 18) force [N]; the seeds' spread on
    # the nominal_inertia recipe (seed 0 on the identified one: 1.364, 0.588).
    "drag x rms": Pin(1.74, "paper, section 5.2", (1.443, 1.542)),
    "drag y rms": Pin(1.19, "paper, section 5.2", (0.576, 0.59)),
    # Section 5.3: max |y - y_d| in contact [mm].
    "contact sensor y error mm": Pin(1.0, "target: 1 mm (paper: 2.5 mm)", (0.475, 0.497)),
    "contact observer y error mm": Pin(1.0, "target: 1 mm (paper: 2.5 mm)", (0.492, 0.499)),
    # Table 3: identified M, D, K errors [%] against the desired 40, 200, 1200.
    "table3 sensor M %": Pin(18.5, "paper, Table 3 (the 5 % target is missed)", (11.6, 12.1)),
    "table3 sensor K %": Pin(1.0, "target: 1 % sensor-fed", (0.414, 0.502)),
    # Missed since the plant's friction differs from robot to robot and ripples
    # (11.9 % on seed 0 with the identified recipe, 14.6 % with nominal_inertia; seeds 1-2
    # not re-run on that plant): held to the paper's.
    "table3 observer M %": Pin(36.25, "paper, Table 3, estimated force (the 10 % target is "
                                      "missed)", (11.88, 11.88)),
    "table3 observer K %": Pin(2.0, "target: 2 % observer-fed", (0.064, 0.595)),
    # Chatter: the largest 20-80 Hz band RMS of the contact force over the 4
    # contacts, sensor-fed [N] (observer-fed: tests/test_contact_chatter.py).
    "contact sensor chatter N": Pin(0.5, "target: 0.5 N in every contact", (0.217, 0.223)),
    # Compensated rendering (app/rendering.py), stiff set, free space,
    # observer-fed: the worst line over 0.1-3 Hz and x, y, z [dB], [deg].
    "frf compensated stiff observer dB": Pin(1.0, "target: 1 dB to 3 Hz", (0.733, 0.837)),
    "frf compensated stiff observer deg": Pin(5.0, "target: 5 deg to 3 Hz", (4.35, 4.802)),
    # Compensated rendering, Table 3 over every window (25): worst error [%],
    # held to the paper's single-window errors (the targets are missed).
    "table3 compensated spread observer M %": Pin(36.25, "paper, Table 3, estimated force",
                                                  (21.2, 21.6)),
    "table3 compensated spread observer K %": Pin(7.38, "paper, Table 3, estimated force",
                                                  (4.122, 4.432)),
}

#: Table 3's targets: identified M, D, K errors [%] by force source.
TABLE3_TARGETS = {"sensor": {"M": 5.0, "D": 2.0, "K": 1.0},
                  "observer": {"M": 10.0, "D": 4.0, "K": 2.0}}

#: Headline figures with neither a target nor a paper value this code meets
#: (seed 0, the last run): not pinned; the docs report them as misses.
UNPINNED = {
    "estimation x max": "5.27-5.71 N (seeds 0-2) against the paper's 5.53 N",
    "estimation rx max": "0.49-0.66 N m (seeds 0-2) against the paper's 0.37 N m",
    "drag z rms": "0.76 N (seed 0) against the paper's 0.73 N",
    "drag rx rms": "0.117 N m (seed 0) against the paper's 0.088 N m",
    "table3 sensor D %": "15.8 % against the 2 % target and the paper's 6.20 %",
    "table3 observer D %": "20.1 % against the 4 % target and the paper's 9.90 %",
    "table3 spread (paper rendering)": "worst of 25 windows M / D / K 62.0 / 31.0 / 12.9 % "
                                       "sensor-fed, 31.1 / 30.8 / 6.8 % observer-fed: every "
                                       "target and paper value missed",
    "table3 compensated spread D %, sensor K %": "12.9 / 14.6 % and 4.1 % against the paper's "
                                                 "6.20 / 9.90 % and 2.40 %",
    "frf section53 truth z": "2.8 dB / 57 deg against the 1 dB / 5 deg target",
    "table3 compensated spread sensor M %": "18.8 % (worst of 25 windows, sensor-fed, since the "
                                            "plant's friction differs per robot and ripples) "
                                            "against the paper's 18.5 %",
}


def check_pin(name: str, value: float) -> None:
    pin = PINS[name]
    print(f"{name}: {value:.4g} (limit {pin.limit}: {pin.source})")
    assert np.isfinite(value), f"{name} is not finite"
    assert value <= pin.limit, f"{name} = {value:.4g} exceeds {pin.limit} ({pin.source})"


def test_every_pin_names_its_source_and_holds_on_seeds_0_to_2():
    for name, pin in PINS.items():
        assert pin.seeds[0] <= pin.seeds[1] <= pin.limit, name
        assert pin.source.startswith(("target", "paper")), name
    assert not set(PINS) & set(UNPINNED)


def _check_log(path, n_min):
    log = np.load(path)
    for key in LOG_FIELDS:
        assert key in log.files, key
    n = log["t"].shape[0]
    assert n >= n_min
    for key in ("f_true", "f_sensor", "f_est"):
        assert log[key].shape == (n, 6)
        assert np.all(np.isfinite(log[key]))
    assert log["x"].shape == log["x_d"].shape == (n, 3)
    assert log["contact"].dtype == bool
    for key in ("q", "dq", "phi", "tau_t"):
        assert log[key].shape == (n, 7)
    return log


def _figure(path):
    assert path.is_file(), f"missing figure {path}"
    assert path.stat().st_size > 10_000, f"{path} looks empty"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The protocols of ``experiment all``, seed 0, each through the CLI."""
    out = tmp_path_factory.mktemp("exp")
    for name in ("estimation", "drag", "contact"):
        assert main(["experiment", name, "--out", str(out / name), "--seed", str(SEED)]) == 0
    summaries = {name: json.loads((out / name / "summary.json").read_text())
                 for name in ("estimation", "drag", "contact")}
    return out, summaries


def test_the_observer_estimate_holds_its_table2_targets(runs):
    out, summaries = runs
    axes = summaries["estimation"]["axes"]
    for axis in ("x", "y", "z", "rx"):
        assert set(axes[axis]) >= {"vs_truth", "vs_sensor", "paper_reported"}
        check_pin(f"estimation {axis} rms %", axes[axis]["vs_truth"]["rms_error_pct"])
    log = _check_log(out / "estimation" / "log.npz", 28_000)
    # The scripted pushes reach their peaks (25 N along x, 1.5 N m about x).
    assert np.max(np.abs(log["f_true"][:, 0])) == pytest.approx(25.0, rel=0.01)
    assert np.max(np.abs(log["f_true"][:, 3])) == pytest.approx(1.5, rel=0.01)
    _figure(out / "estimation" / "fig4_5_estimation.png")


def test_the_dragged_tool_moves_as_eq18_says_within_the_papers_rms(runs):
    out, summaries = runs
    axes = summaries["drag"]["axes"]
    for axis in ("x", "y", "z"):
        # 25, 20, 13 N pushes through D_d = 250, 250, 125 N s/m move the tool 8-11 cm.
        assert 0.07 < axes[axis]["displacement_range"] < 0.13, axis
    for axis in ("x", "y"):
        check_pin(f"drag {axis} rms", axes[axis]["rms_est_minus_fit"])
    assert 0.9 < axes["rx"]["rotation_range"] < 1.1
    for name in ("fig7_drag_translation.png", "fig8_drag_rotation.png"):
        _figure(out / "drag" / name)
    _check_log(out / "drag" / "log.npz", 21_000)


@pytest.mark.parametrize("source", ["sensor", "observer"])
def test_contact_holds_its_y_error_and_table3_targets(runs, source):
    out, summaries = runs
    run = summaries["contact"]["runs"][source]
    # Four contacts in 20 s: one per 5 s period of the z sine.
    assert len(run["contact_intervals_s"]) == 4
    check_pin(f"contact {source} y error mm", 1000.0 * run["max_y_error_in_contact"])
    errors = run["table3"]["error_pct"]
    spread = run["table3_spread"]
    assert spread["intervals"] == 4 and spread["windows"] == 25
    for name in ("M", "K"):
        check_pin(f"table3 {source} {name} %", errors[name])
    rms = run["chatter_band_rms_per_contact"]
    assert len(rms) == 4 and min(rms) > 0.1  # every make rings the spring modes a little
    if source == "sensor":
        check_pin("contact sensor chatter N", max(rms))
    assert max(run["max_y_error_per_contact"]) == pytest.approx(run["max_y_error_in_contact"])
    # The obstacle holds the tool back: it stays above the desired dip.
    deepest = run["deepest_point"]
    assert deepest["x_z"] > deepest["x_d_z"] + 0.015
    log = _check_log(out / "contact" / source / "log.npz", 20_000)
    assert 0.2 < log["contact"].mean() < 0.3
    fig = {"sensor": "fig10_contact_sensor.png", "observer": "fig11_contact_observer.png"}[source]
    _figure(out / "contact" / source / fig)


def test_the_report_holds_our_tables_beside_the_papers_with_figures(runs, tmp_path):
    _, summaries = runs
    report = (tmp_path / "report.md")
    assert write_report(str(tmp_path), summaries) == str(report)
    text = report.read_text()
    for needle in ("Table 2", "Table 3", "paper", "5.53", "1228.8", "![estimation]",
                   "assets/plant.json`: realistic sensing"):
        assert needle in text, needle
    ours = summaries["estimation"]["axes"]["x"]["vs_truth"]["max_error"]
    assert f"| Max. error (ours) | {ours:.2f} N" in text


def test_the_frf_of_the_section53_set_in_free_space_renders_its_lowest_lines(tmp_path):
    from app.experiments import frf

    summary = frf.run(str(tmp_path), seed=SEED, sets=["section53"], conditions=["free"],
                      sources=["truth"], workers=1)
    z = summary["runs"]["section53"]["free"]["truth"]["z"]
    assert z["periods_averaged"] == 2
    assert list(np.round(z["frequency_hz"][:3], 1)) == [0.3, 0.6, 0.9]
    assert min(z["coherence"]) > 0.95  # realistic sensing, seed 0: 0.974 (ideal plant: >= 0.990)
    # The lowest lines are rendered (quasi-static: K_d holds), the error grows with frequency.
    assert abs(z["magnitude_error_db"][0]) < 0.3 and abs(z["phase_error_deg"][0]) < 5.0
    # Higher up it misses the 1 dB / 5 deg target (UNPINNED), but stays finite.
    assert np.isfinite(z["max_abs_db_to_3hz"]) and np.isfinite(z["max_abs_deg_to_3hz"])
    _figure(tmp_path / "frf_section53_free.png")
    assert (tmp_path / "runs" / "section53_free_truth.npz").is_file()


def test_the_frf_runs_and_analyses_a_shorter_multisine_period_on_lines_one_period_apart(tmp_path):
    from app.experiments import frf

    summary = frf.run(str(tmp_path), seed=SEED, sets=["section53"], conditions=["free"],
                      sources=["truth"], workers=1, period=2.0)
    assert summary["period_s"] == 2.0
    z = summary["runs"]["section53"]["free"]["truth"]["z"]
    assert z["periods_averaged"] == 2 and list(z["frequency_hz"]) == [1.5, 3.0, 4.5]
    # The log names its period, so an analysis from the logs alone uses it.
    again = frf.summarise_logs(str(tmp_path))
    assert again["period_s"] == 2.0
    np.testing.assert_array_equal(again["runs"]["section53"]["free"]["truth"]["z"]["response_re"],
                                  z["response_re"])
    for bad, message in ((1.0, "within"), (2.0005, "whole number of 1 ms ticks"), ("2", "a number")):
        with pytest.raises(InvalidParameter, match=message):
            frf.run(str(tmp_path / "bad"), sets=["section53"], period=bad)


@pytest.mark.parametrize("argv, message", [
    (["experiment", "drag", "--out", "x", "--duration", "60"], "--duration applies to 'experiment contact'"),
    (["experiment", "contact", "--out", "x", "--periods", "4"], "and --from-logs apply to 'experiment frf' only"),
    (["experiment", "drag", "--out", "x", "--from-logs"], "and --from-logs apply to 'experiment frf' only"),
    (["experiment", "drag", "--out", "x", "--rendering", "compensated"], "--rendering applies"),
    (["experiment", "frf", "--out", "x", "--periods", "2"], "must be >= 3"),
    (["experiment", "drag", "--out", "x", "--period", "2"], "--period, --sets"),
    (["experiment", "frf", "--out", "x", "--period", "1.5"], "period [s] must be within [2, 100]"),
    (["experiment", "frf", "--out", "x", "--period", "2", "--from-logs"], "--period pick the runs"),
    (["experiment", "contact", "--out", "x", "--duration", "-1"], "positive finite"),
])
def test_bad_experiment_options_are_refused_with_a_message(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_the_report_cannot_be_rebuilt_from_a_folder_without_summaries(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["experiment", "report", "--out", str(tmp_path)])
    assert "no experiment summaries" in capsys.readouterr().err


def test_the_compensated_rendering_meets_the_frf_target_to_2p5_hz_on_the_stiff_set(tmp_path):
    # The compensated rendering (docs): observer-fed, free space, seeds 0-2
    # measured 2.9-4.5 Hz on every axis (paper rendering: 0.0-0.1 Hz).
    from app.experiments import frf

    summary = frf.run(str(tmp_path), seed=SEED, sets=["stiff"], conditions=["free", "held"],
                      sources=["observer"], workers=1, rendering="compensated")
    assert summary["rendering"] == "compensated"
    run = summary["runs"]["stiff"]["free"]["observer"]
    check_pin("frf compensated stiff observer dB", max(run[a]["max_abs_db_to_3hz"] for a in "xyz"))
    check_pin("frf compensated stiff observer deg", max(run[a]["max_abs_deg_to_3hz"] for a in "xyz"))
    for axis in "xyz":
        assert run[axis]["valid_up_to_hz"] >= 2.5, (axis, run[axis]["valid_up_to_hz"])
        fit = run[axis]["fit"]
        assert abs(fit["M"] - 40.0) < 4.0 and abs(fit["K"] - 16000.0) < 1000.0, (axis, fit)
    held = summary["runs"]["stiff"]["held"]["observer"]
    assert held["x"]["limit_up_to_hz"] >= 2.5 and held["z"]["limit_up_to_hz"] >= 2.5
    assert run["saturated_tick_fraction"] < 0.001
    # The force the admittance read follows the true force at the lowest lines.
    assert abs(run["x"]["force_read_db"][0]) < 0.5 and abs(run["x"]["force_read_deg"][0]) < 3.0
    # The report names the rendering, the held arm and the force read.
    from app.experiments.report_sections import frf_lines

    text = "\n".join(frf_lines(summary, prefix=""))
    for needle in ("the compensated rendering", "The held arm", "| stiff | observer |",
                   "The force the admittance read"):
        assert needle in text, needle


def test_table3_with_the_compensated_rendering_holds_the_papers_errors_in_every_window(tmp_path):
    from app.experiments import contact
    from app.observer_model import load_observer_model

    summary = contact.run(str(tmp_path), seed=SEED, observer_model=load_observer_model(),
                          rendering="compensated")
    assert summary["rendering"] == "compensated"
    for src in ("sensor", "observer"):
        run = summary["runs"][src]
        spread = run["table3_spread"]["spread"]
        for p in ("M", "K") if src == "observer" else ():
            check_pin(f"table3 compensated spread {src} {p} %", spread[p]["max_error_pct"])
        # The medians sit near the desired 40 / 200 / 1200, and the single
        # window of the paper's choice (the last contact, 50 ms) meets Table 3's targets.
        assert abs(spread["K"]["median"] - 1200.0) < 24.0
        one = run["table3"]["error_pct"]
        assert all(one[p] < TABLE3_TARGETS[src][p] for p in "MDK"), one
        assert max(run["chatter_band_rms_per_contact"]) < 0.5
        assert run["max_y_error_in_contact"] < 1e-3
