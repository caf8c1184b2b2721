"""One episode of source term estimation, the loop of Sec. V-A of the CIG-RL paper.

The runner owns the truth (source, plume, noise) and the particle filter; the planner only turns
observations into headings.  One episode:

1. sense at the start position and update the filter;
2. if the filter's convergence statistic (``env.convergence_metric``) is below
   ``env.convergence_threshold``: stop, reason ``"converged"``;
3. if ``env.max_steps`` moves have been made: stop, reason ``"max_steps"``;
4. ask the planner for a heading (timed: the decision time);
5. if the planner returned ``planner.STOP`` (cessation: the planner ends its own episode, e.g. AGDC's
   goal detection): stop, reason ``"stopped"`` (no move; the estimate of the belief it was shown is
   scored);
6. if a move of ``step_length`` along it would leave the area: under the suite's boundary rule
   (``env.boundary = "suite"``, the default) stop, reason ``"out_of_area"`` (the agent does not move);
   under ``"clip"`` the position is clipped to the area's edge (``Task.clip_to_area``) and the move
   counts; then move, sense, update the filter and go to 2.

Convergence is checked before the step limit, so an episode whose 300th reading converges the filter
counts as converged; both are checked before the planner is asked, so a planner can stop only an
episode that the runner's own rule would have continued.

Success (column ``success``) is ``declared and error_m <= env.success_radius``, where an episode
*declares* its estimate when the filter converged (``converged``) or the planner stopped
(``"stopped"``; ``converged`` stays False there, it is the filter's test): an episode that ran out of
steps or left the area did not declare an estimate, so it is not counted as a success even when its
final mean happens to lie near the source.  A planner that never returns ``STOP`` gives the rows it
gave before cessation existed, bit for bit.  The paper's text ("the distance between the estimated
and true source is within 1 m") can also be read as ignoring convergence; ``error_m`` is stored in
every row so that criterion (or any other radius) can be computed post hoc.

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

from .._arrays import readonly_view
from ..belief.particle_filter import ParticleFilter
from ..belief.view import BeliefView
from ..envs import EnvSpec
from ..errors import PlannerError  # noqa: F401 (raised here; importable from here as before)
from ..planner import STOP, Observation, Planner, Stop, Task
from ..sim.mismatch import TruePlume, assumed_plume
from ..sim.plume import concentration_at
from ..sim.scenario import Scenario
from ..sim.sensor import SensorModel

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
#: The reasons whose estimate is declared (and so can be a success): the filter's stop rule and the
#: planner's own stop (``planner.STOP``).
DECLARED_REASONS: tuple[str, ...] = ("converged", "stopped")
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


def make_sensor(env: EnvSpec) -> SensorModel:
    """The sensor model of ``env`` (Eq. 2); readings are not clipped at 0 (the paper's model)."""
    return SensorModel(sigma_env=env.sigma_env, beta=env.beta)


def make_task(env: EnvSpec, scenario: Scenario) -> Task:
    """What the planner is told about ``scenario`` under ``env`` (no source position, no noise draws).
    ``Task.plume`` is the plume the filter assumes: the true one unless the env sets a model mismatch
    (``sim/mismatch.py``)."""
    return Task(
        env_name=env.name,
        area=env.area,
        step_length=env.step_length,
        max_steps=env.max_steps,
        success_radius=env.success_radius,
        plume=assumed_plume(env, scenario),
        sensor=make_sensor(env),
        n_particles=env.n_particles,
        q_prior=env.q_prior,
        start=(scenario.start_x, scenario.start_y),
        convergence_metric=env.convergence_metric,
        convergence_threshold=env.convergence_threshold,
        boundary=env.boundary,
    )


def make_filter(task: Task, rng: np.random.Generator) -> ParticleFilter:
    """The particle filter of an episode of ``task`` (its prior, plume and sensor), drawing from ``rng``."""
    return ParticleFilter(task.n_particles, task.area, task.q_prior, task.plume, task.sensor, rng)


def read_sensor(scenario: Scenario, k, sensor: SensorModel, rng: np.random.Generator, x: float, y: float) -> float:
    """One noisy reading (Eq. 2) of the scenario's true plume at (x, y); ``k`` = the true plume's
    ``constants()`` at this reading (``TruePlume.constants``)."""
    c = float(concentration_at(x, y, scenario.xs, scenario.ys, scenario.q, k))
    return sensor.sample(c, rng)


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
    noise_rng, filter_rng, planner_rng = scenario.episode_rngs()
    pf = make_filter(task, filter_rng)
    if truth is None:
        truth = TruePlume(scenario)
    limit = task.max_steps if move_limit is None else min(move_limit, task.max_steps)

    def sense(x: float, y: float, t: int) -> tuple[float, bool]:
        z = read_sensor(scenario, truth.constants(t), task.sensor, noise_rng, x, y)
        return z, bool(pf.update((x, y), z))

    x, y = float(scenario.start_x), float(scenario.start_y)
    z, resampled = sense(x, y, 0)
    n_resamples = int(resampled)
    _call_user(planner, "reset", scenario, 0, task, planner_rng)
    times_ns: list[int] = []
    steps = 0
    while True:
        # One view per step: its moments, computed once for the stop rule, serve the planner too.
        belief = pf.view()
        stat = float(belief.convergence_stat(task.convergence_metric))
        if observer is not None:
            observer(steps, (x, y), z, belief)
        if stat < task.convergence_threshold:
            reason = "converged"
            break
        if steps >= limit:
            reason = "max_steps"
            break
        obs = Observation(
            step=steps,
            position=readonly_view((x, y), dtype=np.float64),
            reading=z,
            positions=readonly_view(pf.positions, dtype=np.float64),
            readings=readonly_view(pf.readings, dtype=np.float64),
            belief=belief,
        )
        t0 = time.perf_counter_ns()
        raw = _call_user(planner, "act", scenario, steps, obs)
        times_ns.append(time.perf_counter_ns() - t0)
        if raw is STOP:  # cessation: no move; the estimate of the belief just shown is scored below
            if headings is not None:
                headings.append(STOP)
            reason = "stopped"
            break
        h = _heading(planner, raw, scenario, steps)
        if headings is not None:
            headings.append(h)
        nx, ny = task.next_position((x, y), h)
        if not task.contains(nx, ny):
            if task.boundary != "clip":
                reason = "out_of_area"
                break
            nx, ny = task.clip_to_area(nx, ny)  # the "clip" rule: the move counts, ending on the edge
        x, y = nx, ny
        steps += 1
        z, resampled = sense(x, y, steps)
        n_resamples += int(resampled)
    est = np.asarray(pf.estimate(), dtype=np.float64)
    return {
        "reason": reason,
        "steps": steps,
        "final_stat": stat,
        "est": (float(est[0]), float(est[1])),
        "n_resamples": n_resamples,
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
