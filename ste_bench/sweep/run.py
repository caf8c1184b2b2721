"""Running a planned sweep: the trainings in parallel on the backend, then each evaluation; one
failing cell never stops the others (see ``sweep/__init__.py``)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .plan import Unit, fail_unit, follow_shared, plan, plan_evaluation
from .plan_text import format_plan
from .rates import Rates, measure_rates
from .report import report
from .spec import Spec


def train_cell(planner: str, env_name: str, variant: str, profile: str, seed: int, train_out: str) -> str:
    """One training (a backend task): the planner's ``learn``, as ``ste-bench train``; returns the folder."""
    import torch

    from ..registry import planner_class

    torch.set_num_threads(1)
    directory = planner_class(planner)(variant=variant).learn(env_name, profile, Path(train_out), seed=seed,
                                                              progress=False)
    return str(directory)


def _move_aside(path: Path) -> Path:
    stamp = time.strftime("%Y%m%dT%H%M%S")
    dest = path.with_name(f"{path.name}.stale-{stamp}")
    n = 1
    while dest.exists():
        dest = path.with_name(f"{path.name}.stale-{stamp}-{n}")
        n += 1
    path.rename(dest)
    return dest


@dataclass
class SweepResult:
    units: list[Unit]
    trained: int = 0
    evaluated: int = 0

    @property
    def failures(self) -> list[Unit]:
        return [u for u in self.units if u.status == "failed"]


def run_sweep(spec: Spec, backend="local", workers: int = 1, profile: str | None = None, dry_run: bool = False,
              rerun_stale: bool = False, progress: bool = True, echo: Callable[[str], None] = print) -> SweepResult:
    """Plan the spec, print the plan, and (unless ``dry_run``) run it; see the module docstring.

    ``backend`` is ``"local"``, ``"ray"`` or a backend object (``backend_choice.make_backend``; the caller
    closes it).  Failing cells are in ``result.failures`` (their message says why); the others ran.

    Raises:
        ValueError: bad arguments (workers < 1, an unknown backend or profile); ``SweepBusy``: the same
            sweep is running (``sweep_lock``).
        evaluate.Interrupted, KeyboardInterrupt: Ctrl-C / SIGTERM (rerun to resume).
    """
    from ..runner.backend_choice import BACKENDS

    if workers < 1:
        raise ValueError(f"--workers {workers} must be >= 1")
    if profile is not None:
        from ..agents.common.profiles import get_profile

        get_profile(profile)  # an unknown profile is bad input, refused before anything
    if isinstance(backend, str) and backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}: choose one of {', '.join(BACKENDS)}")
    if dry_run:  # reads only: no lock
        return _plan_and_run(spec, backend, workers, profile, True, rerun_stale, progress, echo)
    with sweep_lock(spec, profile):
        return _plan_and_run(spec, backend, workers, profile, False, rerun_stale, progress, echo)


def sweep_lock_path(spec: Spec, profile: str | None) -> Path:
    """The lock of a sweep: ``OUT/.ste-bench-sweep-<key>.lock`` in the first cell's results root, the
    key a hash of the cells (every field, their output roots resolved) and the profile override, so
    the same sweep started twice (from one spec file or from two copies of it) meets the same lock."""
    import hashlib
    import json
    from dataclasses import asdict

    cells = [{**asdict(c), "out": str(Path(c.out).resolve()), "train_out": str(Path(c.train_out).resolve())}
             for c in spec.cells]
    key = hashlib.sha256(json.dumps([cells, profile], sort_keys=True, default=str).encode()).hexdigest()[:16]
    root = Path(spec.cells[0].out) if spec.cells else Path(".")
    return root / f".ste-bench-sweep-{key}.lock"


def sweep_lock(spec: Spec, profile: str | None):
    """Hold the sweep's lock (``sweep_lock_path``; the flock of results and training folders, dropped
    by the kernel when the process ends): a second identical sweep is refused at once, in one line,
    before it plans or changes anything.  Sweeps of different cells run side by side; a folder two of
    them share is still written by one at a time (the folder's own lock fails the other's cell)."""
    from ..runner.locks import exclusive

    path = sweep_lock_path(spec, profile)
    path.parent.mkdir(parents=True, exist_ok=True)
    return exclusive(path, lambda: SweepBusy(
        f"another ste-bench sweep of the cells of {spec.path} is running (it holds {path}); wait for it to "
        "finish (nothing was changed)"))


class SweepBusy(ValueError):
    """The same sweep is already running (``sweep_lock``)."""


def _plan_and_run(spec: Spec, backend, workers: int, profile: str | None, dry_run: bool, rerun_stale: bool,
                  progress: bool, echo: Callable[[str], None]) -> SweepResult:
    from ..runner.backend_choice import make_backend

    rates = measure_rates(spec)
    units = plan(spec, profile, rates)
    echo(format_plan(spec, units, rates, backend if isinstance(backend, str) else backend.name, workers))
    result = SweepResult(units)
    if dry_run:
        return result
    for u in units:
        if u.status == "planned" and "stale" in (u.train_action, u.eval_action) and not rerun_stale:
            u.status = "failed"
            u.message = (f"stale: {u.train_detail if u.train_action == 'stale' else u.eval_detail}; rerun with "
                         "--rerun-stale to move it aside and redo it")
    follow_shared(units)
    todo = [u for u in units if u.status == "planned"
            and (u.train_action in ("train", "resume", "stale") or u.eval_action in ("evaluate", "after training",
                                                                                        "stale"))]
    if not todo:
        report(result, echo)
        return result
    owned = isinstance(backend, str)
    backend = make_backend(backend, workers) if owned else backend
    from tqdm import tqdm

    bar = tqdm(total=len(todo), desc="sweep", unit="cell", file=sys.stderr,
               disable=not progress or not sys.stderr.isatty(), dynamic_ncols=True)
    try:
        _run_trainings(todo, backend, result, bar)
        _run_evaluations(todo, backend, workers, rates, result, bar)
    finally:
        bar.close()
        if owned:
            backend.close()
    report(result, echo)
    return result


def _run_trainings(todo: list[Unit], backend, result: SweepResult, bar) -> None:
    trains = [u for u in todo if u.train_action in ("train", "resume", "stale")]
    for u in trains:
        if u.train_action == "stale":
            moved = _move_aside(u.train_dir)
            print(f"sweep: moved the stale training {u.train_dir} aside to {moved.name}", file=sys.stderr)
    calls = [(u.cell.planner, u.cell.env, u.cell.variant, u.profile, u.seed, str(Path(u.cell.train_out).resolve()))
             for u in trains]
    for i, _directory, err in backend.run_each(train_cell, calls):
        u = trains[i]
        if err is not None:
            fail_unit(u, err)
            u.message = f"training failed: {u.message}"
            bar.update()
            continue
        result.trained += 1
        u.train_action = "skip"
    follow_shared(todo)


def _run_evaluations(todo: list[Unit], backend, workers: int, rates: Rates, result: SweepResult, bar) -> None:
    from ..runner.evaluate import evaluate

    for u in todo:
        if u.status != "planned":
            continue
        bar.set_postfix_str(u.name()[:40])
        try:
            if u.eval_action == "after training":
                plan_evaluation(u, rates)  # the checkpoint exists now: bind its sha256
            if u.eval_action == "stale":
                moved = _move_aside(u.eval_dir)
                print(f"sweep: moved the stale results {u.eval_dir} aside to {moved.name}", file=sys.stderr)
                u.eval_action = "evaluate"
            if u.eval_action == "evaluate":
                a = u.eval_args
                evaluate(a["planner_spec"], a["planner_config"], a["env"], a["scenarios"], workers, u.cell.out,
                         variant=a["variant"], progress=False, scenario_source=u.cell.scenario_source(), repair=True,
                         backend=backend)
                result.evaluated += 1
            u.status = "done"
        except (KeyboardInterrupt, SystemExit):
            raise
        except Exception as err:  # noqa: BLE001 - one cell's failure never stops the others
            fail_unit(u, err)
        bar.update()
