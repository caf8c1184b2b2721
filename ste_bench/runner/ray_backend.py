"""The Ray backend of ``evaluate`` and ``sweep`` (``--backend ray``; the optional extra ``ray``).

Imported only when ``--backend ray`` is asked for (``backend_choice.make_backend``): ``import ste_bench`` and
the local backend never import ray.  The interface is ``backends``' (``map_chunks``, ``run_each``,
``describe``, ``close``).

Tasks.  Each chunk of scenarios (``backends.chunks_of``: at most 4 episodes) is one task returning its
rows; the parent gets them in chunk order, so ``evaluate`` writes the same file as with the local pool.
Each training call of the sweep is one task.  Every task asks for one CPU and runs one thread.  A task
is retried ``MAX_RETRIES`` times on a *system* failure (its worker process killed, out of memory, a node
lost): its rows are then computed again from the same scenario seeds, and the parent takes each chunk's
rows exactly once, so no row is lost or doubled.  An exception raised by the code (``retry_exceptions
=False``) is not retried: a deterministic failure (bad config, a planner that raises) fails once and is
reported as with the local pool (``EpisodeFailed`` naming the scenario).  When the parent stops early (a
failure, Ctrl-C) it submits nothing more; the few tasks already submitted run out on their own.  Tasks go
out through a bounded window (``_window``: twice the cluster's CPUs for chunks, its CPUs for training
calls), so at most that many are ever in flight, and nothing is ever cancelled (see ``_window``).  A worker
process builds the planner once per job (cached by the job) and warms it up once.  When the driver's own
raylet is lost, Ray raises in the driver (the run stamps its record "failed" and says so) or exits the
driver at once; for the second, ``evaluate`` runs each Ray run with a watcher process
(``orphan_watch``) that stamps the record and prints the one line the run could not.

Starting or joining Ray (``init_ray``):

* ``RAY_ADDRESS`` set (``ray start --head`` somewhere, or a ``ray://`` client address): join that cluster
  (one started by ``ray start`` with token authentication, the default since Ray 2.59, needs
  ``RAY_AUTH_MODE=token`` on the driver too, and the head's ``~/.ray/auth_token`` on every machine).
  The code travels with the job: ``runtime_env={"working_dir": <the current directory>, "excludes":
  EXCLUDES}`` (so planners loaded by ``module:Class`` path from the current directory work on every node),
  plus ``py_modules=[<the ste_bench package>]`` when the package is not inside that directory, so the
  cluster runs the driver's code, not whatever version its nodes installed.  ``EXCLUDES`` keeps results,
  checkpoints, virtual envs, git data and compiled caches out of the upload (Ray refuses packages over
  its size limit, and results are written by the driver anyway).  The nodes need the same Python and
  ste-bench's dependencies installed (``pip install 'ste-bench[drl,ray]'``).  Every path a task touches is
  made absolute by the driver; on several machines those paths (``--out``, the training folders that
  evaluations load) must be on a filesystem every node mounts at the same path.
* No ``RAY_ADDRESS``: start a private local Ray (``address="local"``, never an unrelated cluster found on
  the machine) with ``num_cpus`` = ``--workers``, no dashboard, and a short temporary folder under /tmp
  (Ray's Unix socket paths must stay under 107 characters, which a deep default ``TMPDIR`` breaks).  No
  code is shipped (the workers run this interpreter with the driver's import path), and the Ray started
  here is shut down when the backend closes.
* Ray already initialised in this process (a test, a notebook): used as it is and left running.

In every case the tasks' environment pins ``records.THREAD_VARS`` to 1 (``runtime_env["env_vars"]``, set
before the worker process starts, so before numba reads ``NUMBA_NUM_THREADS`` at import).
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import ray
from ray.exceptions import RayError, RayTaskError, TaskCancelledError

from ..sim.scenario import Scenario
from . import records
from .backends import Backend, EpisodeFailed, EpisodeJob, build_planner, run_job_episode
from .episode import PlannerError

#: Retries of a task whose worker died (system failures only; exceptions raised by the code are final).
MAX_RETRIES = 3
#: Never uploaded with the working dir (gitignore syntax, relative to it).
EXCLUDES = [
    "results/", ".git/", ".venv/", "venv/", "env/", "*.egg-info/", "__pycache__/", ".pytest_cache/",
    ".ruff_cache/", ".benchmarks/", "shared/", "*.nbi", "*.nbc", "*.pyc", "*.zip", "*.pkl", "*.pt", "*.pth",
    "*.ckpt", "paper_tables/figures/",
]


def _thread_env() -> dict[str, str]:
    return {k: "1" for k in records.THREAD_VARS}


def _import_path() -> str:
    """The driver's own import path entries (not the interpreter's): for a local Ray's workers, so
    ``module:Class`` planners that import here import there (as spawned pool workers inherit sys.path)."""
    prefixes = tuple({sys.prefix, sys.base_prefix, sys.exec_prefix})
    entries = [os.path.abspath(p or os.getcwd()) for p in sys.path]
    keep = [p for p in dict.fromkeys(entries) if os.path.isdir(p) and not p.startswith(prefixes)]
    old = os.environ.get("PYTHONPATH")
    return os.pathsep.join([*keep, *([old] if old else [])])


def _temp_dir() -> str:
    """A short folder for Ray's sessions and sockets (the socket path limit is 107 characters)."""
    base = "/tmp" if os.path.isdir("/tmp") else tempfile.gettempdir()
    path = os.path.join(base, f"ste-ray-{os.getuid() if hasattr(os, 'getuid') else 'u'}")
    os.makedirs(path, exist_ok=True)
    return path


def remote_runtime_env(cwd: str | Path | None = None, extra_excludes: Sequence[str] = ()) -> dict:
    """The runtime env of a job that joins a cluster: the working dir with ``EXCLUDES`` (and
    ``extra_excludes``, e.g. a results root inside it), ste_bench itself when outside it, one thread."""
    import ste_bench

    cwd = Path(cwd or os.getcwd()).resolve()
    env: dict = {"working_dir": str(cwd), "excludes": [*EXCLUDES, *extra_excludes], "env_vars": _thread_env()}
    package = Path(ste_bench.__file__).resolve().parent
    if not package.is_relative_to(cwd):
        env["py_modules"] = [str(package)]
    return env


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """A ``host:port`` RAY_ADDRESS must accept a connection (Ray itself would wait for minutes)."""
    import socket

    if "://" in address or address == "auto" or ":" not in address:
        return
    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except (OSError, ValueError) as err:
        raise ValueError(f"--backend ray: nothing answers at RAY_ADDRESS={address} ({err}); start the cluster "
                         "with `ray start --head`, fix the address, or unset RAY_ADDRESS for a local Ray") from None


def init_ray(workers: int, extra_excludes: Sequence[str] = ()) -> bool:
    """Start or join Ray as the module docstring says; returns True when this call started it (so the
    caller shuts it down), False when Ray was already initialised or a cluster was joined."""
    if ray.is_initialized():
        return False
    common = dict(include_dashboard=False, logging_level=logging.WARNING, log_to_driver=True)
    address = os.environ.get("RAY_ADDRESS", "").strip()
    if address:
        _check_reachable(address)
        excludes = [f"{Path(p).resolve().relative_to(Path.cwd().resolve())}/" for p in extra_excludes
                    if Path(p).resolve().is_relative_to(Path.cwd().resolve())]
        try:
            ray.init(address=address, runtime_env=remote_runtime_env(extra_excludes=excludes),
                     **{k: v for k, v in common.items() if k != "include_dashboard"})
        except ConnectionError as err:
            hint = ("" if os.environ.get("RAY_AUTH_MODE") else "; a cluster started by `ray start` with token "
                    "authentication (the default since Ray 2.59) also needs RAY_AUTH_MODE=token here")
            why = " ".join(str(err).split())
            raise ValueError(f"--backend ray: cannot join the Ray cluster at RAY_ADDRESS={address} ({why}){hint}; "
                             "or unset RAY_ADDRESS to start a local Ray") from None
        return False
    ray.init(address="local", num_cpus=workers, _temp_dir=_temp_dir(),
             runtime_env={"env_vars": {**_thread_env(), "PYTHONPATH": _import_path()}}, **common)
    return True


# ----------------------------------------------------------------------------- worker side

_PLANNERS: dict = {}


def _planner_for(job: EpisodeJob):
    """The job's planner, built and warmed up once per worker process (the last job's is kept)."""
    key = repr((job.planner_spec, sorted(job.planner_config.items()), job.env.to_dict(), job.variant,
                job.warm_scenario.scenario_id))
    if key not in _PLANNERS:
        _PLANNERS.clear()
        _PLANNERS[key] = build_planner(job)
    return _PLANNERS[key]


def run_chunk_task(job: EpisodeJob, chunk: Sequence[Scenario]) -> list[dict]:
    """One Ray task: the rows of ``chunk``, in order (any episode failure is an ``EpisodeFailed``)."""
    planner = _planner_for(job)
    return [run_job_episode(planner, job, scenario) for scenario in chunk]


def _call_task(fn: Callable, args: tuple):
    return fn(*args)


# ----------------------------------------------------------------------------- parent side

def _unwrap(err: RayTaskError) -> BaseException:
    """The exception the task raised (Ray wraps it with the remote traceback)."""
    cause = getattr(err, "cause", None)
    if isinstance(cause, BaseException):
        return cause
    return PlannerError(" ".join(str(err).split()))


def _window(per_cpu: int) -> int:
    """How many tasks the parent keeps in flight: ``per_cpu`` x the cluster's CPUs (at least 1).

    Why a window and never ``ray.cancel``: cancelling a task while it completes races inside Ray's
    task manager and aborts the *driver* process ("Check failed: it != submissible_tasks_.end() Tried
    to complete/fail task that was not pending", ray-project/ray#54846; seen here with Ray 2.60, forced
    or not, killing a pytest run with exit code 1 and no message).  With a window, stopping early means
    only that no further task is submitted: what is in flight is at most a few short chunks."""
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1))
    except Exception:  # the cluster went away: the next ray call says so
        cpus = 1
    return max(1, per_cpu * cpus)


class RayBackend(Backend):
    """Chunks and training calls as Ray tasks (see the module docstring of ``backends.py``)."""

    name = "ray"
    can_end_the_driver = True  # a lost raylet makes Ray exit this process at once

    def __init__(self, workers: int, extra_excludes: Sequence[str] = ()):
        super().__init__(workers)
        self.extra_excludes = tuple(extra_excludes)
        self._owned = False
        self._started = False
        self._node_lost = False  # set when Ray lost the driver's node (map_chunks): close() then leaves Ray be

    def start(self) -> None:
        """Start or join Ray now (``init_ray``); later calls do nothing."""
        if not self._started:
            self._owned = init_ray(self.workers, self.extra_excludes)
            self._started = True

    def describe(self) -> dict:
        """For the run record (does not start Ray): where the tasks go."""
        address = os.environ.get("RAY_ADDRESS", "").strip() or ("existing" if ray.is_initialized() else "local")
        return {"name": self.name, "workers": self.workers, "address": address, "ray": ray.__version__,
                "max_retries": MAX_RETRIES}

    def close(self) -> None:
        # After a lost node, ray.shutdown() can make Ray's core worker end this process (exit code 1)
        # before the CLI prints its error line (measured); Ray's own atexit hook shuts it down after it.
        if self._owned and ray.is_initialized() and not self._node_lost:
            ray.shutdown()
        self._owned = False
        self._started = False

    def map_chunks(self, job: EpisodeJob, chunks: Sequence[Sequence[Scenario]]) -> Iterator[list[dict]]:
        if not chunks:
            return
        self.start()
        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(run_chunk_task)
        job_ref = ray.put(job)
        window = _window(per_cpu=2)  # two per CPU: a worker never waits for its next chunk
        in_flight: list = []  # refs of chunks[next_chunk - len(in_flight):next_chunk], in chunk order
        next_chunk = 0
        while next_chunk < len(chunks) or in_flight:
            while next_chunk < len(chunks) and len(in_flight) < window:
                in_flight.append(task.remote(job_ref, list(chunks[next_chunk])))
                next_chunk += 1
            try:
                rows = ray.get(in_flight.pop(0))  # the oldest first: rows come back in chunk order
            except RayTaskError as err:
                cause = _unwrap(err)
                if isinstance(cause, EpisodeFailed):
                    raise cause from None
                raise EpisodeFailed(f"{type(cause).__name__}: {cause}", str(err)) from None
            except (TaskCancelledError, RayError) as err:  # retries spent, or the node the driver uses is gone
                self._node_lost = True
                raise PlannerError(f"Ray lost the task's worker or node ({type(err).__name__}) while running "
                                   f"episodes, after up to {MAX_RETRIES} retries; rerun the same command to resume "
                                   "(with fewer --workers if memory is short)") from None
            yield rows

    def run_each(self, fn: Callable, calls: Sequence[tuple]) -> Iterator[tuple[int, object, BaseException | None]]:
        if not calls:
            return
        self.start()
        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(_call_task)
        window = _window(per_cpu=1)  # training calls are long: one per CPU, the next when one ends
        index: dict = {}
        submitted = 0
        while submitted < len(calls) or index:
            while submitted < len(calls) and len(index) < window:
                index[task.remote(fn, tuple(calls[submitted]))] = submitted
                submitted += 1
            done, _ = ray.wait(list(index), num_returns=1)
            for ref in done:
                i = index.pop(ref)
                try:
                    yield i, ray.get(ref), None
                except RayTaskError as err:
                    yield i, None, _unwrap(err)
                except RayError as err:
                    yield i, None, PlannerError(f"the task's worker was lost ({type(err).__name__}) "
                                                f"after {MAX_RETRIES} retries; rerun to resume")
