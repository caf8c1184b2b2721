"""Every field of every planner config dataclass is documented in a docstring.

The config of each registered planner (its ``config_object()`` with the defaults), every config
dataclass nested in it (``RewardConfig``, ``CuriosityConfig``, ...) and the bases that declare fields
(``DQNSettings``, ...): each field has an entry ``name: ...`` (or ``a, b: ...``) at the start of a line
of the docstring of the class that declares it.  A new field without its entry fails here.
"""

import dataclasses
import inspect
import re
import typing

import pytest

from ste_bench import registered
from ste_bench.registry import planner_class

#: An entry of an ``Attributes:``-style list: one or more field names, comma-separated, then a colon.
ENTRY = re.compile(r"^\s*([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)\s*:", re.MULTILINE)


def documented(cls: type) -> set[str]:
    """The field names that have an entry in ``cls``'s own docstring."""
    doc = cls.__dict__.get("__doc__") or ""
    return {name.strip() for m in ENTRY.finditer(inspect.cleandoc(doc)) for name in m.group(1).split(",")}


def nested_configs(config_class: type, found: dict[type, str]) -> None:
    """Add ``config_class`` and every dataclass reachable through its field types to ``found``."""
    if config_class in found:
        return
    found[config_class] = config_class.__qualname__
    hints = typing.get_type_hints(config_class)
    for f in dataclasses.fields(config_class):
        for t in (hints[f.name], *typing.get_args(hints[f.name])):
            if isinstance(t, type) and dataclasses.is_dataclass(t):
                nested_configs(t, found)


def declaring_class(config_class: type, field: str) -> type:
    """The class of ``config_class``'s MRO whose body declares ``field`` (a base for inherited fields)."""
    return next(k for k in config_class.__mro__ if field in k.__dict__.get("__annotations__", {}))


def planner_config_classes() -> dict[type, str]:
    found: dict[type, str] = {}
    for name in registered():
        cls = planner_class(name)  # a planner whose extra is missing raises, naming `pip install -e .[extra]`
        cfg = cls().config_object()
        if cfg is not None:
            nested_configs(type(cfg), found)
    return found


CONFIGS = planner_config_classes()


def test_the_planner_configs_are_found():
    names = {c.__name__ for c in CONFIGS}
    assert {"InfotaxisConfig", "RandomHeadingConfig", "HeadToEstimateConfig", "CIGRLConfig", "CuriosityConfig",
            "RewardConfig", "GMMFeatures", "MVGRDDPGConfig", "MVGReward", "AGDCConfig"} <= names


@pytest.mark.parametrize("config_class", list(CONFIGS), ids=list(CONFIGS.values()))
def test_every_config_field_is_documented(config_class):
    missing = []
    for f in dataclasses.fields(config_class):
        owner = declaring_class(config_class, f.name)
        if f.name not in documented(owner):
            missing.append(f"{f.name} (declared in {owner.__module__}.{owner.__qualname__})")
    assert not missing, (f"{config_class.__qualname__}: fields without an entry `name: ...` in the docstring of "
                         f"the class that declares them: {', '.join(missing)}")


def test_the_docstring_check_catches_a_missing_field():
    @dataclasses.dataclass(frozen=True)
    class HalfDocumented:
        """Attributes:
        alpha, beta: two documented fields.
        """

        alpha: int = 1
        beta: int = 2
        gamma: int = 3  # gamma is mentioned here, not in the docstring

    assert documented(HalfDocumented) == {"Attributes", "alpha", "beta"}
    assert "gamma" not in documented(HalfDocumented)
