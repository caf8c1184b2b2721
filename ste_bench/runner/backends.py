"""Where the work of ``evaluate`` and ``sweep`` runs: a local process pool (default) or Ray.

The interface is small, so that ``evaluate`` keeps owning the results folder (the lock, the manifest,
the rows in scenario order) whatever runs the episodes:

``backend.map_chunks(job, chunks)``
    "map these scenario chunks to rows, in order": yields, for each chunk in the order given, the list
    of its rows (one per scenario, in the chunk's order).  ``job`` (an ``EpisodeJob``) is what every
    worker needs to build the planner.  A planner failure raises ``EpisodeFailed`` naming the scenario;
    a worker lost for good raises ``PlannerError``.  Closing the generator early (a failure, Ctrl-C)
    stops the work still running.
``backend.run_each(fn, calls)``
    runs ``fn(*args)`` for each ``args`` in ``calls`` (picklable, module-level ``fn``) and yields
    ``(index, result, error)`` as each finishes (``error`` is the exception, or None): the sweep's
    training cells.  One failing call never stops the others.
``backend.describe()``
    a small dict recorded in the results manifest's run record (``backend``).
``backend.start()`` / ``backend.close()``
    start (Ray: start or join the cluster, so a failure to connect is reported before any folder is
    touched) and release what the backend holds; a backend is also a context manager.

``LocalPool`` (``name = "local"``): a ``concurrent.futures.ProcessPoolExecutor`` in the ``spawn``
context, one worker per ``--workers``, each single-threaded (``records.THREAD_VARS`` = 1, inherited at
process start), each building the planner once in its initializer.  Why the executor and not
``multiprocessing.Pool``: a Pool replaces a worker whose initializer raised, forever, and waits forever
for the task of a worker that was killed; the executor reports both as ``BrokenProcessPool``.  On top of
that a worker never raises from its initializer (the error is kept and reported by the first episode)
and turns any episode failure into an ``EpisodeFailed`` that names the scenario, so a failing planner
ends the run within seconds with every row written before it kept.  A killed worker ends the run (rerun
to resume): the local pool does not retry.  This module never imports ray.

``RayBackend`` (``name = "ray"``, in ``ray_backend.py``, imported only when asked for): each chunk and
each training call is a Ray task, retried on a system failure (a killed worker, a lost node) and never
on an exception the code raised, so a deterministic failure fails once.
"""

from __future__ import annotations

import abc
import multiprocessing
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass

from ..envs import EnvSpec
from ..registry import make_planner
from ..sim.scenario import Scenario
from . import records
from .episode import PlannerError, run_episode, warm_up


class EpisodeFailed(PlannerError):
    """An episode failed in a worker process.  Carries the worker's traceback text (for ``--debug``);
    plain strings only, so it pickles across processes whatever the planner raised."""

    def __init__(self, message: str, worker_traceback: str = ""):
        super().__init__(message, worker_traceback)
        self.worker_traceback = worker_traceback

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class EpisodeJob:
    """What a worker needs to run episodes: the planner spec and config, the env, the variant label and
    the scenario its warm-up replays (so JIT compilation is not timed).  Picklable."""

    planner_spec: str
    planner_config: dict
    env: EnvSpec
    variant: str
    warm_scenario: Scenario


def worker_died_error(doing: str = "running episodes") -> PlannerError:
    return PlannerError(f"a worker process died (killed, or out of memory) while {doing}; rerun the same "
                        "command to resume, with fewer --workers if memory is short")


# ----------------------------------------------------------------------------- worker side (every backend)

def build_planner(job: EpisodeJob):
    """The job's planner, built and warmed up in a worker process.

    Raises:
        EpisodeFailed: the planner cannot be built (its message says it happened in a worker).
    """
    try:
        planner = make_planner(job.planner_spec, **job.planner_config)
    except Exception as err:
        raise EpisodeFailed(f"{err} (while building the planner in a worker process)",
                            traceback.format_exc()) from None
    try:
        warm_up(planner, job.env, job.warm_scenario)
    except Exception:
        # The warm-up replays the first moves of the first scenario; the real episode fails the same
        # way and reports it with its scenario id, so nothing is lost by passing over it here.
        pass
    return planner


def run_job_episode(planner, job: EpisodeJob, scenario: Scenario) -> dict:
    """One episode's row; any failure becomes an ``EpisodeFailed`` carrying the worker's traceback."""
    try:
        return run_episode(planner, job.env, scenario, job.variant)
    except Exception as err:
        raise EpisodeFailed(str(err), traceback.format_exc()) from None


# ----------------------------------------------------------------------------- worker side (local pool)

_WORKER: dict = {}
#: How often a worker's watchdog looks for its parent (s): a worker outlives a killed parent by at most this.
PARENT_POLL_S = 0.5
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _exit_with_parent(parent_pid: int) -> None:
    """End this worker as soon as its parent process is gone, however the parent ended (kill -9 too).

    Without it a worker of a killed parent waits forever on the executor's call queue (it holds both
    ends of that pipe itself), and keeps the resource tracker alive with it.  Linux: the kernel sends
    SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``; strictly, when the parent's thread that
    started the pool ends, and ``map_chunks`` / ``run_each`` stop the pool in that thread anyway).
    Everywhere: a daemon thread that polls ``os.getppid()`` every ``PARENT_POLL_S`` and ends the process
    when the worker has been re-parented."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the watchdog below still ends the worker
            pass
    if os.getppid() != parent_pid:  # the parent died before the line above took effect
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="ste-bench-parent-watchdog", daemon=True).start()


def _init_plain_worker() -> None:
    # The parent alone handles Ctrl-C and SIGTERM (it stops the pool); workers ignoring SIGINT keeps
    # the terminal free of one traceback per worker.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    _exit_with_parent(parent.pid if parent is not None and parent.pid is not None else os.getppid())


def _init_worker(job: EpisodeJob) -> None:
    _init_plain_worker()
    _WORKER.update(job=job, planner=None, error=None)
    try:
        _WORKER["planner"] = build_planner(job)
    except EpisodeFailed as err:  # never raise here: the executor would only say "initializer failed"
        _WORKER["error"] = err


def _run_one(scenario: Scenario) -> dict:
    if _WORKER["error"] is not None:
        raise _WORKER["error"]
    return run_job_episode(_WORKER["planner"], _WORKER["job"], scenario)


def _run_chunk(chunk: Sequence[Scenario]) -> list[dict]:
    return [_run_one(s) for s in chunk]


@contextmanager
def single_threaded_children():
    """Set the thread variables to 1 while worker processes start (they inherit them), then restore."""
    saved = {k: os.environ.get(k) for k in records.THREAD_VARS}
    os.environ.update({k: "1" for k in records.THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def chunks_of(todo: Sequence[Scenario], workers: int) -> list[list[Scenario]]:
    """``todo`` cut into chunks of at most 4 episodes: an episode (ms to s) dwarfs the per-task overhead
    (~0.1 ms for the pool, ~1 ms for Ray), and small chunks keep what an interruption loses (the chunks
    in flight) and the ordered-output lag small."""
    size = max(1, min(4, len(todo) // (4 * workers)))
    return [list(todo[i:i + size]) for i in range(0, len(todo), size)]


def _start_pool(n: int, initializer, initargs: tuple, submit: Callable):
    """A spawn executor of ``n`` single-threaded workers and ``submit(executor)``'s result.  The executor
    starts its processes when work is submitted, so both happen inside the single-thread environment."""
    ctx = multiprocessing.get_context("spawn")
    with single_threaded_children():
        executor = ProcessPoolExecutor(n, mp_context=ctx, initializer=initializer, initargs=initargs)
        try:
            return executor, submit(executor)
        except BaseException:
            _stop_pool(executor)
            raise


def _stop_pool(executor: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now (a failed or interrupted run must not wait
    for chunks in flight).  Python 3.11's executor has no public terminate, hence ``_processes``."""
    executor.shutdown(wait=False, cancel_futures=True)
    for proc in list((getattr(executor, "_processes", None) or {}).values()):
        proc.terminate()
    for proc in list((getattr(executor, "_processes", None) or {}).values()):
        proc.join(timeout=5)
    # Let the executor's manager thread finish closing its wakeup pipe now.  Left running, it races
    # CPython 3.11's exit hook (concurrent.futures.process._python_exit), which may write to the pipe
    # as it closes and print "Exception ignored ... OSError: Bad file descriptor" after our one line.
    manager = getattr(executor, "_executor_manager_thread", None)
    if manager is not None and manager.is_alive():
        manager.join(timeout=5)


class Backend(abc.ABC):
    """The interface of the module docstring; a backend is a context manager (``close`` on exit)."""

    name: str = ""
    #: Whether the backend itself can end the calling process from outside Python (Ray exits its driver at
    #: once when the driver's raylet is lost): then a run's record is stamped by a watcher process
    #: (``orphan_watch``) if the run could not stamp it.
    can_end_the_driver: bool = False

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"workers={workers} must be >= 1")
        self.workers = workers

    def describe(self) -> dict:
        return {"name": self.name, "workers": self.workers}

    @abc.abstractmethod
    def start(self) -> None:
        """Acquire what the backend needs (Ray: start or join the cluster) before any folder is touched."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release what the backend holds."""

    @abc.abstractmethod
    def map_chunks(self, job: EpisodeJob, chunks: Sequence[Sequence[Scenario]]) -> Iterator[list[dict]]:
        """Yield each chunk's rows, chunk by chunk in the order given."""

    @abc.abstractmethod
    def run_each(self, fn: Callable, calls: Sequence[tuple]) -> Iterator[tuple[int, object, BaseException | None]]:
        """Yield ``(index, result, error)`` of ``fn(*calls[index])`` as each call finishes."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class LocalPool(Backend):
    """Worker processes on this machine (see the module docstring)."""

    name = "local"

    def start(self) -> None:
        """Nothing to start: every call makes its own pool."""

    def close(self) -> None:
        """Nothing to release: every call makes and ends its own pool."""

    def map_chunks(self, job: EpisodeJob, chunks: Sequence[Sequence[Scenario]]) -> Iterator[list[dict]]:
        if not chunks:
            return
        # map() submits every chunk at once
        executor, results = _start_pool(min(self.workers, len(chunks)), _init_worker, (job,),
                                        lambda ex: ex.map(_run_chunk, chunks))
        try:
            yield from results
            executor.shutdown(wait=True)
        except BrokenProcessPool:
            raise worker_died_error() from None
        finally:
            _stop_pool(executor)

    def run_each(self, fn: Callable, calls: Sequence[tuple]) -> Iterator[tuple[int, object, BaseException | None]]:
        if not calls:
            return
        if self.workers == 1:
            for i, args in enumerate(calls):
                try:
                    result = fn(*args)
                except Exception as err:
                    yield i, None, err
                else:
                    yield i, result, None
            return
        executor, futures = _start_pool(min(self.workers, len(calls)), _init_plain_worker, (),
                                        lambda ex: {ex.submit(fn, *args): i for i, args in enumerate(calls)})
        try:
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=futures.get):
                    err = fut.exception()
                    if isinstance(err, BrokenProcessPool):
                        err = worker_died_error("running a call")
                    yield futures[fut], (None if err else fut.result()), err
            executor.shutdown(wait=True)
        finally:
            _stop_pool(executor)
