"""The lazy planner registry and path loading."""

import pytest

from ste_bench import Planner, make_planner, register, registered
from ste_bench.registry import planner_class


class NotAPlanner:
    pass


class Eastward(Planner):
    name = "eastward"

    def act(self, obs):
        return 0.0


def test_builtin_reference_planners_are_registered():
    names = registered()
    assert "random_heading" in names and "head_to_estimate" in names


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
