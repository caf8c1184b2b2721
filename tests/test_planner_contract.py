"""`check_planner` runs over every registered planner, and catches broken planners.

Training-free planners are built with their defaults; a learned one is trained once per session with
the ``smoke`` profile (``tests/drl/smoke.py``, seconds) and loaded from that checkpoint.  Without the
``drl`` extra (which `make install` and CI install) the learned ones fail, saying so: never a silent skip.
"""

import dataclasses
import importlib.util
import math

import pytest

from ste_bench import Planner, check_planner, make_planner, registered
from ste_bench.checker import run_probe_headings
from ste_bench.registry import planner_class

from .drl.smoke import smoke_checkpoint

MISSING_DRL = [m for m in ("torch", "stable_baselines3", "gymnasium") if importlib.util.find_spec(m) is None]


@pytest.mark.parametrize("name", list(registered()))
def test_every_registered_planner_passes_the_contract(name, tmp_path_factory):
    cls = planner_class(name)  # a planner whose extra is missing raises, naming `pip install -e .[extra]`
    if cls.needs_training:
        assert not MISSING_DRL, (f"{name} is a learned planner and the drl extra is missing "
                                 f"({', '.join(MISSING_DRL)}): pip install -e '.[drl]'")
        planner = cls.load(smoke_checkpoint(tmp_path_factory, name))
    else:
        planner = make_planner(name)
    check_planner(planner)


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


@pytest.mark.parametrize("planner, error, message", [
    (ReturnsNaN(), ValueError, "returned a non-finite heading nan"),
    (UsesGlobalRandomness(), AssertionError, "the same seed must give the same headings"),
])
def test_broken_planners_fail_the_contract(planner, error, message):
    with pytest.raises(error, match=message):
        check_planner(planner)


# ----------------------------------------------------------------------------- name

class Unnamed(Planner):
    def act(self, obs):
        return 0.0


class SlashName(Unnamed):
    name = "a/b"


class NamedInInit(Unnamed):
    def __init__(self):
        self.name = "named_in_init"


def test_a_planner_without_a_name_fails_the_contract_in_one_line():
    with pytest.raises(AssertionError, match="Unnamed has no `name`; set the class attribute `name`") as info:
        check_planner(Unnamed())
    msg = str(info.value)
    assert msg == (f"planner class {__name__}:Unnamed has no `name`; set the class attribute `name` "
                   "(e.g. name = \"my_planner\"; it is the results folder name)")
    with pytest.raises(AssertionError, match=r"planner name 'a/b' \(class .*:SlashName\) is not a safe name.*"
                                             "set the class attribute `name`$"):
        check_planner(SlashName())
    check_planner(NamedInInit())  # an instance attribute is a name too


# ----------------------------------------------------------------------------- config()

@dataclasses.dataclass(frozen=True)
class KnobsConfig:
    """Attributes:
    speed: a made-up knob.
    """

    speed: float = 1.0


@dataclasses.dataclass(frozen=True)
class Other:
    size: int = 2


class KeepsConfigElsewhere(Planner):
    name = "keeps_config_elsewhere"
    config_class = KnobsConfig
    config_attr = "knobs"

    def __init__(self, **config):
        self.knobs = KnobsConfig(**config)
        self.state = Other()  # a second dataclass: the declaration says which one is the config
        self.headings = [0.0, 1.0]

    def act(self, obs):
        return 0.0


class PointsAtTheWrongAttribute(KeepsConfigElsewhere):
    name = "points_at_the_wrong_attribute"
    config_attr = "headings"


class DeclaresNothing(Planner):
    name = "declares_nothing"

    def __init__(self, **config):
        self.cfg = KnobsConfig(**config)

    def act(self, obs):
        return 0.0


def test_config_is_the_declared_class_in_the_declared_attribute():
    p = KeepsConfigElsewhere(speed=2.5)
    assert p.config() == {"speed": 2.5} and p.config_object() is p.knobs
    run_probe_headings(p, n_steps=2)  # reset keeps the Task (a dataclass): not the config
    assert p.config() == {"speed": 2.5}
    assert make_planner("tests.planners_for_tests:GoWest").config() == {}  # no config_class: no config
    assert make_planner("tests.planners_for_tests:ConstantHeading", heading=1.0).config() == {"heading": 1.0}


def test_a_config_that_is_not_where_its_declaration_says_is_refused():
    with pytest.raises(TypeError, match="declares config_class = KnobsConfig but self.headings") as info:
        PointsAtTheWrongAttribute().config()
    assert str(info.value) == (f"planner {__name__}:PointsAtTheWrongAttribute declares config_class = KnobsConfig "
                               "but self.headings is list; store the config instance there in __init__ (or point "
                               "config_attr at the attribute that holds it)")
    # a config kept but not declared would vanish from the manifests
    with pytest.raises(TypeError, match="declares no config_class") as info:
        DeclaresNothing(speed=2.0).config()
    assert str(info.value) == (f"planner {__name__}:DeclaresNothing keeps a KnobsConfig in self.cfg but declares "
                               "no config_class; set config_class = KnobsConfig so its config is recorded and "
                               "--config is checked")


def test_a_config_class_that_is_not_a_dataclass_is_refused_where_the_planner_is_defined():
    with pytest.raises(TypeError, match=r"sets config_class = <class 'dict'>, which is not a dataclass"):
        class DictConfig(Planner):
            name = "dict_config"
            config_class = dict

            def act(self, obs):
                return 0.0
