"""A lazy string registry of planners: short name -> ``PlannerSpec`` ("module:Class" and the pip extra).

Nothing is imported until a planner is asked for, so ``import ste_bench`` stays light (and never pulls
torch).  Unregistered planners load by path: ``make_planner("mypkg.mod:MyPlanner")``.

Every failure is a ``ValueError`` with one line that names the input and the fix:

* a malformed path (``":"``, ``"mod:"``, ``":Cls"``, ``"a..b:C"``), a module that does not exist, a
  missing class, a class that is not a ``Planner`` subclass or is abstract: ``ValueError``;
* a config value of the wrong type for the planner's config dataclass (``n_headings="abc"``, ``nan``
  for a float): ``PlannerConfigError`` naming ``--config KEY``;
* the planner's own code failing (its module raises at import or has a SyntaxError, ``__init__``
  raises, the class sets no ``name`` or one that is not a safe path component): ``UserCodeError``,
  naming the module, the class and the exception; the original exception is chained (``raise ...
  from err``) so ``--debug`` can print its traceback.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import numbers
import re
import types
import typing

from .config_values import is_bool, is_int, is_real
from .errors import UserCodeError
from .names import check_name
from .planner import MissingNameError, Planner

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_DEBUG_HINT = "rerun with --debug for the traceback"


@dataclasses.dataclass(frozen=True)
class PlannerSpec:
    """One registry entry: what ``register`` was told about a planner (nothing is imported).

    Attributes:
        name: the short registry key (lower_snake_case), e.g. ``"infotaxis"``.
        target: where the class lives, ``"package.module:Class"``.
        extra: the pip extra the planner's module needs (``"drl"`` for the learned planners), or None
            when the base install runs it; a missing dependency then says ``pip install -e .[extra]``.
    """

    name: str
    target: str
    extra: str | None = None

    @property
    def module(self) -> str:
        """The module part of ``target``."""
        return self.target.partition(":")[0]

    @property
    def class_name(self) -> str:
        """The class part of ``target``."""
        return self.target.partition(":")[2]


_REGISTRY: dict[str, PlannerSpec] = {}


class PlannerConfigError(ValueError):
    """A config value does not fit the planner's config (its dataclass field's type); names the key."""


def register(name: str, target: str, extra: str | None = None, overwrite: bool = False) -> None:
    """Register ``target`` ("package.module:Class") under the short ``name``.

    ``extra`` names the pip extra the planner needs (see ``PlannerSpec``).  Registering the same name
    again with the same ``target`` is allowed (an ``extra`` given then replaces the old one); another
    ``target`` raises ValueError unless ``overwrite=True``.
    """
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"planner name {name!r} must be lower_snake_case (letters, digits, _)")
    if not isinstance(target, str) or ":" not in target:
        raise ValueError(f"target {target!r} must look like 'package.module:Class'")
    old = _REGISTRY.get(name)
    if old is not None and not overwrite and old.target != target:
        raise ValueError(f"planner {name!r} is already registered as {old.target}; pass overwrite=True")
    if old is not None and old.target == target and not extra:
        extra = old.extra
    _REGISTRY[name] = PlannerSpec(name=name, target=target, extra=extra or None)


def registered() -> dict[str, str]:
    """A copy of the registry: name -> "module:Class", sorted by name."""
    return {name: spec.target for name, spec in sorted(_REGISTRY.items())}


def planner_specs() -> dict[str, PlannerSpec]:
    """A copy of the registry: name -> ``PlannerSpec``, sorted by name."""
    return dict(sorted(_REGISTRY.items()))


def planner_spec(name: str) -> PlannerSpec:
    """The ``PlannerSpec`` registered under ``name``; an unknown name raises ValueError naming the choices."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(_unknown(name)) from None


def _unknown(name_or_path) -> str:
    known = ", ".join(_REGISTRY) or "none"
    return (f"unknown planner {name_or_path!r}: choose one of {known} (see `ste-bench list`), "
            "or give a 'package.module:Class' path")


def _exc(err: BaseException) -> str:
    """``TypeName: message`` of an exception, on one line."""
    text = " ".join(str(err).split())
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def _split_target(target: str) -> tuple[str, str]:
    """``"pkg.mod:Cls"`` -> ``("pkg.mod", "Cls")``; raises ValueError naming what is wrong."""
    module_name, _, class_name = target.partition(":")
    example = "use 'package.module:Class' (e.g. tests.planners_for_tests:GoWest) or a name from `ste-bench list`"
    if not module_name.strip():
        raise ValueError(f"planner {target!r} has no module name before ':'; {example}")
    if not class_name.strip():
        raise ValueError(f"planner {target!r} has no class name after ':'; {example}")
    if not all(part.isidentifier() for part in module_name.split(".")):
        raise ValueError(f"planner {target!r}: {module_name!r} is not a dotted module name; {example}")
    if not class_name.isidentifier():
        raise ValueError(f"planner {target!r}: {class_name!r} is not a class name; {example}")
    return module_name, class_name


def _is_the_module(err: ModuleNotFoundError, module_name: str) -> bool:
    """True when the missing module is ``module_name`` itself or one of its parent packages."""
    parts = module_name.split(".")
    return err.name in {".".join(parts[: i + 1]) for i in range(len(parts))}


def _import_target(target: str, label: str) -> type:
    module_name, class_name = _split_target(target)
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        spec = _REGISTRY.get(label)
        extra = spec.extra if spec is not None else None
        if extra and err.name and not err.name.startswith("ste_bench"):
            raise ValueError(f"planner {label!r} needs `pip install -e .[{extra}]` (missing {err.name})") from None
        if _is_the_module(err, module_name):
            raise ValueError(f"cannot import module {module_name!r} for planner {label!r}: {err}; check the "
                             "module path, and that its folder is on PYTHONPATH") from None
        raise UserCodeError(f"planner {target}: module {module_name} failed to import: {_exc(err)}; install "
                            f"the missing module or fix the import ({_DEBUG_HINT})") from err
    except Exception as err:  # the module's own code raised, or it does not compile
        raise UserCodeError(f"planner {target}: module {module_name} failed to import: {_exc(err)}; fix the module "
                            f"({_DEBUG_HINT})") from err
    try:
        cls = getattr(module, class_name)
    except AttributeError:
        raise ValueError(f"module {module_name!r} has no class {class_name!r} (planner {label!r}); check the "
                         "spelling after ':'") from None
    if not (isinstance(cls, type) and issubclass(cls, Planner)):
        found = "a class that does not subclass it" if isinstance(cls, type) else f"a {type(cls).__name__}"
        raise ValueError(f"{target} is not a subclass of ste_bench.Planner (found {found}); point --agent at "
                         "a Planner subclass")
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(getattr(cls, "__abstractmethods__", ()))) or "act"
        raise ValueError(f"planner {target} is abstract (it does not implement {missing}); implement them")
    return cls


def planner_class(name_or_path: str) -> type:
    """The planner class for a registered name or a "pkg.mod:Class" path."""
    if isinstance(name_or_path, str) and name_or_path in _REGISTRY:
        return _import_target(_REGISTRY[name_or_path].target, name_or_path)
    if isinstance(name_or_path, str) and ":" in name_or_path:
        return _import_target(name_or_path, name_or_path)
    raise ValueError(_unknown(name_or_path))


# ----------------------------------------------------------------------------- config type checks

def config_fields(cls: type) -> dict[str, tuple[object, object]] | None:
    """The planner's config fields, ``{name: (annotation, default)}``, or None when unknown.

    The declared ``cls.config_class``'s fields; for a planner that declares none, the named keyword
    parameters of ``__init__`` (unless it takes only ``**config``).
    """
    config_class = cls.config_class if isinstance(cls, type) and issubclass(cls, Planner) else None
    if config_class is not None:
        return _dataclass_fields(config_class)
    if cls.__init__ is not object.__init__:
        try:
            sig = inspect.signature(cls.__init__)
            hints = typing.get_type_hints(cls.__init__)
        except Exception:  # an annotation that does not resolve: check nothing rather than guess
            return None
        named = {name: (hints.get(name, typing.Any), None if p.default is p.empty else p.default)
                 for name, p in sig.parameters.items()
                 if name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
        if named:
            return named
    return None


def _dataclass_fields(config_class: type) -> dict[str, tuple[object, object]] | None:
    try:
        hints = typing.get_type_hints(config_class)
    except Exception:
        return None
    return {f.name: (hints.get(f.name, typing.Any), None if f.default is dataclasses.MISSING else f.default)
            for f in dataclasses.fields(config_class)}


def _mismatch(annotation, value, default) -> str | None:
    """Why ``value`` does not fit ``annotation`` ("must be an integer"), or None when it fits / is unchecked."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None and type(None) in options:
            return None
        reasons = [_mismatch(a, value, default) for a in options if a is not type(None)]
        return None if any(r is None for r in reasons) else " or ".join(reasons)
    if annotation is bool:
        return None if is_bool(value) else "must be true or false"
    if annotation is int:
        ok = is_int(value)
        return None if ok else "must be an integer (a whole number without a decimal point)"
    if annotation is float:
        if not is_real(value):
            return "must be a finite number"
        default_finite = not isinstance(default, numbers.Real) or math.isfinite(default)
        return "must be a finite number" if default_finite and not math.isfinite(value) else None
    if annotation is str:
        return None if isinstance(value, str) else "must be a string"
    if annotation in (tuple, list) or origin in (tuple, list):
        return None if isinstance(value, (list, tuple)) else "must be a [list]"
    return None  # Any, a custom class, a nested config: the planner checks it


def check_planner_config(cls: type, config: dict, label: str) -> None:
    """Check each config value against the type of the planner's config field (``config_fields``).

    Integers stay integers (``2.5``, ``4.0``, ``"abc"`` and ``true`` are not an ``int`` field), a float
    field takes a finite int or float (``nan``/``inf`` only where the default is not finite), a str
    field a string, a bool field true/false.  Unknown keys are left to the planner (its TypeError).

    Raises:
        PlannerConfigError: naming ``--config KEY``, the value, the expected type and the planner.
    """
    from .envs import describe_value

    specs = config_fields(cls)
    if not specs:
        return
    for key, value in config.items():
        if key not in specs:
            continue
        annotation, default = specs[key]
        why = _mismatch(annotation, value, default)
        if why:
            kind = getattr(annotation, "__name__", str(annotation))
            raise PlannerConfigError(f"--config {key}: {describe_value(value)} {why} (planner {label}: {key} "
                                     f"is {kind})")


def make_planner(name_or_path: str, **config) -> Planner:
    """Instantiate a planner by registered name or "pkg.mod:Class" path, with keyword config.

    Raises:
        ValueError: unknown planner, bad path, not a Planner subclass.
        PlannerConfigError: a config value of the wrong type (see ``check_planner_config``).
        UserCodeError: the module or ``__init__`` raised, or the planner's ``name`` is unsafe.
    """
    cls = planner_class(name_or_path)
    where = f"{cls.__module__}:{cls.__qualname__}"
    check_planner_config(cls, config, name_or_path)
    try:
        planner = cls(**config)
    except (TypeError, ValueError) as err:
        if config:  # most likely the config: an unknown key, a value out of the planner's range
            raise PlannerConfigError(f"planner {name_or_path!r} rejected its config {config}: {_exc(err)}; "
                                     "check the --config keys and values") from err
        raise UserCodeError(f"planner {where} failed in __init__: {_exc(err)}; fix the planner "
                            f"({_DEBUG_HINT})") from err
    except Exception as err:
        raise UserCodeError(f"planner {where} failed in __init__: {_exc(err)}; fix the planner "
                            f"({_DEBUG_HINT})") from err
    try:
        name = planner.name
    except MissingNameError as err:  # the class sets no `name`: the message names the class and the fix
        raise UserCodeError(str(err)) from None
    except Exception as err:
        raise UserCodeError(f"planner {where}: reading its `name` raised {_exc(err)}; fix the planner "
                            f"({_DEBUG_HINT})") from err
    try:
        check_name("planner name", name, where=f"class {where}")
    except ValueError as err:
        raise UserCodeError(f"{err}; set the class attribute `name`") from None
    return planner


# Built-in planners.  Training-free ones first; learned ones need the `drl` extra.
register("random_heading", "ste_bench.baselines.reference:RandomHeading")
register("head_to_estimate", "ste_bench.baselines.reference:HeadToEstimate")
register("infotaxis", "ste_bench.baselines.infotaxis:Infotaxis")
register("entrotaxis", "ste_bench.baselines.entrotaxis:Entrotaxis")
register("space_aware_infotaxis", "ste_bench.baselines.space_aware_infotaxis:SpaceAwareInfotaxis")
register("dcee", "ste_bench.baselines.dcee:DCEE")
register("cig_rl", "ste_bench.agents.cig_rl:CIGRL", extra="drl")
register("pc_dqn", "ste_bench.agents.pc_dqn:PCDQN", extra="drl")
register("mvg_rddpg", "ste_bench.agents.mvg_rddpg:MVGRDDPG", extra="drl")
register("agdc", "ste_bench.agents.agdc:AGDC", extra="drl")
register("aid_rl", "ste_bench.agents.aid_rl:AIDRL", extra="drl")
register("gmm_ig_rl", "ste_bench.agents.gmm_ig_rl:GMMIGRL", extra="drl")
