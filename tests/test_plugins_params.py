"""The typed parameter schema: coercion, ranges, unknown names, files."""

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from trackcore.errors import ParameterError
from trackcore.params import Param, Schema

SCHEMA = Schema(
    Param("rv", float, 1.0, low=0, high=3, low_open=True, unit="1/s", help="normalized velocity"),
    Param("steps", int, 4, low=1),
    Param("loop", bool, False),
    Param("target", tuple, None, length=3),
    Param("side", str, "left", choices=("left", "right")),
)


def test_defaults_are_typed_and_complete():
    assert SCHEMA.validate() == {"rv": 1.0, "steps": 4, "loop": False, "target": None, "side": "left"}


def test_cli_strings_become_typed_values():
    values = SCHEMA.parse(["rv=2.5", "steps=7", "loop=yes", "target=0.1,1.2,-3", "side=right"])
    assert values == {"rv": 2.5, "steps": 7, "loop": True, "target": (0.1, 1.2, -3.0), "side": "right"}


@pytest.mark.parametrize("text, words", [
    ("rv=0", ["rv", "(0, 3]", "1/s"]),
    ("rv=3.01", ["rv", "(0, 3]"]),
    ("rv=fast", ["rv", "number"]),
    ("steps=0", ["steps", ">= 1"]),
    ("steps=2.5", ["steps", "whole"]),
    ("loop=maybe", ["loop", "true or false"]),
    ("target=1,2", ["target", "3 numbers"]),
    ("side=up", ["side", "left, right"]),
    ("rv=nan", ["rv", "finite"]),
    ("rvv=1", ["unknown", "rvv", "did you mean 'rv'"]),
    ("rv", ["name=value"]),
])
def test_bad_values_name_the_parameter_and_what_is_allowed(text, words):
    with pytest.raises(ParameterError) as caught:
        SCHEMA.parse([text])
    message = str(caught.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_bounds_are_inclusive_unless_open():
    assert SCHEMA.parse(["rv=3"])["rv"] == 3.0
    assert SCHEMA.parse(["steps=1"])["steps"] == 1


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_a_float_is_accepted_exactly_when_inside_the_range(x):
    inside = 0 < x <= 3
    try:
        assert SCHEMA.validate({"rv": x})["rv"] == x
        assert inside
    except ParameterError:
        assert not inside


@given(st.floats(min_value=1e-6, max_value=3, allow_nan=False))
def test_text_and_number_give_the_same_value(x):
    assert SCHEMA.parse([f"rv={x!r}"]) == SCHEMA.validate({"rv": x})


def test_booleans_are_not_numbers():
    with pytest.raises(ParameterError):
        SCHEMA.validate({"rv": True})
    with pytest.raises(ParameterError):
        SCHEMA.validate({"loop": 1})


def test_changes_hold_only_what_was_given():
    assert SCHEMA.changes({"rv": "2"}) == {"rv": 2.0}


def test_values_from_toml_and_json_files(tmp_path):
    toml = tmp_path / "walk.toml"
    toml.write_text('rv = 2\n')
    assert SCHEMA.load(toml)["rv"] == 2.0
    toml.write_text('[walking]\nsteps = 9\n')
    assert SCHEMA.load(toml, table="walking")["steps"] == 9
    doc = tmp_path / "walk.json"
    doc.write_text(json.dumps({"target": [1, 2, 3]}))
    assert SCHEMA.load(doc)["target"] == (1.0, 2.0, 3.0)
    doc.write_text(json.dumps({"rv": 9}))
    with pytest.raises(ParameterError, match="rv"):
        SCHEMA.load(doc)
    doc.write_text("{not json")
    with pytest.raises(ParameterError, match="walk.json"):
        SCHEMA.load(doc)


def test_schema_rejects_duplicates_and_bad_defaults():
    with pytest.raises(TypeError):
        Schema(Param("a"), Param("a"))
    with pytest.raises(ParameterError):
        Param("a", float, 5.0, high=1.0)


def test_describe_is_plain_data():
    rows = json.loads(json.dumps(SCHEMA.describe()))
    assert [r["name"] for r in rows] == ["rv", "steps", "loop", "target", "side"]
    assert rows[0]["range"] == "(0, 3]" and rows[0]["unit"] == "1/s"
