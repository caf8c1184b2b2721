"""Planning a sweep: each cell of a spec (and each seed of a learned one) becomes a ``Unit`` that says
what to train, what to evaluate and what is up to date, reading only (see ``sweep/__init__.py``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..runner.results_folder import ResultsFolder
from .rates import Rates, measure_rates
from .spec import Cell, Spec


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


def _unavailable(planner: str) -> str | None:
    """Why ``planner`` cannot run here (a registered planner whose pip extra is missing), else None; any
    other error (an unknown name, a path that does not import) is raised, and fails its cell."""
    from ..registry import planner_class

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
    from ..agents.common.binding import binding_difference, training_binding, training_dir
    from ..agents.common.checkpoint import MODEL_NAME, read_manifest
    from ..agents.common.profiles import get_profile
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
        diff = binding_difference(manifest, binding)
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


def plan_evaluation(unit: Unit, rates: Rates) -> None:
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
        from ..agents.common.binding import bind_checkpoint

        explicit = frozenset(str(item).partition("=")[0].strip() for item in cell.env_set)
        bound = bind_checkpoint(unit.train_dir, env.name, eval_env=env, explicit=explicit)
        env = bound.evaluation_env(env)  # the boundary rule the model was trained with
        config = bound.planner_config(config)
        variant = bound.variant(cell.eval_label)
    planner = make_planner(cell.planner, **config)
    unit.planner_name = planner.name
    folder = ResultsFolder.bind(cell.out, env, planner, config, variant, cell.scenario_source())
    action, detail, todo = folder.state([s.scenario_id for s in scenarios])
    unit.eval_dir, unit.eval_action, unit.eval_detail, unit.eval_todo = folder.directory, action, detail, todo
    unit.eval_args = {"planner_spec": cell.planner, "planner_config": config, "env": env,
                      "scenarios": scenarios, "variant": variant}
    s, _ = rates.s_per_episode(planner.name, env.name)
    unit.core_s += todo * s


def fail_unit(unit: Unit, err: BaseException) -> None:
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
            fail_unit(unit, err)
            units.append(unit)
            continue
        if why:
            units.append(Unit(cell, status="unavailable", message=why))
            continue
        try:
            learned = planner_class(cell.planner).needs_training
        except ValueError as err:
            unit = Unit(cell)
            fail_unit(unit, err)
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
                plan_evaluation(unit, rates)
            except Exception as err:  # noqa: BLE001 - a planning error belongs to its cell only
                fail_unit(unit, err)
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


def follow_shared(units: list[Unit]) -> None:
    """A "shared" unit follows its trainer: failed with it, or trained (then its evaluation binds)."""
    for u in units:
        lead = u.shared_with
        if u.status != "planned" or lead is None:
            continue
        if lead.status == "failed":
            u.status, u.message = "failed", f"its training failed: {lead.message}"
        elif lead.train_action == "skip":
            u.train_action = "skip"
