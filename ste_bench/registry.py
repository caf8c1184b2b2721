"""A lazy string registry of planners: short name -> "module:Class".

Nothing is imported until a planner is asked for, so ``import ste_bench`` stays light (and never pulls
torch).  Unregistered planners load by path: ``make_planner("mypkg.mod:MyPlanner")``.
"""

from __future__ import annotations

import importlib
import re

from .planner import Planner

_REGISTRY: dict[str, str] = {}
_EXTRAS: dict[str, str] = {}  # name -> pip extra that the planner needs
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def register(name: str, target: str, extra: str | None = None, overwrite: bool = False) -> None:
    """Register ``target`` ("package.module:Class") under the short ``name``."""
    if not _NAME.match(name):
        raise ValueError(f"planner name {name!r} must be lower_snake_case (letters, digits, _)")
    if ":" not in target:
        raise ValueError(f"target {target!r} must look like 'package.module:Class'")
    if name in _REGISTRY and not overwrite and _REGISTRY[name] != target:
        raise ValueError(f"planner {name!r} is already registered as {_REGISTRY[name]}; pass overwrite=True")
    _REGISTRY[name] = target
    if extra:
        _EXTRAS[name] = extra


def registered() -> dict[str, str]:
    """A copy of the registry: name -> "module:Class"."""
    return dict(sorted(_REGISTRY.items()))


def _import_target(target: str, label: str) -> type:
    module_name, _, class_name = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        extra = _EXTRAS.get(label)
        if extra and err.name and not err.name.startswith("ste_bench"):
            raise ValueError(f"planner {label!r} needs `pip install -e .[{extra}]` (missing {err.name})") from None
        raise ValueError(f"cannot import module {module_name!r} for planner {label!r}: {err}") from None
    try:
        cls = getattr(module, class_name)
    except AttributeError:
        raise ValueError(f"module {module_name!r} has no class {class_name!r} (planner {label!r})") from None
    if not (isinstance(cls, type) and issubclass(cls, Planner)):
        raise ValueError(f"{target} is not a subclass of ste_bench.Planner")
    return cls


def planner_class(name_or_path: str) -> type:
    """The planner class for a registered name or a "pkg.mod:Class" path."""
    if name_or_path in _REGISTRY:
        return _import_target(_REGISTRY[name_or_path], name_or_path)
    if ":" in name_or_path:
        return _import_target(name_or_path, name_or_path)
    known = ", ".join(_REGISTRY) or "none"
    raise ValueError(
        f"unknown planner {name_or_path!r}: choose one of {known} (see `ste-bench list`), "
        "or give a 'package.module:Class' path"
    )


def make_planner(name_or_path: str, **config) -> Planner:
    """Instantiate a planner by registered name or "pkg.mod:Class" path, with keyword config."""
    cls = planner_class(name_or_path)
    try:
        return cls(**config)
    except TypeError as err:
        raise ValueError(f"planner {name_or_path!r} rejected its config {config}: {err}") from None


# Built-in planners.  Training-free ones first; learned ones need the `drl` extra.
register("random_heading", "ste_bench.baselines.reference:RandomHeading")
register("head_to_estimate", "ste_bench.baselines.reference:HeadToEstimate")
register("infotaxis", "ste_bench.baselines.infotaxis:Infotaxis")
register("entrotaxis", "ste_bench.baselines.entrotaxis:Entrotaxis")
register("cig_rl", "ste_bench.agents.cig_rl:CIGRL", extra="drl")
