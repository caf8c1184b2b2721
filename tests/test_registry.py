"""The lazy planner registry and path loading."""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest

from ste_bench import Planner, make_planner, register, registered, registry
from ste_bench.registry import (
    PlannerConfigError,
    PlannerSpec,
    UserCodeError,
    planner_class,
    planner_spec,
    planner_specs,
)


class NotAPlanner:
    pass


class Eastward(Planner):
    name = "eastward"

    def act(self, obs):
        return 0.0


def test_builtin_reference_planners_are_registered():
    names = registered()
    assert "random_heading" in names and "head_to_estimate" in names


def test_the_registry_is_one_frozen_spec_per_name():
    specs = planner_specs()
    assert specs["cig_rl"] == PlannerSpec(name="cig_rl", target="ste_bench.agents.cig_rl:CIGRL", extra="drl")
    assert specs["infotaxis"].extra is None and specs["infotaxis"].class_name == "Infotaxis"
    assert specs["infotaxis"].module == "ste_bench.baselines.infotaxis"
    assert all(name == spec.name for name, spec in specs.items())
    assert registered() == {name: spec.target for name, spec in specs.items()}
    assert list(registered()) == sorted(registered())
    assert planner_spec("agdc") is specs["agdc"]
    with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign to field 'target'"):
        specs["agdc"].target = "elsewhere:Cls"
    with pytest.raises(ValueError, match="unknown planner 'no_such_planner': choose one of .*ste-bench list"):
        planner_spec("no_such_planner")


def test_a_missing_extra_names_the_pip_extra(tmp_path, monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))  # the registration ends with the test
    mod = _write_module(tmp_path, monkeypatch, "reg_needs_extra", "import no_such_extra_dependency_xyz\n")
    register("needs_extra_test", f"{mod}:Anything", extra="fancy")
    register("needs_extra_test", f"{mod}:Anything")  # the same target again: allowed, the extra stays
    assert planner_spec("needs_extra_test").extra == "fancy"
    with pytest.raises(ValueError, match=r"planner 'needs_extra_test' needs `pip install -e \.\[fancy\]` "
                                         r"\(missing no_such_extra_dependency_xyz\)"):
        planner_class("needs_extra_test")
    with pytest.raises(UserCodeError, match="failed to import"):  # by path: no extra is known
        planner_class(f"{mod}:Anything")


def test_every_registered_planner_sets_its_own_name():
    for name in registered():
        cls = planner_class(name)  # a planner whose extra is missing raises, naming `pip install -e .[extra]`
        assert cls.name == name, f"planner {name!r} ({registered()[name]}) has name {cls.name!r}"


def test_unknown_planner_error_names_the_fix():
    with pytest.raises(ValueError, match="ste-bench list"):
        make_planner("no_such_planner")


def test_path_loading_of_an_unregistered_planner():
    cls = planner_class("tests.test_registry:Eastward")
    assert cls is Eastward
    assert make_planner("tests.test_registry:Eastward").act(None) == 0.0


@pytest.mark.parametrize(
    "target, message",
    [
        ("tests.test_registry:NotAPlanner", "not a subclass"),
        ("tests.test_registry:Missing", "has no class"),
        ("no_such_module_xyz:Thing", "cannot import"),
    ],
)
def test_bad_paths_are_clear_errors(target, message):
    with pytest.raises(ValueError, match=message):
        planner_class(target)


def test_register_validates_and_refuses_silent_overwrite():
    with pytest.raises(ValueError, match="lower_snake_case"):
        register("Bad-Name", "a.b:C")
    with pytest.raises(ValueError, match="package.module:Class"):
        register("fine_name", "no_colon")
    register("eastward_test", "tests.test_registry:Eastward")
    with pytest.raises(ValueError, match="already registered"):
        register("eastward_test", "tests.test_registry:NotAPlanner")


def test_bad_config_is_a_clear_error():
    with pytest.raises(ValueError, match="rejected its config"):
        make_planner("random_heading", no_such_option=1)


# ----------------------------------------------------------------------------- bad input and user code

class InitRaises(Planner):
    name = "init_raises"

    def __init__(self):
        raise RuntimeError("boom")

    def act(self, obs):
        return 0.0


class EscapeName(Eastward):
    name = "../../escape"


class EmptyName(Eastward):
    name = ""


class NoAct(Planner):
    name = "no_act"


class Unnamed(Planner):
    """Sets no ``name``: there is no default, so it is refused."""

    def act(self, obs):
        return 0.0


@dataclass(frozen=True)
class TypedConfig:
    count: int = 3
    scale: float = 1.0
    limit: float = math.inf  # a non-finite default: inf is allowed here
    label: str = "x"
    flag: bool = False
    pair: tuple[float, float] = (0.0, 1.0)
    maybe: int | None = None


class Typed(Planner):
    name = "typed"
    config_class = TypedConfig

    def __init__(self, **config):
        self.cfg = TypedConfig(**config)

    def act(self, obs):
        return 0.0


class Keywords(Planner):
    name = "keywords"

    def __init__(self, steps: int = 1, path: str | None = None):
        self.steps, self.path = steps, path

    def act(self, obs):
        return 0.0


@pytest.mark.parametrize(
    "target, message",
    [
        (":", "planner ':' has no module name before ':'"),
        ("mod:", "planner 'mod:' has no class name after ':'"),
        (":Cls", "planner ':Cls' has no module name"),
        ("a..b:C", "'a..b' is not a dotted module name"),
        (".rel:C", "'.rel' is not a dotted module name"),
        ("tests.test_registry:Not-A-Class", "is not a class name"),
        ("tests.test_registry:NoAct", "is abstract (it does not implement act)"),
        ("tests.test_registry:math", "not a subclass of ste_bench.Planner (found a module)"),
    ],
)
def test_malformed_targets_are_one_line_value_errors(target, message):
    with pytest.raises(ValueError, match=target.replace(".", r"\.")) as info:
        make_planner(target)
    assert message in str(info.value) and not isinstance(info.value, UserCodeError)


def _write_module(tmp_path, monkeypatch, name, text):
    (tmp_path / f"{name}.py").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    return name


def test_a_module_that_raises_at_import_is_user_code(tmp_path, monkeypatch):
    mod = _write_module(tmp_path, monkeypatch, "reg_raises_at_import", "raise ZeroDivisionError('at import')\n")
    with pytest.raises(UserCodeError, match=f"module {mod} failed to import: ZeroDivisionError: at import") as info:
        planner_class(f"{mod}:Anything")
    msg = str(info.value)
    assert msg.startswith(f"planner {mod}:Anything: module {mod} failed to import: ZeroDivisionError: at import; "
                          "fix the module")
    assert "--debug" in msg and isinstance(info.value.__cause__, ZeroDivisionError)


def test_a_module_with_a_syntax_error_is_user_code(tmp_path, monkeypatch):
    mod = _write_module(tmp_path, monkeypatch, "reg_bad_syntax", "def broken(:\n    pass\n")
    with pytest.raises(UserCodeError, match=f"{mod}:Anything: module {mod} failed to import: SyntaxError: .*line 1"):
        planner_class(f"{mod}:Anything")


def test_a_missing_dependency_inside_a_module_is_user_code_not_a_bad_path(tmp_path, monkeypatch):
    mod = _write_module(tmp_path, monkeypatch, "reg_missing_dep", "import no_such_dependency_xyz\n")
    with pytest.raises(UserCodeError, match="ModuleNotFoundError: No module named 'no_such_dependency_xyz'"):
        planner_class(f"{mod}:Anything")
    with pytest.raises(ValueError, match="cannot import module 'tests.no_such_sub'"):
        planner_class("tests.no_such_sub:Anything")


def test_init_failure_names_module_class_and_exception():
    with pytest.raises(UserCodeError, match="InitRaises failed in __init__: RuntimeError: boom") as info:
        make_planner("tests.test_registry:InitRaises")
    assert str(info.value) == ("planner tests.test_registry:InitRaises failed in __init__: RuntimeError: boom; "
                               "fix the planner (rerun with --debug for the traceback)")
    assert isinstance(info.value.__cause__, RuntimeError)  # chained, so --debug can show it


@pytest.mark.parametrize("cls", ["EscapeName", "EmptyName"])
def test_unsafe_planner_names_are_refused(cls):
    with pytest.raises(UserCodeError, match=rf"planner name .* \(class tests.test_registry:{cls}\) is not a safe "
                                            "name.*set the class attribute `name`"):
        make_planner(f"tests.test_registry:{cls}")


def test_a_planner_without_a_name_is_refused_naming_the_fix():
    assert not hasattr(Planner, "name") and not hasattr(Unnamed, "name")  # no default name
    with pytest.raises(UserCodeError, match="Unnamed has no `name`; set the class attribute `name`") as info:
        make_planner("tests.test_registry:Unnamed")
    assert str(info.value) == ("planner class tests.test_registry:Unnamed has no `name`; set the class attribute "
                               "`name` (e.g. name = \"my_planner\"; it is the results folder name)")


@pytest.mark.parametrize(
    "config, message",
    [
        ({"count": 2.5}, "--config count: 2.5 must be an integer"),
        ({"count": 4.0}, "--config count: 4.0 must be an integer"),
        ({"count": "abc"}, "--config count: 'abc' (a string) must be an integer"),
        ({"count": True}, "--config count: true (a boolean) must be an integer"),
        ({"scale": math.nan}, "--config scale: nan must be a finite number"),
        ({"scale": "0.4"}, "--config scale: '0.4' (a string) must be a finite number"),
        ({"label": 3}, "--config label: 3 must be a string"),
        ({"flag": 1}, "--config flag: 1 must be true or false"),
        ({"pair": 1.0}, "--config pair: 1.0 must be a [list]"),
        ({"maybe": 1.5}, "--config maybe: 1.5 must be an integer"),
    ],
)
def test_config_values_are_checked_against_the_config_dataclass(config, message):
    with pytest.raises(PlannerConfigError, match=f"^--config {next(iter(config))}: ") as info:
        make_planner("tests.test_registry:Typed", **config)
    assert str(info.value).startswith(message) and "planner tests.test_registry:Typed" in str(info.value)


def test_good_config_values_pass_unchanged():
    p = make_planner("tests.test_registry:Typed", count=np.int64(5), scale=2, limit=math.inf, label="y",
                     flag=True, pair=[0.5, 2.0], maybe=None)
    assert p.cfg.count == 5 and p.cfg.scale == 2 and p.cfg.pair == [0.5, 2.0]
    assert make_planner("tests.test_registry:Keywords", steps=3, path=None).steps == 3
    with pytest.raises(PlannerConfigError, match="--config steps: 1.5 must be an integer"):
        make_planner("tests.test_registry:Keywords", steps=1.5)
    with pytest.raises(PlannerConfigError, match="--config path: 2 must be a string"):
        make_planner("tests.test_registry:Keywords", path=2)


@pytest.mark.parametrize("value", ["abc", math.nan, 4.5, 4.0])
def test_builtin_n_headings_must_be_an_integer(value):
    for name in ("infotaxis", "random_heading"):
        with pytest.raises(PlannerConfigError, match=f"--config n_headings: .* must be an integer .*planner {name}"):
            make_planner(name, n_headings=value)


def test_a_value_the_planner_itself_refuses_is_a_config_error_with_its_reason():
    with pytest.raises(PlannerConfigError, match="rejected its config .*ValueError: n_headings must be >= 0"):
        make_planner("random_heading", n_headings=-1)


def test_one_set_of_value_type_tests_serves_the_registry_the_configs_and_the_envs():
    import numpy as np

    from ste_bench import config_values, envs, registry
    from ste_bench.agents.common import configs

    for module in (envs, registry, configs):
        assert module.is_int is config_values.is_int and module.is_real is config_values.is_real
    assert config_values.is_bool(True) and config_values.is_bool(np.bool_(False)) and not config_values.is_bool(1)
    assert config_values.is_int(3) and config_values.is_int(np.int64(3)) and not config_values.is_int(True)
    assert config_values.is_real(2.5) and config_values.is_real(np.float32(1)) and not config_values.is_real(False)
    assert not config_values.is_int(2.0) and not config_values.is_real("1")
