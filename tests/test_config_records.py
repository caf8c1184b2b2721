"""A config dataclass as its manifest record and back: the record rules in the fields' metadata."""

from __future__ import annotations

import dataclasses
import json

import pytest

from ste_bench.config_records import (
    config_from_dict,
    config_to_dict,
    record_rule,
    recorded_field,
    when_absent_values,
)


@dataclasses.dataclass(frozen=True)
class Inner:
    width: int = 3
    added_later: bool = recorded_field(False, omit_at_default=True)


@dataclasses.dataclass(frozen=True)
class Outer:
    size: tuple[int, ...] = (2, 4)
    inner: Inner = dataclasses.field(default_factory=Inner)
    new_default: int = recorded_field(50, when_absent=0)
    rules: Inner = recorded_field(default_factory=lambda: Inner(width=9), when_absent=Inner)


def test_a_field_added_later_is_recorded_only_when_set_and_an_absent_key_is_its_default():
    assert config_to_dict(Outer()) == {"size": (2, 4), "inner": {"width": 3}, "new_default": 50,
                                       "rules": {"width": 9}}
    assert config_to_dict(Outer(inner=Inner(added_later=True)))["inner"] == {"width": 3, "added_later": True}
    assert config_from_dict(Outer, {"inner": {"width": 3}}).inner == Inner()


def test_a_field_whose_default_changed_rebuilds_its_old_value_and_is_left_out_while_it_holds_it():
    old_record = {"size": [2, 4], "inner": {"width": 3}}  # written before new_default and rules existed
    cfg = config_from_dict(Outer, old_record)
    assert cfg == Outer(new_default=0, rules=Inner())
    assert json.loads(json.dumps(config_to_dict(cfg))) == old_record  # writes the record it always wrote
    assert when_absent_values(Outer) == {"new_default": 0, "rules": Inner()}
    assert record_rule(dataclasses.fields(Outer)[0]) is None


def test_the_record_of_today_s_default_round_trips_through_json():
    record = json.loads(json.dumps(config_to_dict(Outer())))
    assert config_from_dict(Outer, record) == Outer()


def test_bad_records_and_bad_rules_are_refused_with_the_reason():
    with pytest.raises(TypeError, match="Outer needs a dict, got list"):
        config_from_dict(Outer, [1])
    with pytest.raises(TypeError, match="unexpected keyword argument 'colour'"):
        config_from_dict(Outer, {"colour": 1})
    with pytest.raises(TypeError, match="exactly one of omit_at_default=True and when_absent=VALUE"):
        recorded_field(1)
    with pytest.raises(TypeError, match="exactly one of omit_at_default=True and when_absent=VALUE"):
        recorded_field(1, omit_at_default=True, when_absent=0)
