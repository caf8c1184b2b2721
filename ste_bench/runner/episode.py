"""One episode of source term estimation, the loop of Sec. V-A of the CIG-RL paper, and its result row.

The runner owns the truth (source, plume, noise) and the particle filter; the planner only turns
observations into headings.  The episode's rules (first reading, convergence before the step limit,
the agent's stop, the boundary rule, the declared estimate and success) are stated once, in
``runner/stepper.py``, whose ``EpisodeStepper`` carries them out here and in the training env alike.
This module adds what evaluation needs: the planner's calls (timed: the decision time, its errors
named), the observer of ``runner/trace.py`` and the row (``ROW_COLUMNS``).

A planner that never returns ``STOP`` gives the rows it gave before cessation existed, bit for bit.
The paper's text ("the distance between the estimated and true source is within 1 m") can also be read
as ignoring convergence; ``error_m`` is stored in every row so that criterion (or any other radius) can
be computed post hoc.

Determinism: every random draw comes from ``Scenario.episode_rngs()`` (noise, filter, planner), so a
row depends only on its scenario, the env spec and the planner; only the timing columns
(``TIMING_COLUMNS``) differ between runs.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable

import numpy as np

from ..belief.view import BeliefView
from ..envs import EnvSpec
from ..errors import PlannerError  # noqa: F401 (raised here; importable from here as before)
from ..planner import STOP, Planner, Stop, Task
from ..sim.mismatch import TruePlume
from ..sim.scenario import Scenario
from .stepper import (  # noqa: F401 (the episode's building blocks, importable from here as before)
    DECLARED_REASONS,
    OUTSIDE,
    EpisodeStepper,
    make_filter,
    make_sensor,
    make_task,
    read_sensor,
)

#: Columns of one result row, in file order.
ROW_COLUMNS: tuple[str, ...] = (
    "planner",
    "env",
    "env_version",
    "variant",
    "scenario_id",
    "episode_seed",
    "success",
    "converged",
    "error_m",
    "est_x",
    "est_y",
    "steps",
    "distance_m",
    "reason",
    "final_stat",
    "n_resamples",
    "n_decisions",
    "decision_time_mean_s",
    "decision_time_p95_s",
    "decision_time_max_s",
    "wall_time_s",
)
#: Columns that measure time and so differ between runs; every other column is bit-for-bit repeatable.
TIMING_COLUMNS: tuple[str, ...] = (
    "decision_time_mean_s",
    "decision_time_p95_s",
    "decision_time_max_s",
    "wall_time_s",
)
#: Termination reasons, in the order the loop checks them.
REASONS: tuple[str, ...] = ("converged", "max_steps", "stopped", "out_of_area")
#: ``observer(step, (x, y), reading, belief)``: called once per step of ``_loop`` (see there).
Observer = Callable[[int, tuple[float, float], float, BeliefView], None]


def _who(planner: Planner) -> str:
    cls = type(planner)
    return f"planner {planner.name!r} ({cls.__module__}:{cls.__qualname__})"


def _call_user(planner: Planner, method: str, scenario: Scenario, step: int, *args):
    """Call ``planner.<method>(*args)``; any exception becomes a ``PlannerError`` that says where.  So does
    ``sys.exit()`` (``SystemExit``): a planner's exit is its failure, never the run's silent end nor,
    in a worker process, a lost worker."""
    try:
        return getattr(planner, method)(*args)
    except SystemExit as err:
        raise PlannerError(f"{_who(planner)}.{method}() called sys.exit({err.code!r}); a planner must raise an "
                           f"exception instead (scenario {scenario.scenario_id}, step {step})") from err
    except Exception as err:
        raise PlannerError(f"{_who(planner)}.{method}() raised {type(err).__name__}: {err} "
                           f"(scenario {scenario.scenario_id}, step {step})") from err


def _heading(planner: Planner, raw, scenario: Scenario, step: int) -> float:
    """Validate a planner's return value: a finite real number of radians."""
    where = f"(scenario {scenario.scenario_id}, step {step}); act() must return a finite heading in radians"
    try:
        h = float(raw)
    except (TypeError, ValueError):
        raise PlannerError(f"{_who(planner)}.act() returned {raw!r:.60} {where}") from None
    if not math.isfinite(h):
        raise PlannerError(f"{_who(planner)}.act() returned a non-finite heading {h!r} {where}")
    return h


def _loop(planner: Planner, task: Task, scenario: Scenario, headings: list[float | Stop] | None = None,
          move_limit: int | None = None, observer: Observer | None = None, truth: TruePlume | None = None
          ) -> dict:
    """Run the episode loop; returns the raw outcome (see ``run_episode`` for the row).

    ``headings``, when given, receives every value ``act`` returned, in order: the headings, then
    ``STOP`` when the planner stopped the episode (``checker.run_probe_headings``).

    ``observer(step, (x, y), reading, belief)``, when given, is called once per step (step 0 = the
    start, after its reading) with the step's ``BeliefView``, before the stop rule acts on it and
    outside the timed ``act`` call; it draws nothing and changes nothing (``runner/trace.py``).

    ``truth`` makes the readings (``run_episode`` passes the env's, with its meander if any); None: the
    scenario's own plume at every step.
    """
    ep = EpisodeStepper(task, scenario, truth if truth is not None else TruePlume(scenario))
    _call_user(planner, "reset", scenario, 0, task, ep.planner_rng)
    times_ns: list[int] = []
    while True:
        if observer is not None:
            observer(ep.steps, (ep.x, ep.y), ep.reading, ep.belief)
        reason = ep.end_reason(move_limit)
        if reason is not None:
            break
        obs = ep.observation()
        t0 = time.perf_counter_ns()
        raw = _call_user(planner, "act", scenario, ep.steps, obs)
        times_ns.append(time.perf_counter_ns() - t0)
        if raw is STOP:  # cessation: no move; the estimate of the belief just shown is scored below
            if headings is not None:
                headings.append(STOP)
            reason = "stopped"
            break
        h = _heading(planner, raw, scenario, ep.steps)
        if headings is not None:
            headings.append(h)
        nx, ny, where = ep.landing(h)
        if where == OUTSIDE:
            reason = "out_of_area"
            break
        ep.move_to(nx, ny)
    est = np.asarray(ep.pf.estimate(), dtype=np.float64)
    return {
        "reason": reason,
        "steps": ep.steps,
        "final_stat": ep.final_stat,
        "est": (float(est[0]), float(est[1])),
        "n_resamples": ep.n_resamples,
        "times_ns": times_ns,
    }


def run_episode(planner: Planner, env: EnvSpec, scenario: Scenario, variant: str = "default",
                observer: Observer | None = None) -> dict:
    """Run one episode of ``planner`` on ``scenario`` under ``env``; returns one result row.

    ``observer``: see ``_loop``; the row is the same with or without one (only its timing columns
    vary, as between any two runs).

    Returns a dict with the keys of ``ROW_COLUMNS``: distances and errors in m, times in s,
    ``steps`` = moves made, ``distance_m`` = steps * step_length, ``n_decisions`` = calls of ``act``
    (steps, plus one when the episode ended on an out-of-area heading or on ``STOP``); ``success`` =
    the reason is one of ``DECLARED_REASONS`` and ``error_m <= env.success_radius``.  Decision-time columns are NaN
    when the planner was never asked (the filter converged on the first reading).

    Raises:
        PlannerError: the planner raised, or returned something that is not a finite heading.
    """
    t_start = time.perf_counter()
    task = make_task(env, scenario)
    out = _loop(planner, task, scenario, observer=observer, truth=TruePlume(scenario, env))
    est_x, est_y = out["est"]
    error = math.hypot(est_x - scenario.xs, est_y - scenario.ys)
    converged = out["reason"] == "converged"
    declared = out["reason"] in DECLARED_REASONS
    t = np.asarray(out["times_ns"], dtype=np.float64) * 1e-9
    nan = float("nan")
    return {
        "planner": planner.name,
        "env": env.name,
        "env_version": env.version,
        "variant": variant,
        "scenario_id": scenario.scenario_id,
        "episode_seed": scenario.episode_seed,
        "success": bool(declared and error <= env.success_radius),
        "converged": converged,
        "error_m": error,
        "est_x": est_x,
        "est_y": est_y,
        "steps": out["steps"],
        "distance_m": out["steps"] * env.step_length,
        "reason": out["reason"],
        "final_stat": out["final_stat"],
        "n_resamples": out["n_resamples"],
        "n_decisions": int(t.size),
        "decision_time_mean_s": float(t.mean()) if t.size else nan,
        "decision_time_p95_s": float(np.percentile(t, 95)) if t.size else nan,
        "decision_time_max_s": float(t.max()) if t.size else nan,
        "wall_time_s": time.perf_counter() - t_start,
    }


def warm_up(planner: Planner, env: EnvSpec, scenario: Scenario, moves: int = 2) -> None:
    """Run the first ``moves`` moves of ``scenario`` and discard them, so the JIT compilation of the
    filter's and the planner's kernels is not timed as the first episode's decision time.

    The warm-up drives a deep copy of ``planner``, so the planner itself sees no extra episode, and
    every episode draws fresh generators from its own scenario: results are unaffected.
    """
    _loop(copy.deepcopy(planner), make_task(env, scenario), scenario, move_limit=moves)
