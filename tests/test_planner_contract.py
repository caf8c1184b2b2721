"""`check_planner` runs over every registered training-free planner, and catches broken planners."""

import math

import pytest

from ste_bench import Planner, check_planner, make_planner, registered
from ste_bench.registry import planner_class

TRAINING_FREE = [n for n in registered() if not planner_class(n).needs_training]


@pytest.mark.parametrize("name", TRAINING_FREE)
def test_every_registered_training_free_planner_passes_the_contract(name):
    check_planner(make_planner(name))


class ReturnsNaN(Planner):
    name = "returns_nan"

    def act(self, obs):
        return math.nan


class UsesGlobalRandomness(Planner):
    name = "global_random"
    _calls = 0

    def act(self, obs):
        UsesGlobalRandomness._calls += 1
        return float(UsesGlobalRandomness._calls)


@pytest.mark.parametrize("planner", [ReturnsNaN(), UsesGlobalRandomness()])
def test_broken_planners_fail_the_contract(planner):
    with pytest.raises((AssertionError, ValueError)):
        check_planner(planner)
