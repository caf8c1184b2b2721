"""Agent config dataclasses: overrides (variants as data), rebuilding from a manifest, and checks.

An agent's config is a frozen dataclass whose fields are numbers, strings, bools, tuples and nested
config dataclasses (``CuriosityConfig``, ``RewardConfig``, ...).  Ranges are each dataclass's own
business (its ``__post_init__`` raises ValueError); ``check_config`` adds what holds for every config:
each field has its declared type and every float is finite, so no NaN or inf reaches torch.

How a field is recorded in manifests (left out at its default, or what an absent key means for a
field whose default changed) is the field's own metadata, read by ``config_to_dict`` /
``config_from_dict`` (``ste_bench/config_records.py``, re-exported here).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

from ...config_records import config_from_dict, config_to_dict, recorded_field
from ...config_values import is_bool, is_int, is_real

__all__ = ["apply_overrides", "check_config", "config_from_dict", "config_to_dict", "merge_overrides",
           "parse_number", "recorded_field"]


def apply_overrides(cfg: Any, overrides: dict, prefix: str = "") -> Any:
    """``cfg`` with the nested ``overrides`` applied: ``{"curiosity": {"eta": 2.5}}`` replaces one field
    of the nested ``curiosity`` config; every other field keeps its value.  Each value is checked
    against its field's type (``check_config``'s rules) before the config's own ``__post_init__`` sees
    it, so a wrong type is a message naming the field, not an error from inside the config.

    Raises:
        ValueError: an override names a field the config does not have, gives a value of the wrong type
            (a table for a plain field, text for a number) or a value the config refuses.
    """
    names = {f.name for f in dataclasses.fields(cfg)}
    hints = typing.get_type_hints(type(cfg))
    changes = {}
    for key, value in overrides.items():
        where = prefix + key
        if key not in names:
            raise ValueError(f"{type(cfg).__name__} has no field {key!r} (fields: {', '.join(sorted(names))})")
        current = getattr(cfg, key)
        if isinstance(value, dict) and dataclasses.is_dataclass(current):
            value = apply_overrides(current, value, where + ".")
        elif isinstance(value, dict):
            raise ValueError(f"{where} is a value, not a group of settings: set {where}=VALUE")
        else:
            _check_field(hints.get(key), value, where)
        changes[key] = value
    try:
        return dataclasses.replace(cfg, **changes)
    except TypeError as err:  # a type the annotations leave to __post_init__ (e.g. an optional field)
        raise ValueError(f"{prefix}{', '.join(changes)}: {err}") from None


def merge_overrides(first: dict, second: dict) -> dict:
    """``first`` then ``second``: a deep merge of two nested override dicts (``apply_overrides``'s form);
    where both set the same leaf, ``second`` wins.  Neither input is changed."""
    out = dict(first)
    for key, value in second.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            value = merge_overrides(out[key], value)
        out[key] = value
    return out


def check_config(cfg: Any, prefix: str = "") -> None:
    """Check that every field of ``cfg`` (recursively) has its declared type and every float is finite.

    Annotations other than bool, int, float, str, ``tuple[X, ...]`` and config dataclasses are left to the
    config's own ``__post_init__``.

    Raises:
        ValueError: one line naming the first bad field, e.g. ``curiosity.eta=nan must be a finite number``.
    """
    hints = typing.get_type_hints(type(cfg))
    for f in dataclasses.fields(cfg):
        value, where, tp = getattr(cfg, f.name), prefix + f.name, hints.get(f.name)
        _check_field(tp, value, where)
        if dataclasses.is_dataclass(tp):
            check_config(value, where + ".")


def _check_field(tp, value, where: str) -> None:
    """One field's value against its annotation ``tp`` (a nested config only by its type)."""
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, tp):
            raise ValueError(f"{where}={value!r} must be a {tp.__name__}")
    elif typing.get_origin(tp) is tuple:
        args = typing.get_args(tp)
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else None
        if not isinstance(value, tuple):
            raise ValueError(f"{where}={value!r} must be a tuple")
        if item is not None:
            for i, v in enumerate(value):
                _check_scalar(item, v, f"{where}[{i}]")
    else:
        _check_scalar(tp, value, where)


def _check_scalar(tp, value, where: str) -> None:
    if tp is bool:
        ok, what = is_bool(value), "true or false"
    elif tp is int:
        ok, what = is_int(value), "an integer"
    elif tp is float:
        ok, what = is_real(value) and math.isfinite(value), "a finite number"
    elif tp is str:
        ok, what = isinstance(value, str), "a string"
    else:
        return
    if not ok:
        raise ValueError(f"{where}={value!r} must be {what}")


def check_learner_config(cfg: Any) -> None:
    """The ranges every learned planner's config shares, for its ``__post_init__``: ``net_arch`` (one or
    more layer widths >= 1), ``learning_rate`` > 0, ``gamma`` in (0, 1], and ``encoder`` one of
    ``encoders.ENCODERS``.  Raises ValueError naming the field.  (A DQN planner's config calls
    ``dqn.check_dqn_config``, which checks these with the DQN's own ranges.)"""
    from .encoders import ENCODERS

    if not (cfg.net_arch and all(isinstance(n, int) and n >= 1 for n in cfg.net_arch)):
        raise ValueError(f"net_arch={cfg.net_arch!r} must be one or more layer widths >= 1")
    if not cfg.learning_rate > 0:
        raise ValueError(f"learning_rate={cfg.learning_rate} must be > 0")
    if not 0 < cfg.gamma <= 1:
        raise ValueError(f"gamma={cfg.gamma} must lie in (0, 1]")
    if cfg.encoder not in ENCODERS:
        raise ValueError(f"encoder={cfg.encoder!r}: choose one of {', '.join(ENCODERS)}")


def parse_number(text: str, like: Any) -> int | float:
    """``text`` as a number of the type of ``like`` (int or float); ValueError when it is not one."""
    if text != text.strip() or not text:
        raise ValueError(f"{text!r} is not a number")
    if isinstance(like, int) and not isinstance(like, bool):
        return int(text)
    return float(text)
