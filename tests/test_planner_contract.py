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

    def __init__(self, **config):
        self.knobs = KnobsConfig(**config)
        self.headings = [0.0, 1.0]

    def act(self, obs):
        return 0.0


class TwoDataclasses(KeepsConfigElsewhere):
    name = "two_dataclasses"

    def __init__(self, **config):
        super().__init__(**config)
        self.state = Other()


class SaysWhich(TwoDataclasses):
    name = "says_which"
    config_attr = "knobs"


class SaysWrong(TwoDataclasses):
    name = "says_wrong"
    config_attr = "headings"


class DeclaresItsClass(TwoDataclasses):
    name = "declares_its_class"
    config_class = KnobsConfig


def test_config_finds_the_one_dataclass_whatever_its_attribute_is_called():
    p = KeepsConfigElsewhere(speed=2.5)
    assert p.config() == {"speed": 2.5} and p.config_object() is p.knobs
    run_probe_headings(p, n_steps=2)  # reset keeps the Task (a dataclass): not the config
    assert p.config() == {"speed": 2.5}
    assert SaysWhich(speed=3.0).config() == {"speed": 3.0}
    assert DeclaresItsClass(speed=4.0).config() == {"speed": 4.0}  # config_class picks it out
    assert make_planner("tests.planners_for_tests:GoWest").config() == {}  # no dataclass: no config


def test_config_refuses_to_guess_between_two_dataclasses():
    with pytest.raises(TypeError, match="TwoDataclasses holds 2 dataclass instances") as info:
        TwoDataclasses().config()
    assert str(info.value) == (f"planner {__name__}:TwoDataclasses holds 2 dataclass instances (self.knobs, "
                               "self.state); set the class attribute config_attr to the one that is its config "
                               "(e.g. config_attr = 'knobs')")
    with pytest.raises(TypeError, match=r"sets config_attr = 'headings' but self.headings is list, not a "
                                        "dataclass instance; point config_attr at"):
        SaysWrong().config()
