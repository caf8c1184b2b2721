"""The planner interface: what a planner sees (``Task``, ``Observation``) and what it must do (``act``).

The runner owns the truth (source, noise) and the particle filter.  A planner sees only what a real
robot would have: the task description, its own position, its readings and the belief.  Adding a planner
is one subclass with one method::

    class GoNorth(Planner):
        name = "go_north"
        def act(self, obs):
            return math.pi / 2          # heading in radians, 0 = +x, pi/2 = +y

and ``ste-bench run --agent mypkg.mod:GoNorth --env 2`` runs it with no registration.

**Cessation.**  ``act`` may return ``STOP`` instead of a heading: the planner ends its own episode
there (e.g. AGDC's goal detection, ``ste_bench.agents.agdc``).  The runner makes no move, scores the
estimate of the belief the planner was just shown (the filter's weighted mean after the latest
reading) and records the reason ``"stopped"``; a stop counts as a declared estimate, so the episode
is a success when that estimate lies within the success radius (the episode rules,
``runner/stepper.py``).  A planner
that never returns ``STOP`` runs exactly as before.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Final

import numpy as np

from .belief.view import BeliefView
from .config_records import config_to_dict
from .sim.plume import PlumeParams
from .sim.sensor import SensorModel


class Stop:
    """The type of ``STOP``, the one value ``Planner.act`` may return instead of a heading ("stop
    now").  One instance exists; it pickles to that instance (planners run in worker processes) and
    is not a number, so it can never be mistaken for a heading."""

    _instance: ClassVar[Stop | None] = None

    def __new__(cls) -> Stop:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "STOP"

    def __reduce__(self) -> str:
        return "STOP"  # pickle by reference to the module global: the same object after a round trip


#: Returned by ``Planner.act`` to end the episode at this decision (cessation; see the module docstring).
STOP: Final[Stop] = Stop()


@dataclass(frozen=True)
class Task:
    """What the planner knows about an episode before it starts.

    Attributes:
        env_name: preset name (e.g. "env2").
        area: (x_min, x_max, y_min, y_max), m.
        step_length: distance of one move, m.
        max_steps: move limit of the episode.
        success_radius: evaluation success radius, m.
        plume: plume parameters the filter assumes (known, as in the paper).
        sensor: sensor noise model the filter assumes.
        n_particles: particle count of the filter.
        q_prior: (low, high) of the uniform prior on q.
        start: (2,) start position, m.
        convergence_metric, convergence_threshold: the stop rule the runner applies.
        boundary: the boundary rule (``envs.BOUNDARY_RULES``): "suite" (a move that would leave the
            area ends the episode as a failure) or "clip" (the position is clipped to the area's edge
            and the move counts, ``clip_to_area``).
    """

    env_name: str
    area: tuple[float, float, float, float]
    step_length: float
    max_steps: int
    success_radius: float
    plume: PlumeParams
    sensor: SensorModel
    n_particles: int
    q_prior: tuple[float, float]
    start: tuple[float, float]
    convergence_metric: str
    convergence_threshold: float
    boundary: str = "suite"

    def clip_to_area(self, x: float, y: float) -> tuple[float, float]:
        """(x, y) clipped to the closed search area, coordinate by coordinate (the "clip" boundary
        rule: Park's and Shi's public envs clip each coordinate at the border the same way)."""
        x0, x1, y0, y1 = self.area
        return min(max(float(x), x0), x1), min(max(float(y), y0), y1)

    def contains(self, x: float, y: float) -> bool:
        """True when (x, y) lies inside the closed search area."""
        x0, x1, y0, y1 = self.area
        return x0 <= x <= x1 and y0 <= y <= y1

    def next_position(self, position, heading: float) -> tuple[float, float]:
        """Where one move of ``step_length`` along ``heading`` (rad) from ``position`` lands (paper Eq. 9)."""
        return (
            float(position[0]) + self.step_length * math.cos(heading),
            float(position[1]) + self.step_length * math.sin(heading),
        )


@dataclass(frozen=True)
class Observation:
    """What the planner sees at one decision.

    Attributes:
        step: number of moves made so far (0 at the first decision).
        position: (2,) current position, m (read-only).
        reading: the latest sensor reading (at ``position``).
        positions: (T, 2) every sensing position so far, oldest first (read-only).
        readings: (T,) every reading so far (read-only).
        belief: the particle belief after the latest reading.
    """

    step: int
    position: np.ndarray
    reading: float
    positions: np.ndarray
    readings: np.ndarray
    belief: BeliefView


class MissingNameError(AttributeError):
    """Raised on reading ``name`` of a planner class that does not set it (there is no default)."""


class _RequiredName:
    """``Planner.name`` until a subclass sets it: there is no default name (two unnamed planners would
    share one results folder), so reading it raises ``MissingNameError`` naming the class and the fix."""

    def __get__(self, obj, owner=None):
        owner = type(obj) if owner is None else owner
        raise MissingNameError(f"planner class {owner.__module__}:{owner.__qualname__} has no `name`; set the class "
                             "attribute `name` (e.g. name = \"my_planner\"; it is the results folder name)")


def _episode_types() -> tuple[type, ...]:
    """What the runner hands a planner (kept by ``reset``, never its config): skipped by ``config()``."""
    return (Task, Observation, BeliefView, PlumeParams, SensorModel)


class Planner(abc.ABC):
    """Base class of every planner.  Implement ``act`` and set ``name``; override ``reset`` when state is kept.

    A planner with hyperparameters declares them: ``config_class`` (a dataclass) and ``config_attr``
    (the attribute ``__init__`` stores the instance in, ``"cfg"`` by default).  ``config()`` records
    that instance in every run manifest; ``--config KEY=VALUE`` is checked against its fields
    (``registry.config_fields``)::

        @dataclass(frozen=True)
        class GoStraightConfig:
            heading: float = 0.0

        class GoStraight(Planner):
            name = "go_straight"
            config_class = GoStraightConfig
            def __init__(self, **config):
                self.cfg = GoStraightConfig(**config)
            def act(self, obs):
                return self.cfg.heading
    """

    #: Registry key and results folder name; every concrete planner must set it (there is no default).
    name: ClassVar[str] = _RequiredName()  # type: ignore[assignment]
    #: Whether the planner must be trained before evaluation (see ``LearnedPlanner``).
    needs_training: ClassVar[bool] = False
    #: The dataclass of the planner's hyperparameters; ``None``: it has none (``config()`` is ``{}``).
    config_class: ClassVar[type | None] = None
    #: The instance attribute that holds the ``config_class`` instance.
    config_attr: ClassVar[str] = "cfg"

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        declared = cls.__dict__.get("config_class")
        if declared is not None and not (isinstance(declared, type) and dataclasses.is_dataclass(declared)):
            raise TypeError(f"planner {cls.__module__}:{cls.__qualname__} sets config_class = {declared!r}, which is "
                            "not a dataclass; declare the dataclass of its hyperparameters (or None)")

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        """Called once at the start of each episode, before the first ``act``."""
        self.task = task
        self.rng = rng

    @abc.abstractmethod
    def act(self, obs: Observation) -> float | Stop:
        """Return the next heading in radians (0 = +x, pi/2 = +y), or ``STOP`` to end the episode here.

        ``STOP`` (cessation): no move is made; the runner scores the estimate of ``obs.belief`` and
        records the reason ``"stopped"`` (a success when that estimate is within the success radius).
        The runner's own stop rule (convergence, step limit) still applies first at every decision.
        """

    def config(self) -> dict:
        """The planner's resolved hyperparameters, written into every run manifest.

        The declared config's record (``config_records.config_to_dict``: ``dataclasses.asdict``'s form,
        less the fields whose record rule leaves them out), or ``{}`` when it declares none.
        """
        cfg = self.config_object()
        return config_to_dict(cfg) if cfg is not None else {}

    def config_object(self):
        """The planner's ``config_class`` instance (``self.<config_attr>``), or None when it declares none.

        Raises:
            TypeError: the attribute does not hold an instance of the declared ``config_class``, or a
                planner that declares no ``config_class`` keeps a dataclass instance in ``config_attr``
                (its config would be missing from the manifests).
        """
        cls = type(self)
        where = f"{cls.__module__}:{cls.__qualname__}"
        value = self.__dict__.get(cls.config_attr)
        if cls.config_class is None:
            if _is_dataclass_instance(value) and not isinstance(value, _episode_types()):
                raise TypeError(f"planner {where} keeps a {type(value).__name__} in self.{cls.config_attr} but "
                                f"declares no config_class; set config_class = {type(value).__name__} so its "
                                "config is recorded and --config is checked")
            return None
        if not isinstance(value, cls.config_class):
            raise TypeError(f"planner {where} declares config_class = {cls.config_class.__name__} but "
                            f"self.{cls.config_attr} is {type(value).__name__}; store the config instance there "
                            "in __init__ (or point config_attr at the attribute that holds it)")
        return value


def _is_dataclass_instance(value) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


class LearnedPlanner(Planner):
    """A planner trained before evaluation; budgets come from named profiles (smoke / short / paper)."""

    needs_training: ClassVar[bool] = True

    @abc.abstractmethod
    def learn(self, env_name: str, profile: str, out_dir: Path, seed: int = 0, progress: bool = True,
              empty_buffer: bool = False) -> Path:
        """Train on the env's training branch of scenarios under a named budget profile.

        Args:
            env_name: a preset name, alias or .toml path.
            profile: a training profile name (``smoke``, ``short``, ``paper``).
            out_dir: results root; the training folder is made under ``out_dir/train/``.
            seed: training seed (selects the train-branch scenario stream and the learner's seed).
            progress: show a progress bar when stderr is a terminal.
            empty_buffer: resume an interrupted training whose replay buffer is gone (recorded in its
                manifest); without it such a folder is refused.

        Returns:
            The training folder (model, manifest, training log); an interrupted one is resumed.
        """

    @abc.abstractmethod
    def save(self, path: Path) -> None:
        """Write the trained model and its manifest under ``path``."""

    @classmethod
    @abc.abstractmethod
    def load(cls, path: Path) -> LearnedPlanner:
        """Load a model written by ``save``; a corrupt file raises ValueError naming the fix."""


#: Candidate offsets per full turn of ``nearest_feasible_heading``'s search (0.1 degree apart).
FEASIBLE_GRID = 3600
#: Angular precision (rad) of the boundary it returns, and the margin within which two sides tie.
FEASIBLE_TOL = 1e-12
FEASIBLE_TIE = 1e-9


def nearest_feasible_heading(task, position, heading: float) -> float:
    """The heading closest in angle to ``heading`` whose move stays inside ``task``'s area.

    The rule (the ``feasible`` evaluation option of ``SB3Planner``, ``head_to_estimate``'s ``stay_inside``):

    1. a heading whose move of ``task.step_length`` lands inside the closed area is returned unchanged;
    2. otherwise search both ways round the circle, counter-clockwise (``heading + d``) and clockwise
       (``heading - d``), for the first feasible offset on a grid of ``2 pi / FEASIBLE_GRID`` steps,
       then bisect between that offset and the infeasible one before it down to ``FEASIBLE_TOL``;
       the feasible end of the bracket is that side's heading, so it is the edge of the feasible arc
       (the closest feasible heading, to 1e-12 rad) and it is feasible by the runner's own test;
    3. the side with the smaller offset wins; counter-clockwise on a tie (within ``FEASIBLE_TIE``);
    4. when no heading stays inside (an area narrower than one step), ``heading`` is returned unchanged
       and the episode ends ``out_of_area`` as without the option.

    Feasibility is ``task.contains(*task.next_position(position, h))``, the runner's test, bit for
    bit.  The grid only has to be finer than the narrowest feasible arc: inside an area whose sides
    are at least two steps long that arc is at least 90 degrees (at a corner).  The result is
    ``heading +- d`` (not wrapped to (-pi, pi]).
    """

    def inside(h: float) -> bool:
        return task.contains(*task.next_position(position, h))

    if inside(heading):
        return heading
    grid = 2.0 * math.pi / FEASIBLE_GRID
    best: tuple[float, float] | None = None  # (offset, heading)
    for sign in (1.0, -1.0):  # counter-clockwise first: it keeps a tie
        for k in range(1, FEASIBLE_GRID // 2 + 1):
            if inside(heading + sign * k * grid):
                lo, hi = (k - 1) * grid, k * grid  # offsets: lo infeasible, hi feasible
                while hi - lo > FEASIBLE_TOL:
                    mid = 0.5 * (lo + hi)
                    if inside(heading + sign * mid):
                        hi = mid
                    else:
                        lo = mid
                if best is None or hi < best[0] - FEASIBLE_TIE:
                    best = (hi, heading + sign * hi)
                break
    return heading if best is None else best[1]
