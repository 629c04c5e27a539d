"""The path grammar shared by --set, --param and every request's ``path``."""

from __future__ import annotations

import dataclasses

import pytest

from engine.errors import ParameterError
from engine.params import Scenario, scenario_from_dict
from engine.paths import Path, get_path, known_paths, parse_path, set_path


def test_paths_name_fields_and_list_elements() -> None:
    assert parse_path("gait.d") == Path("gait", "d")
    assert parse_path(" body.motor_masses.3 ") == Path("body", "motor_masses", 3)
    assert str(parse_path("body.com_fractions.6")) == "body.com_fractions.6"


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("gait", "GROUP.FIELD"),
        ("gait.d.x.y", "GROUP.FIELD"),
        ("legs.d", "unknown group 'legs'"),
        ("gait.speed", "unknown field 'speed' of gait"),
        ("body.motor_masses", "has 9 values"),
        ("body.motor_masses.9", "INDEX in 0..8"),
        ("body.com_fractions.-1", "INDEX in 0..6"),
        ("gait.d.0", "a single value, not a list"),
        (3, "must be a string"),
    ],
)
def test_bad_paths_name_the_field_and_why(text: object, says: str) -> None:
    with pytest.raises(ParameterError) as info:
        parse_path(text, "params[1].path")  # type: ignore[arg-type]
    assert info.value.field == "params[1].path" and says in info.value.reason


def test_set_path_changes_that_value_only() -> None:
    data = set_path({}, parse_path("body.motor_masses.3"), 1.5)
    sc = scenario_from_dict(data)
    want = list(Scenario().body.motor_masses)
    want[3] = 1.5
    assert sc.body == dataclasses.replace(Scenario().body, motor_masses=tuple(want))
    assert get_path(sc, parse_path("body.motor_masses.3")) == 1.5
    # the list already in the dict is the one changed; the input is not mutated
    part = {"body": {"motor_masses": [1.0] * 9}}
    out = set_path(part, parse_path("body.motor_masses.0"), 2.0)
    assert out["body"]["motor_masses"] == [2.0] + [1.0] * 8
    assert part["body"]["motor_masses"][0] == 1.0
    assert scenario_from_dict(set_path({}, parse_path("gait.d"), 0.3)).gait.d == 0.3


def test_every_known_path_round_trips_its_default() -> None:
    sc = Scenario()
    for text in known_paths():
        path = parse_path(text)
        assert scenario_from_dict(set_path({}, path, get_path(sc, path))) == sc, text
    assert "body.motor_masses.8" in known_paths() and "options.sdot0" in known_paths()
