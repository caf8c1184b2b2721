"""ste-bench: a benchmark suite for source term estimation (STE) planners.

The public surface: ``Planner`` / ``LearnedPlanner`` / ``Task`` / ``Observation`` / ``STOP`` (the
planner interface; ``act`` may return ``STOP`` to end its own episode), ``register`` /
``make_planner`` (the registry), ``load_env`` (env presets) and ``check_planner`` (the contract
test).  Importing this package never imports torch (nor gymnasium); it makes the training env
available as ``gymnasium.make("ste_bench/STE-v0", env="env1")`` once gymnasium is imported
(``gym_registration.py`` says how and why).
"""

import importlib as _importlib

from . import gym_registration as _gym_registration
from .envs import EnvSpec, load_env

__version__ = "0.1.0"

_gym_registration.install()

#: Names served lazily (PEP 562) -> the submodule defining them.  The planner interface pulls in Numba
#: and the kernels (~0.7 s of CPU), which a CLI command refused for a bad env or option never needs: it
#: answers in a fraction of that.  ``from ste_bench import Planner`` works as before.
_LAZY = {"check_planner": "checker", "STOP": "planner", "LearnedPlanner": "planner", "Observation": "planner",
         "Planner": "planner", "Task": "planner", "make_planner": "registry", "register": "registry",
         "registered": "registry"}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later lookups skip this hook
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})

__all__ = [
    "EnvSpec",
    "LearnedPlanner",
    "Observation",
    "Planner",
    "STOP",
    "Task",
    "__version__",
    "check_planner",
    "load_env",
    "make_planner",
    "register",
    "registered",
]
