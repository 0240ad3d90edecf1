"""``vdc-lab study sensing``: the study names are checked before anything runs."""

import pytest

from app.cli import main
from studies.sensing_study import STUDIES, run_study
from controller.errors import InvalidParameter


def test_an_unknown_study_is_refused_with_the_valid_names(tmp_path):
    with pytest.raises(InvalidParameter, match="drive_velocity"):
        run_study(str(tmp_path), ("drive_velocity", "telepathy"))
    assert not (tmp_path / "sensing_study.json").exists()


def test_the_cli_refuses_an_unknown_study_with_a_message(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["study", "sensing", "--out", str(tmp_path), "--only", "telepathy"])
    assert exc.value.code == 2
    assert "unknown studies ['telepathy']" in capsys.readouterr().err
    assert set(STUDIES) == {"drive_velocity", "wrench_filter", "friction_budget", "link_stribeck",
                            "static_friction"}
