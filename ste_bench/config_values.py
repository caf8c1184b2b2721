"""``KEY=VALUE`` option values (``--config``, ``--env-set``) parsed into Python values.

A value is a TOML value (number, true/false, "string", [array]); ``True``/``False``/``None``/``null`` in
any case are accepted too, and a bare word (letters, digits, ``_.-/:``, not starting with a digit) is a
string.  The parsed value keeps its type (``2`` is an int, ``2.5`` a float, ``"0.4"`` a string): the
consumer (``EnvSpec``, a planner's config dataclass via ``registry.make_planner``, a learned planner's
nested config via ``agents/common/configs.py``) checks that it fits, with the one set of type tests
below (``is_bool``, ``is_int``, ``is_real``).
"""

from __future__ import annotations

import numbers
import re
import tomllib


def is_bool(v) -> bool:
    """True or false: a Python bool or a numpy bool (never an int)."""
    return isinstance(v, bool) or (type(v).__module__ == "numpy" and type(v).__name__ in ("bool", "bool_"))


def is_int(v) -> bool:
    """A whole number (Python or numpy integer), not a bool."""
    return isinstance(v, numbers.Integral) and not is_bool(v)


def is_real(v) -> bool:
    """A real number (int or float, Python or numpy; NaN and inf included), not a bool."""
    return isinstance(v, numbers.Real) and not is_bool(v)


_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-/:]*")
_WORDS = {"true": True, "false": False, "none": None, "null": None}


def parse_config_value(raw: str):
    """One value (see the module docstring); raises ValueError when it does not parse."""
    if raw.lower() in _WORDS:
        return _WORDS[raw.lower()]
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        pass
    if _BARE_WORD.fullmatch(raw):
        return raw
    raise ValueError(f"value {raw!r} does not parse: use a number, true/false, "
                     'a bare word, a quoted "string" or a [list]')


_EXAMPLES = {"--config": "jitter=0.2", "--set": "reward.trace_floor=1.0"}


def split_config(items: list[str], option: str = "--config", dotted: bool = False) -> list[tuple[str, str]]:
    """``["k=v", ...]`` -> ``[(k, raw v), ...]``; raises ValueError naming ``option`` on a bad item.
    ``dotted``: a key may be a dotted path of identifiers (``reward.trace_floor``)."""
    out = []
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        parts = key.split(".") if dotted else [key]
        if not sep or not all(p.isidentifier() for p in parts):
            raise ValueError(f"{option} {item!r} must look like KEY=VALUE (e.g. {option} "
                             f"{_EXAMPLES.get(option, 'n_particles=1000')})")
        out.append((key, raw.strip()))
    return out


def parse_config(items: list[str], option: str = "--config", dotted: bool = False) -> dict:
    """``["k=v", ...]`` -> ``{k: parsed v}``; a repeated key keeps the last value.

    Errors name the option and the key: ``--config n_headings: value '[1,' does not parse: ...``.
    """
    out = {}
    for key, raw in split_config(items, option, dotted):
        try:
            out[key] = parse_config_value(raw)
        except ValueError as err:
            raise ValueError(f"{option} {key}: {err}") from None
    return out


def toml_kind(value) -> str:
    """``value``'s TOML type in words, for messages ("a boolean", "an integer", "a table", ...)."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return "a date or time"
