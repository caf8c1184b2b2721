"""A config dataclass as the plain dict recorded in manifests, and back: the one place where a config
stays compatible with the results and checkpoints committed before one of its fields existed or
changed its default.

A field says how it is recorded in its own metadata (``recorded_field``), and ``config_to_dict`` /
``config_from_dict`` are the one pair that reads it:

* ``omit_at_default=True`` (a field added after results were committed): left out of the record
  while it has its default, so the manifest of a default config keeps exactly the keys it had (a
  results or training folder stays bound to the same config, ``records.first_difference``); a record
  without the key rebuilds the default.
* ``when_absent=VALUE`` (a field whose default changed after checkpoints were committed, e.g. the
  training protocol's boundary rule; ``VALUE`` may be a zero-argument callable for a dataclass
  value): a record without the key rebuilds ``VALUE``, the value it was made with, not today's
  default; and the field is left out of the record while it holds ``VALUE``, so such a config writes
  the record it always wrote, and records it at any other value (today's default included).

Fields without either are always recorded.  Nested config dataclasses follow their own fields' rules;
tuples come back from JSON lists as tuples.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any

#: The key of a field's ``metadata`` that holds its ``RecordRule``.
RECORD_RULE = "ste_bench.record_rule"


class _NoValue:
    """``RecordRule.when_absent`` when the rule has none (``None`` is a value a field may mean)."""

    def __repr__(self) -> str:
        return "NO_VALUE"


NO_VALUE = _NoValue()


@dataclasses.dataclass(frozen=True)
class RecordRule:
    """How one config field is recorded (see the module docstring)."""

    omit_at_default: bool = False
    when_absent: Any = NO_VALUE

    def absent_value(self) -> Any:
        """What a record without the key means."""
        value = self.when_absent
        return value() if callable(value) else value


def recorded_field(default: Any = dataclasses.MISSING, *, default_factory: Any = dataclasses.MISSING,
                   omit_at_default: bool = False, when_absent: Any = NO_VALUE) -> Any:
    """``dataclasses.field`` with its record rule in the metadata.

    Args:
        default, default_factory: as ``dataclasses.field``'s.
        omit_at_default: leave the field out of the record while it has its default.
        when_absent: the value a record without the key means (and the value left out of the record).
    """
    if omit_at_default == (when_absent is not NO_VALUE):
        raise TypeError("recorded_field takes exactly one of omit_at_default=True and when_absent=VALUE")
    rule = RecordRule(omit_at_default=omit_at_default, when_absent=when_absent)
    return dataclasses.field(default=default, default_factory=default_factory, metadata={RECORD_RULE: rule})


def record_rule(f: dataclasses.Field) -> RecordRule | None:
    """The field's ``RecordRule``, or None for a field that is always recorded."""
    return f.metadata.get(RECORD_RULE)


def _default_of(f: dataclasses.Field) -> Any:
    return f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default


def config_to_dict(cfg: Any) -> dict:
    """The record of the config dataclass ``cfg``: ``dataclasses.asdict``'s form less the fields (of
    ``cfg`` and of every nested config) that their record rule leaves out."""
    out = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        rule = record_rule(f)
        if rule is not None:
            left_out = _default_of(f) if rule.omit_at_default else rule.absent_value()
            if value == left_out:
                continue
        out[f.name] = _plain(value)
    return out


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return config_to_dict(value)
    if isinstance(value, list | tuple):
        return type(value)(_plain(v) for v in value)
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def config_from_dict(cls: type, data: dict) -> Any:
    """Rebuild the config dataclass ``cls`` from its record: nested configs from their dicts, tuple
    fields from JSON lists; an absent key takes its ``when_absent`` value where its rule has one, else
    the field's default.

    Raises:
        TypeError: ``data`` has a key the config does not know, or is not a dict.
        ValueError: a value the config refuses.
    """
    if not isinstance(data, dict):
        raise TypeError(f"{cls.__name__} needs a dict, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        rule = record_rule(f)
        if rule is not None and rule.when_absent is not NO_VALUE and f.name not in data:
            kwargs[f.name] = rule.absent_value()
    for key, value in data.items():
        tp = hints.get(key)
        if dataclasses.is_dataclass(tp) and isinstance(value, dict):
            value = config_from_dict(tp, value)
        elif (tp is tuple or typing.get_origin(tp) is tuple) and isinstance(value, list):
            value = tuple(value)
        kwargs[key] = value
    return cls(**kwargs)


def when_absent_values(cls: type) -> dict[str, Any]:
    """``{field name: what a record without it means}`` for the fields of the config class ``cls``
    whose rule has a ``when_absent`` (the fields a record from before their change lacks)."""
    return {f.name: rule.absent_value() for f in dataclasses.fields(cls)
            if (rule := record_rule(f)) is not None and rule.when_absent is not NO_VALUE}
