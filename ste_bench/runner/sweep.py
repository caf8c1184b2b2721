"""``ste-bench sweep --spec FILE``: every cell of a spec (``runner/spec.py``), trained where missing,
evaluated where stale, skipped where its checkpoint and results already match the code and config.

A sweep is made of the resumable pieces the CLI already has, so an interrupted sweep resumes when rerun:
trainings go through ``training.train`` (the planner's ``learn``, as ``ste-bench train``: a rerun
continues from the last checkpoint) and evaluations through ``evaluate.evaluate`` (as ``ste-bench run``:
a rerun runs only the missing scenarios, and a truncated last row is repaired, the original backed up).

**The plan** (printed first; ``--dry-run`` prints it and stops).  For each cell:

* *train* (learned planners, per seed): the training folder ``TRAIN_OUT/train/<env>/<agent>[__<variant>]/
  <profile>-seed<S>`` is *skipped* when its manifest says ``status == "complete"`` and is bound to the
  config ``train`` would bind now (agent config, variant, profile, seed, env spec and fingerprint);
  otherwise it is trained, or resumed from its last checkpoint.  A folder bound to another config is
  *stale*: never overwritten; ``--rerun-stale`` moves it aside (``<folder>.stale-<time>``) and retrains.
* *evaluate*: the results folder is *skipped* when its manifest's config equals the one the cell binds
  (``records.resolved_config``: env spec and fingerprint, planner class and resolved config, for a
  checkpoint its sha256, variant, scenario source) and it holds every scenario id; otherwise the missing
  ids are run.  A folder bound to another config is *stale* (kept unless ``--rerun-stale``, as above).
* *unavailable*: a planner that is not registered yet (or whose extra is not installed).
* *failed*: a deterministic error found while planning (unknown variant, bad config value, a spec value
  the env refuses): reported once, the other cells go on, and the sweep exits 1 at the end.

**Estimated core-hours** come from measured rates: training, env steps per second from the training
manifests already on disk (``env_steps_per_s``; the same agent, variant and profile first, then the
same agent and profile, the same agent, any), else ``DEFAULT_TRAIN_STEPS_PER_S``; evaluation, the mean
``wall_time_s`` per episode of the results rows already on disk for the same planner and env, else
``DEFAULT_EVAL_S_PER_EPISODE``.  A budget given in episodes (the ``paper`` profile) is converted with the
mean episode length of the existing trainings on that env (else the profile's ``max_steps``).

**Running**: the trainings first, in parallel on the backend (one core each: ``run_each``), then each
evaluation in turn, its scenario chunks in parallel on the same backend; one progress bar over the cells
(tqdm on stderr, only on a terminal).  A cell that fails (a planner raising, a training error, a folder
held by another run) is reported once and the others go on; Ctrl-C / SIGTERM stop the sweep (rerun to
resume).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from . import records
from .spec import Cell, Spec

#: Training rate when no training manifest is on disk: README's measured CIG-RL rate on one core.
DEFAULT_TRAIN_STEPS_PER_S = 75.0
#: Core-seconds per evaluation episode when no results rows are on disk (Infotaxis env2 here: 0.24).
DEFAULT_EVAL_S_PER_EPISODE = 0.25


@dataclass
class Unit:
    """One planned piece of a sweep: a cell, and for a learned planner one seed of it."""

    cell: Cell
    seed: int | None = None
    profile: str | None = None
    learned: bool = False
    planner_name: str = ""
    # training
    train_action: str = "-"            # "-", "skip", "train", "resume", "stale", "shared"
    train_dir: Path | None = None
    train_detail: str = ""
    train_steps_left: float = 0.0
    train_core_s: float = 0.0
    shared_with: Unit | None = None    # "shared": the unit that trains this folder (one training per folder)
    # evaluation
    eval_action: str = "-"             # "skip", "evaluate", "after training", "stale", "-"
    eval_dir: Path | None = None
    eval_detail: str = ""
    eval_todo: int = 0
    eval_args: dict = field(default_factory=dict)
    # outcome
    status: str = "planned"            # planned, unavailable, failed, done
    message: str = ""
    core_s: float = 0.0

    def name(self) -> str:
        seed = "" if self.seed is None else f" seed {self.seed}"
        prof = "" if self.profile is None else f" ({self.profile})"
        out = "" if self.cell.out == "results" else f" -> {self.cell.out}"
        return f"{self.cell.label()}{prof}{seed}{out}"


@dataclass
class Rates:
    """Measured rates found on disk (see the module docstring)."""

    train: list[dict] = field(default_factory=list)         # training manifests (agent, variant, profile, ...)
    eval_s: dict[tuple[str, str], tuple[float, int]] = field(default_factory=dict)  # (planner, env) -> (s/ep, n)

    def steps_per_s(self, agent: str, variant: str, profile: str) -> tuple[float, str]:
        tries = ((lambda m: m["agent"] == agent and m["variant"] == variant and m["profile"] == profile),
                 (lambda m: m["agent"] == agent and m["profile"] == profile),
                 (lambda m: m["agent"] == agent), (lambda m: True))
        for match in tries:
            found = [m["rate"] for m in self.train if match(m)]
            if found:
                return sum(found) / len(found), f"{len(found)} manifest(s)"
        return DEFAULT_TRAIN_STEPS_PER_S, "default"

    def episode_length(self, env: str, profile_max_steps: int) -> float:
        lengths = [m["steps_per_episode"] for m in self.train if m["env"] == env and m["steps_per_episode"]]
        return sum(lengths) / len(lengths) if lengths else float(profile_max_steps)

    def s_per_episode(self, planner: str, env: str) -> tuple[float, str]:
        if (planner, env) in self.eval_s:
            s, n = self.eval_s[(planner, env)]
            return s, f"{n} rows"
        return DEFAULT_EVAL_S_PER_EPISODE, "default"


def measure_rates(spec: Spec) -> Rates:
    """Training manifests under every ``TRAIN_OUT/train`` and results rows under every ``OUT`` of the spec."""
    import json

    rates = Rates()
    for root in sorted({Path(c.train_out) / "train" for c in spec.cells}):
        for path in sorted(root.glob("*/*/*/manifest.json")):
            try:
                m = json.loads(path.read_text())
                rate = float(m["env_steps_per_s"])
                episodes = int(m.get("episodes") or 0)
                rates.train.append({"agent": m["agent"], "variant": m.get("variant", "default"),
                                    "profile": m["profile"]["name"], "env": m["env"]["name"], "rate": rate,
                                    "steps_per_episode": (m["env_steps"] / episodes) if episodes else 0.0})
            except (OSError, ValueError, KeyError, TypeError):
                continue
    sums: dict[tuple[str, str], list[float]] = {}
    import pandas as pd

    for root in sorted({Path(c.out) for c in spec.cells}):
        if not root.is_dir():
            continue
        for csv_path in records.find_results(root):
            if "train" in csv_path.relative_to(root).parts[:1]:
                continue
            try:
                df = pd.read_csv(csv_path, usecols=["planner", "env", "wall_time_s"])
            except (OSError, ValueError):
                continue
            for (planner, env), g in df.groupby(["planner", "env"]):
                acc = sums.setdefault((str(planner), str(env)), [0.0, 0])
                vals = pd.to_numeric(g["wall_time_s"], errors="coerce").dropna()
                acc[0] += float(vals.sum())
                acc[1] += int(len(vals))
    rates.eval_s = {k: (s / n, n) for k, (s, n) in sums.items() if n}
    return rates


# ----------------------------------------------------------------------------- planning

def _unavailable(planner: str) -> str | None:
    """Why ``planner`` cannot run here (not registered yet, or its extra missing), else None."""
    from ..registry import planner_class, registered

    if ":" not in planner and planner not in registered():
        return "not available yet (no planner registered under this name)"
    try:
        planner_class(planner)
    except ValueError as err:
        if "pip install" in str(err):
            return f"not available here: {' '.join(str(err).split())}"
        raise
    return None


def _training_budget(profile, rates: Rates, env_name: str) -> float:
    if profile.max_episodes:
        return min(profile.total_steps, profile.max_episodes * rates.episode_length(env_name, profile.max_steps))
    return float(profile.total_steps)


def _plan_training(unit: Unit, env, rates: Rates) -> None:
    from ..agents.common.checkpoint import MODEL_NAME, read_manifest
    from ..agents.common.profiles import get_profile
    from ..agents.common.training import training_binding, training_dir
    from ..registry import planner_class

    cell = unit.cell
    profile = get_profile(unit.profile)
    trainer = planner_class(cell.planner)(variant=cell.variant)  # an unknown variant raises here
    unit.planner_name = trainer.name
    directory = training_dir(cell.train_out, env.name, trainer.name, trainer.variant, profile.name, unit.seed)
    unit.train_dir = directory
    budget = _training_budget(profile, rates, env.name)
    manifest = read_manifest(directory)
    done_steps = 0
    if manifest is None or not (directory / MODEL_NAME).exists():
        unit.train_action, unit.train_detail = "train", f"{budget:,.0f} steps"
    else:
        binding = training_binding(trainer, env, profile, unit.seed)
        diff = records.first_difference({k: manifest.get(k) for k in binding}, binding)
        if diff:
            unit.train_action = "stale"
            unit.train_detail = f"{directory} holds a training with a different {diff}"
        elif manifest.get("status") == "complete":
            unit.train_action, unit.train_detail = "skip", f"complete, {int(manifest.get('env_steps') or 0):,} steps"
            return
        else:
            done_steps = int(manifest.get("env_steps") or 0)
            unit.train_action = "resume"
            unit.train_detail = f"from {done_steps:,} of {budget:,.0f} steps"
    unit.train_steps_left = max(0.0, budget - done_steps)
    rate, _ = rates.steps_per_s(trainer.name, trainer.variant, profile.name)
    unit.train_core_s = unit.train_steps_left / rate
    unit.core_s += unit.train_core_s


def _eval_env_and_scenarios(cell: Cell):
    """The cell's evaluation env and scenarios: the first ``episodes`` frozen ones, or with ``eval_seed``
    ``episodes`` scenarios of that eval-branch draw (as ``ste-bench run --seed S``)."""
    from ..envs import load_env
    from ..envs.overrides import apply_env_overrides
    from ..sim.scenario import eval_scenarios

    env = apply_env_overrides(load_env(cell.env), list(cell.env_set), frozen=cell.eval_seed is None)
    return env, eval_scenarios(env, cell.episodes, cell.eval_seed, draw_hint="eval_seed in the cell")


def _results_state(directory: Path, config: dict, ids: list[int]) -> tuple[str, str, int]:
    """(action, detail, scenarios to run) of a results folder against the config the cell binds."""
    if not directory.exists() or not ((directory / records.MANIFEST_NAME).exists()
                                      or (directory / records.CSV_NAME).exists()):
        return "evaluate", f"{len(ids)} episodes", len(ids)
    try:
        records.check_compatible(directory, config)
    except records.ResultsError as err:
        return "stale", " ".join(str(err).split()), len(ids)
    if not (directory / records.CSV_NAME).exists():
        return "evaluate", f"{len(ids)} episodes", len(ids)
    have, truncated = records.done_ids(directory)
    missing = [i for i in ids if i not in have]
    if not missing:
        return "skip", f"{len(ids)}/{len(ids)} rows", 0
    extra = " (repairs a truncated last row)" if truncated else ""
    return "evaluate", f"{len(missing)} of {len(ids)} episodes{extra}", len(missing)


def _plan_evaluation(unit: Unit, rates: Rates) -> None:
    """Bind the evaluation: the planner, its config (a checkpoint's sha256 for a learned one) and the
    results folder, then compare with what is on disk."""
    from ..registry import make_planner

    cell = unit.cell
    env, scenarios = _eval_env_and_scenarios(cell)
    config = dict(cell.config)
    variant = cell.variant
    if unit.learned:
        if unit.train_action not in ("skip", "-"):
            unit.eval_action, unit.eval_todo = "after training", len(scenarios)
            unit.eval_detail = f"{len(scenarios)} episodes"
            s, _ = rates.s_per_episode(unit.planner_name, env.name)
            unit.core_s += len(scenarios) * s
            return
        from ..agents.common.checkpoint import read_manifest, results_label

        config["checkpoint"] = str(unit.train_dir.resolve())
        variant = results_label(read_manifest(unit.train_dir), env.name)
        if cell.eval_label:
            variant = f"{variant}-{cell.eval_label}"
    planner = make_planner(cell.planner, **config)
    unit.planner_name = planner.name
    directory = records.run_dir(cell.out, env.name, planner.name, variant)
    bound = records.resolved_config(env, planner, config, variant, cell.scenario_source())
    action, detail, todo = _results_state(directory, bound, [s.scenario_id for s in scenarios])
    unit.eval_dir, unit.eval_action, unit.eval_detail, unit.eval_todo = directory, action, detail, todo
    unit.eval_args = {"planner_spec": cell.planner, "planner_config": config, "env": env,
                      "scenarios": scenarios, "variant": variant}
    s, _ = rates.s_per_episode(planner.name, env.name)
    unit.core_s += todo * s


def _fail(unit: Unit, err: BaseException) -> None:
    unit.status = "failed"
    unit.message = " ".join(str(err).split()) or type(err).__name__


def plan(spec: Spec, profile: str | None = None, rates: Rates | None = None) -> list[Unit]:
    """Every unit of the spec with what it needs (see the module docstring); reads only."""
    from ..envs import load_env
    from ..registry import planner_class

    rates = rates or measure_rates(spec)
    units: list[Unit] = []
    for cell in spec.cells:
        try:
            why = _unavailable(cell.planner)
        except ValueError as err:  # a malformed path, a module that does not import
            unit = Unit(cell)
            _fail(unit, err)
            units.append(unit)
            continue
        if why:
            units.append(Unit(cell, status="unavailable", message=why))
            continue
        try:
            learned = planner_class(cell.planner).needs_training
        except ValueError as err:
            unit = Unit(cell)
            _fail(unit, err)
            units.append(unit)
            continue
        seeds = cell.seeds if learned else (None,)
        for seed in seeds:
            unit = Unit(cell, seed=seed, profile=(profile or cell.profile) if learned else None, learned=learned)
            units.append(unit)
            try:
                if learned:
                    if cell.config and not cell.eval_label:
                        raise ValueError(f"config = {cell.config} of a learned planner holds evaluation options "
                                         "(action, feasible) and needs an eval_label (e.g. eval_label = "
                                         "\"stoch\"); its training config comes from its variant (e.g. "
                                         "variant = \"eta_2.5\")")
                    _plan_training(unit, load_env(cell.env), rates)
                _plan_evaluation(unit, rates)
            except Exception as err:  # noqa: BLE001 - a planning error belongs to its cell only
                _fail(unit, err)
    _mark_duplicates(units)
    return units


def _mark_duplicates(units: list[Unit]) -> None:
    """Two units writing one results folder: the second fails.  Two units of one training folder (a
    checkpoint evaluated two ways, e.g. on the frozen and on validation scenarios): it is trained
    once, by the first; the others are "shared" and evaluate after it."""
    seen: dict[Path, str] = {}
    trainers: dict[Path, Unit] = {}
    for unit in units:
        if unit.status != "planned":
            continue
        if unit.train_dir is not None and unit.train_action in ("train", "resume", "stale"):
            key = unit.train_dir.resolve()
            if key in trainers:
                unit.shared_with = trainers[key]
                unit.train_action, unit.train_detail = "shared", f"trained by {trainers[key].name()}"
                unit.core_s -= unit.train_core_s
                unit.train_steps_left = unit.train_core_s = 0.0
            else:
                trainers[key] = unit
        if unit.eval_dir is None:
            continue
        key = unit.eval_dir.resolve()
        if key in seen:
            unit.status, unit.message = "failed", f"writes the same results folder as {seen[key]}: {unit.eval_dir}"
        else:
            seen[key] = unit.name()


def _follow_shared(units: list[Unit]) -> None:
    """A "shared" unit follows its trainer: failed with it, or trained (then its evaluation binds)."""
    for u in units:
        lead = u.shared_with
        if u.status != "planned" or lead is None:
            continue
        if lead.status == "failed":
            u.status, u.message = "failed", f"its training failed: {lead.message}"
        elif lead.train_action == "skip":
            u.train_action = "skip"


# ----------------------------------------------------------------------------- printing the plan

def _hours(core_s: float) -> str:
    return f"{core_s / 3600:.2f}"


def format_plan(spec: Spec, units: list[Unit], rates: Rates, backend: str, workers: int) -> str:
    rows = []
    for i, u in enumerate(units, 1):
        if u.status == "unavailable":
            train, ev = "-", u.message
        elif u.status == "failed" and u.train_action == "-" and u.eval_action == "-":
            train, ev = "-", f"FAILS: {u.message}"
        else:
            train = u.train_action if u.train_action in ("-", "skip") else f"{u.train_action} ({u.train_detail})"
            if u.train_action == "skip":
                train = f"skip ({u.train_detail})"
            ev = f"{u.eval_action} ({u.eval_detail})" if u.eval_action != "-" else "-"
            if u.status == "failed":
                ev = f"FAILS: {u.message}"
        rows.append((str(i), u.cell.table, u.name(), train, ev, _hours(u.core_s) if u.core_s else "0"))
    head = ("#", "table", "cell", "train", "evaluate", "core-h")
    widths = [max(len(r[k]) for r in [head, *rows]) for k in range(4)]
    lines = [f"sweep {spec.path}: {len(units)} cells, backend {backend}, {workers} worker(s)"]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths) + "  {:<}  {:>}"
    lines.append(fmt.format(*head))
    lines += [fmt.format(*r) for r in rows]
    n_train = sum(u.train_action in ("train", "resume") and u.status == "planned" for u in units)
    n_eval = sum(u.eval_action in ("evaluate", "after training") and u.status == "planned" for u in units)
    n_skip = sum(u.status == "planned" and u.eval_action == "skip" and u.train_action in ("-", "skip")
                 for u in units)
    n_stale = sum(u.status == "planned" and "stale" in (u.train_action, u.eval_action) for u in units)
    n_unav = sum(u.status == "unavailable" for u in units)
    n_fail = sum(u.status == "failed" for u in units)
    train_s = sum(u.train_steps_left / rates.steps_per_s(u.planner_name, u.cell.variant, u.profile)[0]
                  for u in units if u.status == "planned" and u.train_action in ("train", "resume"))
    total_s = sum(u.core_s for u in units if u.status == "planned")
    lines.append(f"plan: {n_train} to train, {n_eval} to evaluate, {n_skip} up to date, {n_stale} stale, "
                 f"{n_unav} not available yet, {n_fail} failing; estimated {_hours(total_s)} core-hours "
                 f"({_hours(train_s)} training, {_hours(total_s - train_s)} evaluation; about "
                 f"{_hours(_wall_s(units, rates, workers))} h on {workers} core(s))")
    used = sorted({(u.planner_name, u.cell.variant, u.profile) for u in units
                   if u.status == "planned" and u.train_action in ("train", "resume")})
    for agent, variant, prof in used:
        rate, src = rates.steps_per_s(agent, variant, prof)
        lines.append(f"  rate: training {agent} {variant} ({prof}) {rate:.1f} env steps/s [{src}]")
    evals = sorted({(u.planner_name, u.eval_args.get("env").name if u.eval_args else u.cell.env) for u in units
                    if u.status == "planned" and u.eval_action in ("evaluate", "after training")})
    for planner, env in evals:
        s, src = rates.s_per_episode(planner, env)
        lines.append(f"  rate: evaluating {planner} on {env} {s:.3f} s/episode [{src}]")
    if n_stale:
        lines.append("stale folders are kept; rerun with --rerun-stale to move them aside (<folder>.stale-<time>) "
                     "and redo them")
    return "\n".join(lines)


def _wall_s(units: list[Unit], rates: Rates, workers: int) -> float:
    """Rough wall time: trainings spread over the workers (one core each), then evaluations over all."""
    trains = sorted((u.train_steps_left / rates.steps_per_s(u.planner_name, u.cell.variant, u.profile)[0]
                     for u in units if u.status == "planned" and u.train_action in ("train", "resume")),
                    reverse=True)
    lanes = [0.0] * max(1, workers)
    for t in trains:
        lanes[lanes.index(min(lanes))] += t
    train_s = sum(u.train_steps_left / rates.steps_per_s(u.planner_name, u.cell.variant, u.profile)[0]
                  for u in units if u.status == "planned" and u.train_action in ("train", "resume"))
    eval_s = sum(u.core_s for u in units if u.status == "planned") - train_s
    return max(lanes) + eval_s / max(1, workers)


# ----------------------------------------------------------------------------- running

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

    ``backend`` is ``"local"``, ``"ray"`` or a backend object (``backends.make_backend``; the caller
    closes it).  Failing cells are in ``result.failures`` (their message says why); the others ran.

    Raises:
        ValueError: bad arguments (workers < 1, an unknown backend or profile).
        evaluate.Interrupted, KeyboardInterrupt: Ctrl-C / SIGTERM (rerun to resume).
    """
    from .backends import BACKENDS, make_backend

    if workers < 1:
        raise ValueError(f"--workers {workers} must be >= 1")
    if profile is not None:
        from ..agents.common.profiles import get_profile

        get_profile(profile)  # an unknown profile is bad input, refused before anything
    if isinstance(backend, str) and backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}: choose one of {', '.join(BACKENDS)}")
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
    _follow_shared(units)
    todo = [u for u in units if u.status == "planned"
            and (u.train_action in ("train", "resume", "stale") or u.eval_action in ("evaluate", "after training",
                                                                                        "stale"))]
    if not todo:
        _report(result, echo)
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
    _report(result, echo)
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
            _fail(u, err)
            u.message = f"training failed: {u.message}"
            bar.update()
            continue
        result.trained += 1
        u.train_action = "skip"
    _follow_shared(todo)


def _run_evaluations(todo: list[Unit], backend, workers: int, rates: Rates, result: SweepResult, bar) -> None:
    from .evaluate import evaluate

    for u in todo:
        if u.status != "planned":
            continue
        bar.set_postfix_str(u.name()[:40])
        try:
            if u.eval_action == "after training":
                _plan_evaluation(u, rates)  # the checkpoint exists now: bind its sha256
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
            _fail(u, err)
        bar.update()


def _report(result: SweepResult, echo: Callable[[str], None]) -> None:
    units = result.units
    n_unav = sum(u.status == "unavailable" for u in units)
    n_ok = sum(u.status in ("done", "planned") for u in units)
    echo(f"sweep done: {result.trained} trained, {result.evaluated} evaluated, {n_ok} cells up to date, "
         f"{n_unav} not available yet, {len(result.failures)} failed")
    for u in result.failures:
        echo(f"  FAILED {u.name()}: {u.message}")


def exit_code(result: SweepResult) -> int:
    return 1 if result.failures else 0


__all__ = ["DEFAULT_EVAL_S_PER_EPISODE", "DEFAULT_TRAIN_STEPS_PER_S", "Rates", "SweepResult", "Unit", "format_plan",
           "measure_rates", "plan", "run_sweep"]
