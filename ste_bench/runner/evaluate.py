"""Evaluate one planner on a list of scenarios, in parallel, into a resumable results folder.

Parallelism goes through a backend (``runner/backends.py``): ``backend.map_chunks(job, chunks)`` maps
chunks of scenarios to their rows, in order, and this module writes the rows in scenario order in the
parent, so it alone owns the results folder (the lock, the manifest, the one writer) and the file is
the same for any worker count and any backend except the timing columns.  Each worker runs one thread
(``records.THREAD_VARS`` = 1): parallelism is across episodes, never inside one.

* ``backend="local"`` (default): ``workers`` processes of a ``concurrent.futures.ProcessPoolExecutor``
  in the ``spawn`` context (the same on Linux, macOS and Windows, and safe with Numba and threads), each
  building the planner from its spec string once.  Why the executor and not ``multiprocessing.Pool``: a
  Pool replaces a worker whose initializer raised, forever, and waits forever for the task of a worker
  that was killed; the executor reports both as ``BrokenProcessPool``.  On top of that, a worker never
  raises from its initializer (the error is kept and reported by the first episode) and turns any
  episode failure into an ``EpisodeFailed`` that names the scenario, so a failing planner ends the run
  within seconds with every row written before it kept, whatever the worker count.  ``workers=1`` runs
  in this process, with no pool.
* ``backend="ray"`` (the ``ray`` extra): each chunk is a Ray task on a local Ray of ``workers`` CPUs or
  on the cluster at ``RAY_ADDRESS`` (``runner/ray_backend.py``); a task whose worker dies is retried, an
  exception is not, and the rows are the same as the local pool's.

Only registered built-ins and ``module:Class`` paths reach the workers: a planner registered at run
time by the caller (``register(...)`` in a script) is not known in a fresh spawned process, so pass its
``module:Class`` path instead.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from ..envs import EnvSpec
from ..errors import Interrupted, Terminated, handle_sigterm  # noqa: F401 (importable from here as before)
from ..names import check_name
from ..registry import make_planner
from ..sim.scenario import Scenario
from . import orphan_watch, records
from .backend_choice import make_backend
from .backends import EpisodeFailed, EpisodeJob, LocalPool, chunks_of  # noqa: F401 (EpisodeFailed: re-exported)
from .episode import run_episode, warm_up
from .results_folder import FolderRun, ResultsFolder


@dataclass(frozen=True)
class EvaluateResult:
    """Where the rows went and how many were new (``n_skipped`` were already there from a prior run)."""

    run_dir: Path
    n_new: int
    n_skipped: int
    scenario_ids: tuple[int, ...]


# ----------------------------------------------------------------------------- parallel episodes

def _run_parallel(backend, planner_spec, planner_config, env, variant, todo, workers, on_row) -> None:
    """Hand ``todo`` to the backend in chunks and pass each row to ``on_row`` in scenario order (the
    backend yields the chunks in the order given).  Closing the generator on the way out stops what is
    still running (the local pool's processes, the Ray tasks) when a row fails or Ctrl-C arrives."""
    job = EpisodeJob(planner_spec, planner_config, env, variant, todo[0])
    results = backend.map_chunks(job, chunks_of(todo, workers))
    try:
        for rows in results:
            for row in rows:
                on_row(row)
    finally:
        results.close()


# ----------------------------------------------------------------------------- parent side

def evaluate(planner_spec: str, planner_config: dict, env: EnvSpec, scenarios: list[Scenario], workers: int,
             out_dir: str | Path, variant: str = "default", progress: bool = True,
             scenario_source: dict | None = None, repair: bool = False, backend="local") -> EvaluateResult:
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
        backend: ``"local"`` (a process pool), ``"ray"``, or a backend object (``backend_choice.make_backend``),
            which the caller then closes (the sweep shares one across cells); a name is made and closed here.

    Raises:
        ValueError: unknown planner or bad config (before anything is written).
        records.ResultsError: the results folder is incompatible, corrupt or held by another run
            (nothing is modified).
        PlannerError: the planner failed on a scenario (named); the rows before it are kept.
        OSError: the folder is not writable or the disk is full; the rows before it are kept.
        Interrupted: Ctrl-C or SIGTERM; the rows written so far are kept.
    """
    if workers < 1:
        raise ValueError(f"workers={workers} must be >= 1")
    check_name("variant", variant)
    ids = [s.scenario_id for s in scenarios]
    if len(set(ids)) != len(ids):
        raise ValueError("scenarios must have distinct scenario_id values")
    planner = make_planner(planner_spec, **planner_config)
    folder = ResultsFolder.bind(out_dir, env, planner, planner_config, variant, scenario_source or {"kind": "frozen"})
    # Refuse an incompatible folder before creating anything (it is checked again under the lock); with
    # nothing left to run, answer from the rows alone, writing nothing (works on a read-only copy).
    if folder.holds_all(ids):
        return EvaluateResult(folder.directory, 0, len(scenarios), tuple(ids))
    owned = isinstance(backend, str)
    backend = make_backend(backend, workers) if owned else backend
    watcher, finished = None, False
    try:
        record = _run_record(planner_spec, planner_config, len(scenarios), workers, backend)
        backend.start()  # Ray: join or start it now, so a cluster that cannot be reached changes nothing on disk
        watcher = folder.watch(record) if getattr(backend, "can_end_the_driver", False) else None
        with folder.writing(record, repair=repair) as run:
            todo = [s for s in scenarios if s.scenario_id not in run.done]
            _run_todo(planner, planner_spec, planner_config, env, todo, workers, folder.directory, variant,
                      progress, backend, run)
            run.status = "complete"
        finished = True
        return EvaluateResult(folder.directory, run.n_written, len(scenarios) - len(todo), tuple(ids))
    finally:
        try:
            if owned:
                backend.close()  # Ray can still end this process here (its raylet lost)
        finally:
            if watcher is not None:  # a failed run's error line comes later: released at the normal exit
                orphan_watch.release(watcher, at_exit=not finished)


def _run_record(planner_spec: str, planner_config: dict, n: int, workers: int, backend) -> dict:
    """The manifest's record of this invocation: what was asked, the threads, the backend."""
    threads = records.thread_settings(workers)
    if backend.name != "local":  # the backend's workers run one thread whatever the worker count
        threads.update({k: "1" for k in records.THREAD_VARS})
    record = records.run_record(n, workers, threads)
    record["planner_spec"] = planner_spec
    record["planner_config_given"] = planner_config
    record["backend"] = backend.describe()
    return record


def _run_todo(planner, planner_spec, planner_config, env, todo, workers, directory, variant, progress, backend,
              run: FolderRun) -> None:
    """Run the scenarios not yet in the folder, each row written as it arrives; Ctrl-C / SIGTERM become
    ``Interrupted`` (the run record says which), the rows written so far kept."""
    from tqdm import tqdm

    bar = tqdm(total=len(todo), desc=f"{planner.name} on {env.name}", unit="ep", file=sys.stderr,
               disable=not progress or not sys.stderr.isatty(), dynamic_ncols=True)

    def on_row(row: dict) -> None:
        run.write(row)
        bar.update()

    try:
        with handle_sigterm():
            if isinstance(backend, LocalPool) and (workers == 1 or len(todo) <= 1):
                if todo:
                    warm_up(planner, env, todo[0])
                for s in todo:
                    on_row(run_episode(planner, env, s, variant))
            elif todo:
                _run_parallel(backend, planner_spec, planner_config, env, variant, todo, workers, on_row)
    except KeyboardInterrupt as err:
        run.status = "terminated" if isinstance(err, Terminated) else "interrupted"
        how = "terminated (SIGTERM)" if run.status == "terminated" else "interrupted"
        raise Interrupted(directory, run.n_written, len(run.done) + run.n_written, how) from None
    finally:
        bar.close()
