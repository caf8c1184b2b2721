"""The planner contract test, ``check_planner``, and the short probe episode it runs.

Kept apart from the planner interface (``planner.py``) the way Gymnasium keeps its env checker in
``gymnasium.utils.env_checker``: the checker imports the interface and the runner, never the reverse, so
``planner.py`` depends on no part of the runner.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .envs import load_env
from .names import check_name
from .planner import STOP, MissingNameError, Planner, Stop, Task
from .runner.episode import _loop, make_task
from .sim.scenario import Scenario, frozen_eval_scenarios


def check_planner(planner: Planner, task: Task | None = None, n_steps: int = 5, seed: int = 0) -> None:
    """Contract test for a planner: raises AssertionError naming the first broken rule.

    Runs a short episode on env1's first eval scenario (or ``task``'s) through the real runner loop and
    checks that the planner sets a ``name`` (there is no default; ``check_planner_name``), that ``act``
    returns a finite float heading or ``STOP`` (cessation; it ends the probe, so it can only be the last
    value), that the planner does not write into the observation, and that two runs with the same seed
    give the same headings (and the same stop).

    Raises:
        AssertionError: a rule is broken (the message names it).
        ste_bench.runner.episode.PlannerError: ``act`` returned something that is not a finite heading.
    """
    assert isinstance(planner, Planner), f"{type(planner).__name__} must subclass ste_bench.Planner"
    check_planner_name(planner)
    first = run_probe_headings(planner, n_steps=n_steps, seed=seed, task=task)
    for h in first:
        if h is STOP:
            continue
        assert isinstance(h, float) and math.isfinite(h), f"act() must return a finite float or STOP, got {h!r}"
    again = run_probe_headings(planner, n_steps=n_steps, seed=seed, task=task)
    assert first == again, "the same seed must give the same headings (use the rng handed to reset)"


def check_planner_name(planner: Planner) -> str:
    """The planner's ``name`` when it sets one that is a safe path component; else AssertionError, one line.

    There is no default name: a class that sets none (``MissingNameError``), an empty name or one that
    is not a safe results-folder name (``names.check_name``) is refused, naming the class and the fix.
    """
    cls = type(planner)
    where = f"{cls.__module__}:{cls.__qualname__}"
    try:
        name = planner.name
    except MissingNameError as err:
        raise AssertionError(str(err)) from None
    try:
        check_name("planner name", name, where=f"class {where}")
    except ValueError as err:
        raise AssertionError(f"{err}; set the class attribute `name`") from None
    return name


def _probe_scenario(task: Task, seed: int) -> Scenario:
    """A deterministic truth for a caller-supplied task: source drawn uniformly from ``seed``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0x9B0BE,)))
    x0, x1, y0, y1 = task.area
    p = task.plume
    return Scenario(
        scenario_id=0,
        xs=float(rng.uniform(x0, x1)),
        ys=float(rng.uniform(y0, y1)),
        q=float(0.5 * (task.q_prior[0] + task.q_prior[1])),
        D=p.D, tau=p.tau, V=p.V, chi=p.chi,
        start_x=float(task.start[0]),
        start_y=float(task.start[1]),
        episode_seed=int(seed),
    )


def run_probe_headings(planner: Planner, n_steps: int = 5, seed: int = 0,
                       task: Task | None = None) -> list[float | Stop]:
    """Headings of a short episode (at most ``n_steps`` moves), for ``check_planner``; ``STOP`` last
    when the planner stopped the episode itself.

    Without ``task``: env1's first frozen eval scenario with its episode seed replaced by ``seed``.
    With ``task``: a source drawn from ``seed`` inside the task's area, q at the prior's midpoint.
    The episode may end early (convergence, out of area); the headings asked so far are returned.
    """
    if task is None:
        env = load_env("env1")
        scenario = dataclasses.replace(frozen_eval_scenarios(env)[0], episode_seed=int(seed))
        task = make_task(env, scenario)
    else:
        scenario = _probe_scenario(task, seed)
    headings: list[float | Stop] = []
    _loop(planner, task, scenario, headings=headings, move_limit=n_steps)
    return headings
