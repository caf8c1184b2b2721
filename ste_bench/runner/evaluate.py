"""Evaluate one planner on a list of scenarios, in parallel, into a resumable results folder.

Parallelism: ``workers`` processes from the ``spawn`` context (the same on Linux, macOS and Windows,
and safe with Numba and threads).  Each worker builds the planner from its spec string once; episodes
are handed out in chunks; the parent writes the rows in scenario order (``imap`` is ordered), so the
file is the same for any worker count except the timing columns.  Each worker runs one thread
(NUMBA/OMP/MKL/OPENBLAS_NUM_THREADS=1): parallelism is across episodes, never inside one.

Only registered built-ins and ``module:Class`` paths reach the workers: a planner registered at run
time by the caller (``register(...)`` in a script) is not known in a fresh spawned process, so pass its
``module:Class`` path instead.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..envs import EnvSpec
from ..registry import make_planner
from ..sim.scenario import Scenario
from . import records
from .episode import run_episode, warm_up

THREAD_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


class Interrupted(Exception):
    """Ctrl-C during ``evaluate``: the rows written so far are kept."""

    def __init__(self, run_dir: Path, n_new: int):
        super().__init__(f"interrupted: {n_new} new rows kept in {run_dir}; rerun the same command to resume")
        self.run_dir, self.n_new = run_dir, n_new


@dataclass(frozen=True)
class EvaluateResult:
    """Where the rows went and how many were new (``n_skipped`` were already there from a prior run)."""

    run_dir: Path
    n_new: int
    n_skipped: int
    scenario_ids: tuple[int, ...]


# ----------------------------------------------------------------------------- worker side

_WORKER: dict = {}


def _init_worker(planner_spec: str, planner_config: dict, env: EnvSpec, variant: str,
                 warm_scenario: Scenario) -> None:
    # The parent alone handles Ctrl-C (it terminates the pool); workers ignoring SIGINT keeps the
    # terminal free of one traceback per worker.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    planner = make_planner(planner_spec, **planner_config)
    warm_up(planner, env, warm_scenario)
    _WORKER.update(planner=planner, env=env, variant=variant)


def _run_one(scenario: Scenario) -> dict:
    return run_episode(_WORKER["planner"], _WORKER["env"], scenario, _WORKER["variant"])


@contextmanager
def _single_threaded_children():
    """Set the thread variables to 1 while the pool is created (children inherit them), then restore."""
    saved = {k: os.environ.get(k) for k in THREAD_VARS}
    os.environ.update({k: "1" for k in THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _chunksize(n: int, workers: int) -> int:
    """At most 4 episodes per chunk: an episode (ms to s) dwarfs the per-task overhead (~0.1 ms), and
    small chunks keep what a Ctrl-C loses (the chunks in flight) and the ordered-output lag small."""
    return max(1, min(4, n // (4 * workers)))


# ----------------------------------------------------------------------------- parent side

def evaluate(planner_spec: str, planner_config: dict, env: EnvSpec, scenarios: list[Scenario], workers: int,
             out_dir: str | Path, variant: str = "default", progress: bool = True,
             scenario_source: dict | None = None, repair: bool = False) -> EvaluateResult:
    """Run ``planner_spec`` on every scenario not yet in the results folder and append the rows.

    Args:
        planner_spec: registered name or ``"package.module:Class"`` path.
        planner_config: keyword config for the planner.
        env: the environment spec.
        scenarios: the scenarios, in the order the rows are written.
        workers: processes (1 runs in this process, with no pool).
        out_dir: results root; rows go to ``OUT/<env>/<planner>[__<variant>]``.
        variant: label of a planner/env variant (part of the folder name and of the config).
        progress: show a tqdm bar on stderr (only when stderr is a terminal).
        scenario_source: ``{"kind": "frozen"}`` (default) or ``{"kind": "seed", "seed": S}``.
        repair: drop a truncated final row (original backed up) instead of refusing.

    Raises:
        ValueError: unknown planner or bad config (before anything is written).
        records.ResultsError: the results folder is incompatible or corrupt (nothing is modified).
        Interrupted: Ctrl-C; the rows written so far are kept.
    """
    if workers < 1:
        raise ValueError(f"workers={workers} must be >= 1")
    if not variant or "/" in variant or variant != variant.strip():
        raise ValueError(f"variant {variant!r} must be a non-empty name without '/' or surrounding spaces")
    ids = [s.scenario_id for s in scenarios]
    if len(set(ids)) != len(ids):
        raise ValueError("scenarios must have distinct scenario_id values")
    planner = make_planner(planner_spec, **planner_config)
    directory = records.run_dir(out_dir, env.name, planner.name, variant)
    source = scenario_source or {"kind": "frozen"}
    config = records.resolved_config(env, planner, planner_config, variant, source)
    threads = records.thread_settings(workers)
    if workers > 1:
        threads.update({k: "1" for k in THREAD_VARS})
    record = records.run_record(len(scenarios), workers, threads)
    record["planner_spec"] = planner_spec
    record["planner_config_given"] = planner_config
    done = records.prepare_run_dir(directory, config, record, repair=repair)
    todo = [s for s in scenarios if s.scenario_id not in done]

    from tqdm import tqdm

    bar = tqdm(total=len(todo), desc=f"{planner.name} on {env.name}", unit="ep", file=sys.stderr,
               disable=not progress or not sys.stderr.isatty(), dynamic_ncols=True)
    status = "failed"
    writer = records.RowWriter(directory / records.CSV_NAME)
    try:
        if workers == 1 or len(todo) <= 1:
            if todo:
                warm_up(planner, env, todo[0])
            for s in todo:
                writer.write(run_episode(planner, env, s, variant))
                bar.update()
        else:
            ctx = multiprocessing.get_context("spawn")
            with _single_threaded_children():
                pool = ctx.Pool(min(workers, len(todo)), initializer=_init_worker,
                                initargs=(planner_spec, planner_config, env, variant, todo[0]))
            try:
                for row in pool.imap(_run_one, todo, chunksize=_chunksize(len(todo), workers)):
                    writer.write(row)
                    bar.update()
                pool.close()
            finally:
                pool.terminate()
                pool.join()
        status = "complete"
    except KeyboardInterrupt:
        status = "interrupted"
        raise Interrupted(directory, writer.n_written) from None
    finally:
        writer.close()
        bar.close()
        records.finish_run(directory, status, writer.n_written)
    return EvaluateResult(directory, writer.n_written, len(scenarios) - len(todo), tuple(ids))
