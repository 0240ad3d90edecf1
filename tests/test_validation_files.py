"""controller.validation.read_json_file: unreadable and invalid files get a clear error."""

import pytest

from app.plant import PlantParameters
from controller.envelope import load_envelope
from controller.errors import InvalidParameter
from controller.validation import read_json_file


def test_a_missing_file_is_refused_naming_what_it_was_for(tmp_path):
    with pytest.raises(InvalidParameter, match="cannot read plant parameters .*nope.json"):
        PlantParameters.from_file(tmp_path / "nope.json")


def test_a_file_that_is_not_json_is_refused_naming_the_path(tmp_path):
    bad = tmp_path / "envelope.json"
    bad.write_text("{not json")
    with pytest.raises(InvalidParameter, match=r"envelope.json is not valid JSON \(the envelope\)"):
        load_envelope(bad)


def test_a_valid_file_is_returned_parsed(tmp_path):
    good = tmp_path / "x.json"
    good.write_text('{"a": [1, 2]}')
    assert read_json_file(good, "x") == {"a": [1, 2]}
