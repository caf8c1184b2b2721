"""The ``ste-bench`` command line: argument handling only; the work is in the modules it calls.

    ste-bench [--debug] run --agent NAME --env ENV [--episodes N] [--workers W] [--seed S] [--out DIR]
                  [--variant V] [--config KEY=VALUE ...] [--env-set KEY=VALUE ...] [--repair]
                  [--checkpoint PATH [--allow-other-env]] [--backend local|ray] [--no-progress]
    ste-bench train --agent NAME --env ENV [--profile P] [--variant V] [--seed S] [--out DIR]
    ste-bench sweep --spec FILE [--dry-run] [--backend local|ray] [--workers N] [--profile P] [--rerun-stale]
    ste-bench list
    ste-bench summary DIR
    ste-bench compare DIR_A DIR_B
    ste-bench tables [--results DIR] [--out DIR] [--paper FILE] [--skip-bad] [--allow-fewer]
    ste-bench plot-episode --agent NAME --env ENV --scenario ID [--seed S] [--checkpoint PATH]
                  [--config KEY=VALUE ...] [--env-set KEY=VALUE ...] [--snapshots K] [--out FILE]
    ste-bench figures [--results DIR] [--out DIR] [--only NAME ...]
    ste-bench audit --agent NAME --env ENV [--variant V] [--profile P] [--seed S] [--episodes N]
                  [--checkpoint PATH] [--set FIELD=VALUE ...] [--markdown FILE] [--json FILE]

``run`` scores a planner on the first N (default 1000) frozen eval scenarios of the env, or on N fresh
scenarios of the eval branch drawn with ``--seed S``; rows go to ``DIR/<env>/<planner>[__<variant>]``
(default DIR: ``results/`` of the current directory) and an interrupted run resumes when rerun.

``summary`` reads and checks every folder first (a manifest beside each episodes.csv; every row of the
folder's env, planner and variant, with a known ``reason``) and prints only when all pass.  ``tables``
writes nothing unless ``--results`` holds usable results, no results folder is bad (unreadable, or with
another folder's manifest or rows: ``--skip-bad`` leaves them out), ``--paper`` is the paper's numbers,
and no table fills fewer cells than the one it replaces (``--allow-fewer`` writes it, listing each cell
that goes); it names every results folder it skips.  ``sweep`` checks every field of the spec before
anything runs (``sweep/spec.py``).

Every error gives ONE line on stderr, ``ste-bench: error: <what> ...<the fix>``, and leaves existing
results untouched: exit 2 for bad input, 1 when the planner's code failed (the rows before it are kept).
Ctrl-C exits with 130 and SIGTERM with 143, both saying how many rows were kept.  ``--debug`` (or
``STE_BENCH_DEBUG=1``) adds the traceback, for planner authors.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from pathlib import Path

EXIT_BAD_INPUT = 2
EXIT_PLANNER_FAILED = 1
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141
EXIT_TERMINATED = 143


class _UsageError(Exception):
    """Raised instead of printing usage; ``main`` turns it into the one-line error."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (``ste-bench: error: ...``), not the usage block."""

    def error(self, message: str):  # noqa: D102 - argparse hook
        raise _UsageError(f"{message} (see `ste-bench {self.prog.split()[-1]} --help`)"
                          if " " in self.prog else f"{message} (see `ste-bench --help`)")


def _one_line(msg: str) -> str:
    return " ".join(str(msg).split())


def _fail(msg: str, code: int = EXIT_BAD_INPUT) -> int:
    print(f"ste-bench: error: {_one_line(msg)}", file=sys.stderr)
    return code


# ----------------------------------------------------------------------------- --config / --env-set parsing
# (kept importable from here: ``from ste_bench.cli import parse_config, parse_config_value``)

from .config_values import parse_config, parse_config_value  # noqa: E402,F401
from .envs import EnvSpec  # noqa: E402
from .envs.overrides import _SCENARIO_FIELDS, apply_env_overrides  # noqa: E402,F401

# ----------------------------------------------------------------------------- commands

def _cmd_run(args) -> int:
    from .envs import load_env
    from .sim.scenario import check_episode_count

    check_episode_count(args.episodes)
    if args.workers < 1:
        raise ValueError(f"--workers {args.workers} must be >= 1 (number of worker processes)")
    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed {args.seed} must be >= 0")
    variant = args.variant
    env = apply_env_overrides(load_env(args.env), args.env_set, frozen=args.seed is None)
    # The runner (Numba, pandas) only now: a bad env or option above is refused without loading it.
    from .report.console import print_summary
    from .runner.evaluate import evaluate
    from .runner.records import load_results
    from .sim.scenario import eval_scenarios

    config, label, env = _checkpoint_config(args, env, parse_config(args.config))
    if label is not None and variant == "default":
        variant = label
    scenarios = eval_scenarios(env, args.episodes, args.seed, draw_hint="--seed S")
    if args.seed is None:
        source, where = {"kind": "frozen"}, "frozen eval set"
    else:
        source, where = {"kind": "seed", "seed": args.seed}, f"eval branch, seed {args.seed}"
    result = evaluate(args.agent, config, env, scenarios, args.workers, args.out, variant=variant,
                      progress=not args.no_progress, scenario_source=source, repair=args.repair,
                      backend=args.backend)
    df = load_results(result.run_dir)
    df = df[df["scenario_id"].isin(result.scenario_ids)]
    header = (f"{df['planner'].iloc[0] if len(df) else args.agent} on {env.name} (v{env.version}), "
              f"{where} -> {result.run_dir} [{result.n_new} new, {result.n_skipped} already there]")
    if env.has_mismatch:
        from .sim.mismatch import describe

        header += f"\n  model mismatch: {describe(env)}"
    print_summary(df, env.success_radius, header)
    return 0


def _cmd_train(args) -> int:
    from .agents.common.profiles import get_profile
    from .envs import load_env
    from .registry import planner_class

    if args.seed < 0:
        raise ValueError(f"--seed {args.seed} must be >= 0")
    if args.threads < 1:
        raise ValueError(f"--threads {args.threads} must be >= 1")
    profile = get_profile(args.profile)
    env = load_env(args.env)
    cls = planner_class(args.agent)
    if not cls.needs_training:
        raise ValueError(f"planner {args.agent!r} is training-free; run it with `ste-bench run --agent {args.agent}`")
    try:
        import torch
    except ModuleNotFoundError:
        raise ValueError(f"{args.agent} needs the drl extra: `pip install -e .[drl]` "
                         "(torch is not installed)") from None
    torch.set_num_threads(args.threads)
    planner = cls(variant=args.variant)
    directory = planner.learn(args.env, profile.name, Path(args.out), seed=args.seed, progress=not args.no_progress,
                              empty_buffer=args.resume_empty_buffer)
    from .agents.common.checkpoint import read_manifest

    m = read_manifest(directory) or {}
    print(f"{args.agent} ({m.get('variant')}) on {env.name}, profile {profile.name}, seed {args.seed} -> {directory}\n"
          f"  env steps {m.get('env_steps')}, gradient steps {m.get('grad_steps')}, episodes {m.get('episodes')}, "
          f"wall {m.get('wall_time_s')} s ({m.get('env_steps_per_s')} env steps/s)\n"
          f"  evaluate: ste-bench run --agent {args.agent} --env {args.env} --checkpoint {directory}")
    return 0


def _cmd_curve(args) -> int:
    from .curve import score_curve
    from .sim.scenario import check_episode_count

    check_episode_count(args.episodes)
    if args.workers < 1:
        raise ValueError(f"--workers {args.workers} must be >= 1 (number of worker processes)")
    if args.seed < 0:
        raise ValueError(f"--seed {args.seed} must be >= 0")
    for directory in args.dirs:
        curve = score_curve(directory, args.episodes, args.seed, args.workers, progress=not args.no_progress,
                            backend=args.backend)
        print(f"{directory}: validation curve on {args.episodes} scenarios of the eval branch, seed {args.seed}")
        for r in curve.itertuples():
            mark = (" final" if r.final else "") + (" <- best on validation" if r.best else "")
            print(f"  {r.env_steps:>9,d} env steps  SR {100 * r.sr:5.1f} % [{100 * r.sr_lo:.1f}, "
                  f"{100 * r.sr_hi:.1f}]  MTD {r.mtd_m:6.1f} m{mark}")
    return 0


def _cmd_list(args) -> int:
    from .registry import planner_class, registered

    rows = []
    for name, target in registered().items():
        try:
            kind = "learned" if planner_class(name).needs_training else "training-free"
        except ValueError as err:
            kind = f"unavailable: {_one_line(err)}"
        rows.append((name, target, kind))
    if not rows:
        print("no planners registered")
        return 0
    w0 = max(len(r[0]) for r in rows + [("name", "", "")])
    w1 = max(len(r[1]) for r in rows + [("", "target", "")])
    print(f"{'name':<{w0}}  {'target':<{w1}}  kind")
    for name, target, kind in rows:
        print(f"{name:<{w0}}  {target:<{w1}}  {kind}")
    print("\nAny Planner subclass also runs by path: ste-bench run --agent package.module:Class --env 2")
    return 0


def _cmd_summary(args) -> int:
    from .report.console import print_summary
    from .runner.records import MANIFEST_NAME, check_row_count, find_results, load_results, read_manifest

    path = Path(args.dir)
    if not path.exists():
        raise ValueError(f"{path} does not exist; give a results folder written by `ste-bench run`")
    files = find_results(path)
    if not files:
        raise ValueError(f"no episodes.csv at or below {path}; give a results folder written by `ste-bench run`")
    # Every folder is read and checked before anything is printed: a bad one is one line, no partial output.
    loaded = []
    for csv_path in files:
        d = csv_path.parent
        manifest = read_manifest(d)
        if manifest is None:
            raise ValueError(f"{csv_path} has no {MANIFEST_NAME} beside it, so its config (env, success radius) "
                             "is unknown; summarise a folder written by `ste-bench run`, or rerun the evaluation "
                             "into a new --out")
        try:
            radius = float(manifest["config"]["env"]["spec"]["success_radius"])
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"cannot summarise {d}: its manifest lacks {err}; rerun `ste-bench run` into a "
                             "new --out") from None
        df = load_results(csv_path, manifest["config"])  # rows of another folder: refused
        check_row_count(d, manifest, len(df))  # rows the manifest says were written but are gone: refused
        loaded.append((d, df, radius))
    for i, (d, df, radius) in enumerate(loaded):
        name = f"{df['planner'].iloc[0]} on {df['env'].iloc[0]}" if len(df) else d.name
        if i:
            print()
        print_summary(df, radius, f"{name} -> {d}" + _mismatch_line(read_manifest(d)))
    return 0


def _mismatch_line(manifest: dict | None) -> str:
    """The header line that names a results folder's model mismatch (empty when it has none)."""
    from .sim.mismatch import MODEL_FIELDS, level_of, model_fields

    spec = (((manifest or {}).get("config") or {}).get("env") or {}).get("spec") or {}
    if not isinstance(spec, dict) or model_fields(spec) == dict(MODEL_FIELDS):
        return ""
    fields = {k: v for k, v in model_fields(spec).items() if v != MODEL_FIELDS[k]}
    level = level_of(spec)
    named = f"the level {level!r}" if level else "not one of the levels"
    return (f"\n  model mismatch ({named}): " + ", ".join(f"{k} = {v}" for k, v in fields.items()))


def _cmd_compare(args) -> int:
    from .report.console import print_comparison
    from .report.metrics import paired_comparison
    from .runner.records import CSV_NAME, check_row_count, load_results, read_manifest

    frames, sources = [], []
    for d in (args.a, args.b):
        path = Path(d)
        if not (path / CSV_NAME).is_file():
            raise ValueError(f"{path} has no {CSV_NAME}; give two results folders written by `ste-bench run`")
        manifest = read_manifest(path) or {}
        config = manifest.get("config")
        frames.append(load_results(path, config))
        check_row_count(path, manifest, len(frames[-1]))
        sources.append((config or {}).get("scenarios"))
    a, b = frames
    # Scenario ids pair episodes only within one draw (the frozen set, or one --seed).
    if sources[0] != sources[1]:
        raise ValueError(f"{args.a} used scenarios {sources[0]} but {args.b} used {sources[1]}: "
                         "pair runs made on the same draw (both frozen, or the same --seed)")
    if len(a) and len(b) and (a["env"].iloc[0] != b["env"].iloc[0]):
        raise ValueError(f"{args.a} is on {a['env'].iloc[0]} but {args.b} on {b['env'].iloc[0]}: "
                         "a paired comparison needs the same env's scenarios")
    c = paired_comparison(a["scenario_id"], a["success"], a["distance_m"],
                          b["scenario_id"], b["success"], b["distance_m"])
    if c.n_shared == 0:
        raise ValueError("the two folders share no scenario ids; run both on the same frozen set or --seed")
    print_comparison(c, a, b, args.a, args.b)
    for label, path in (("A", args.a), ("B", args.b)):
        line = _mismatch_line(read_manifest(Path(path)))
        if line:
            print(f"{label} ({path}): {line.strip()}")
    return 0


def _checkpoint_config(args, env, config: dict) -> tuple[dict, str | None, EnvSpec]:
    """``config`` with ``checkpoint`` bound (``binding.bind_checkpoint``) from ``--checkpoint PATH`` or
    ``--config checkpoint=PATH`` alike, the checkpoint's results label (profile, variant, seed;
    None without a checkpoint) and the env to score it on (``env`` under the boundary rule the model
    was trained with, ``CheckpointBinding.evaluation_env``).  The folder must be a training folder with
    a manifest, trained on ``env`` unless ``--allow-other-env``; a learned planner without a checkpoint
    is refused."""
    from .registry import planner_class

    given = args.checkpoint if args.checkpoint is not None else config.get("checkpoint")
    if args.checkpoint is not None and "checkpoint" in config:
        raise ValueError("give the checkpoint once: --checkpoint PATH or --config checkpoint=PATH, not both")
    if given is None:
        if planner_class(args.agent).needs_training:
            raise ValueError(f"{args.agent} is a learned planner: pass --checkpoint PATH of a model from "
                             f"`ste-bench train --agent {args.agent} --env {env.name}`")
        if args.allow_other_env or args.allow_incomplete:
            flag = "--allow-other-env" if args.allow_other_env else "--allow-incomplete"
            raise ValueError(f"{flag} only applies with --checkpoint")
        return config, None, env
    from .agents.common.binding import bind_checkpoint

    explicit = frozenset(item.partition("=")[0].strip() for item in getattr(args, "env_set", None) or [])
    bound = bind_checkpoint(str(given), env.name, allow_other_env=args.allow_other_env,  # refuses another env's
                            allow_incomplete=args.allow_incomplete, eval_env=env, explicit=explicit)
    return bound.planner_config(config), bound.label, bound.evaluation_env(env, explicit="boundary" in explicit)


def _one_scenario(env, scenario_id: int, seed: int | None):
    """Scenario ``scenario_id`` of the env's frozen eval set, or of the eval-branch draw ``--seed S``."""
    from .sim.scenario import frozen_eval_scenarios, sample_scenarios

    if seed is not None:
        if seed < 0:
            raise ValueError(f"--seed {seed} must be >= 0")
        if scenario_id < 0:
            raise ValueError(f"--scenario {scenario_id} must be >= 0 (an index of the --seed {seed} draw)")
        return sample_scenarios(env, 1, seed=seed, start=scenario_id)[0]
    scenarios = frozen_eval_scenarios(env)
    if not 0 <= scenario_id < len(scenarios):
        raise ValueError(f"--scenario {scenario_id} is not in the frozen eval set of {env.name}: valid ids are "
                         f"0..{len(scenarios) - 1} (or add --seed S to draw fresh scenarios)")
    return scenarios[scenario_id]


def _cmd_plot_episode(args) -> int:
    from .envs import load_env
    from .registry import make_planner
    from .report._mpl import check_suffix
    from .runner.trace import trace_episode

    if args.snapshots < 1:
        raise ValueError(f"--snapshots {args.snapshots} must be >= 1 (panels of particles; the last is the end)")
    out = check_suffix(args.out) if args.out is not None else None
    env = apply_env_overrides(load_env(args.env), args.env_set, frozen=args.seed is None)
    scenario = _one_scenario(env, args.scenario, args.seed)
    config, _, env = _checkpoint_config(args, env, parse_config(args.config))
    planner = make_planner(args.agent, **config)
    if out is None:
        out = Path(f"episode_{planner.name}_{env.name}_{scenario.scenario_id}.png")
    trace = trace_episode(planner, env, scenario, snapshot_steps=args.snapshots)
    from .report.episode_plot import outcome_text, plot_episode

    plot_episode(trace, out)
    print(f"{out}: {trace.planner} on {env.name}, scenario {scenario.scenario_id}: {outcome_text(trace)}")
    return 0


def _cmd_figures(args) -> int:
    from .report.figures import make_figures

    for line in make_figures(args.results, args.out, only=args.only):
        print(line)
    return 0


def _cmd_tables(args) -> int:
    import time

    from .report.tables import make_tables

    t0 = time.perf_counter()
    run = make_tables(args.results, args.out, args.paper, skip_bad=args.skip_bad, allow_fewer=args.allow_fewer)
    for skip in run.skipped:
        why = " (bad; --skip-bad)" if skip.bad else ""
        print(f"skipped {skip.rel}{why}: {skip.reason}")
    for cell in run.lost:
        print(f"cell gone: {cell}")
    print(f"{len(run.paths)} files in {args.out}/ from {run.n_folders} results folders in {args.results}/ "
          f"({len(run.skipped)} skipped, {time.perf_counter() - t0:.1f} s): " + ", ".join(p.name for p in run.paths))
    return 0


def _cmd_sweep(args) -> int:
    from .agents.common.profiles import get_profile
    from .sweep import exit_code, run_sweep
    from .sweep.spec import load_spec

    spec = load_spec(args.spec)  # every field checked: a bad one is refused before anything runs
    if args.profile is not None:
        try:
            get_profile(args.profile)
        except ValueError as err:
            raise ValueError(f"--profile: {err}") from None
    result = run_sweep(spec, backend=args.backend, workers=args.workers, profile=args.profile,
                       dry_run=args.dry_run, rerun_stale=args.rerun_stale, progress=not args.no_progress)
    return exit_code(result)


def _cmd_audit(args) -> int:
    import json

    from .audit import audit, to_dict, to_markdown
    from .envs import load_env

    env = load_env(args.env)
    overrides = parse_config(args.set, "--set", dotted=True)
    outputs = [Path(p) for p in (args.markdown, args.json) if p]
    _check_outputs(outputs)  # before the audit runs: a bad --json is refused without writing --markdown
    result = audit(args.agent, env, variant=args.variant, profile=args.profile, seed=args.seed,
                   episodes=args.episodes, checkpoint=args.checkpoint, progress=not args.no_progress,
                   overrides=overrides)
    text = to_markdown(result)
    print(text, end="")
    from .provenance import write_text_atomic

    if args.markdown:
        write_text_atomic(args.markdown, text)
    if args.json:
        write_text_atomic(args.json, json.dumps(to_dict(result), indent=1) + "\n")
    return 0


def _check_outputs(paths: list[Path]) -> None:
    """Refuse output files that could not all be written, before any is: two options naming one file,
    a folder that does not exist, or a path that is a folder."""
    seen = set()
    for p in paths:
        key = p.resolve()
        if key in seen:
            raise ValueError(f"{p} is given for two outputs; give each output its own file")
        seen.add(key)
        if p.is_dir():
            raise ValueError(f"{p} is a folder; give a file path for the output")
        if not p.parent.is_dir():
            raise ValueError(f"the folder of {p} does not exist; create it or give another path")


#: Commands that write nothing to resume from: an interrupted one simply starts over.
NOT_RESUMABLE = {"audit", "plot-episode", "summary", "compare", "list", "tables", "figures"}


def _after_stop(args) -> str:
    """What to do after an interrupted command: rerun to resume, or rerun from the start."""
    if getattr(args, "command", None) in NOT_RESUMABLE:
        return f"`{args.command}` keeps nothing to resume from: rerun it to start over"
    return "rerun the same command to resume"


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ste-bench", description="Benchmark source term estimation planners.")
    p.add_argument("--debug", action="store_true",
                   help="print the traceback with every error (also STE_BENCH_DEBUG=1); anywhere on the line")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="evaluate a planner on an env's eval scenarios")
    r.add_argument("--agent", required=True,
                   help="registered name (see `ste-bench list`) or package.module:Class")
    r.add_argument("--env", required=True, help="env1, env2 (or 1, 2), real_a, real_b, or a .toml path")
    r.add_argument("--episodes", type=int, default=1000, help="number of scenarios (default 1000)")
    r.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    r.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: a process pool of --workers (default); ray: Ray tasks on the cluster at "
                        "RAY_ADDRESS, else on a local Ray of --workers CPUs (the ray extra)")
    r.add_argument("--seed", type=int, default=None,
                   help="draw N fresh eval-branch scenarios with this seed instead of the frozen set")
    r.add_argument("--out", default="results", help="results root (default: ./results)")
    r.add_argument("--variant", default="default", help="label of a variant (results folder planner__V)")
    r.add_argument("--config", action="append", default=[], metavar="KEY=VALUE",
                   help="planner hyperparameter, repeatable (TOML value or bare word)")
    r.add_argument("--env-set", action="append", default=[], metavar="KEY=VALUE",
                   help="override an env field, repeatable (e.g. convergence_metric=normalised_std); "
                        "recorded in the manifest")
    r.add_argument("--repair", action="store_true",
                   help="drop a truncated final row of episodes.csv (the original is backed up)")
    r.add_argument("--checkpoint", default=None, metavar="PATH",
                   help="trained model of a learned planner (a training folder or its model.zip); the results "
                        "folder is labelled with its profile unless --variant is given")
    r.add_argument("--allow-other-env", action="store_true",
                   help="score a checkpoint on an env it was not trained on (the results folder then names "
                        "the training env)")
    r.add_argument("--allow-incomplete", action="store_true",
                   help="score the last checkpoint of an unfinished training (the results folder then says "
                        "incomplete<env steps>); without it such a folder is refused")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)

    c = sub.add_parser("curve", help="score a training's snapshots and final model on validation scenarios "
                                     "(its validation curve, DIR/curve.csv; resumes)")
    c.add_argument("dirs", nargs="+", metavar="DIR", help="training folders (results/train/<env>/<agent>/...)")
    c.add_argument("--episodes", type=int, default=100, help="validation scenarios per point (default 100)")
    c.add_argument("--seed", type=int, default=7, help="the eval branch's draw (default 7; never the frozen set)")
    c.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    c.add_argument("--backend", choices=["local", "ray"], default="local", help="as for `run`")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    c.set_defaults(func=_cmd_curve)

    t = sub.add_parser("train", help="train a learned planner under a named budget profile (resumes)")
    t.add_argument("--agent", required=True, help="a learned planner, e.g. cig_rl")
    t.add_argument("--env", required=True, help="env1, env2 (or 1, 2), real_a, real_b, or a .toml path")
    t.add_argument("--profile", default="short",
                   help="smoke (seconds), screen (the first 50k steps of short), short (150k env steps), long (1M) "
                        "or paper")
    t.add_argument("--variant", default="default", help="ablation / sensitivity variant (e.g. wo_curiosity, eta_2.5)")
    t.add_argument("--seed", type=int, default=0, help="training seed: scenario stream and network init (default 0)")
    t.add_argument("--out", default="results", help="results root (default: ./results); folder OUT/train/...")
    t.add_argument("--threads", type=int, default=1, help="torch threads (default 1: one core per training)")
    t.add_argument("--resume-empty-buffer", action="store_true",
                   help="resume a training whose replay_buffer.pkl is gone with an empty buffer (the manifest "
                        "records it as buffer_lost_at; without this flag such a folder is refused)")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.set_defaults(func=_cmd_train)

    sw = sub.add_parser("sweep", help="every cell of a spec: train what is missing, evaluate what is stale "
                                      "(resumes; prints the plan first)")
    sw.add_argument("--spec", required=True, metavar="FILE", help="a sweep spec, e.g. paper_tables/specs/paper.toml")
    sw.add_argument("--dry-run", action="store_true", help="print the plan and its estimated core-hours, run nothing")
    sw.add_argument("--backend", choices=("local", "ray"), default="local",
                    help="local: a process pool of --workers (default); ray: the cluster at RAY_ADDRESS, else a "
                         "local Ray of --workers CPUs")
    sw.add_argument("--workers", type=int, default=1,
                    help="parallel trainings / evaluation workers (default 1; the local Ray's CPUs)")
    sw.add_argument("--profile", default=None, help="training profile for every learned cell (overrides the spec)")
    sw.add_argument("--rerun-stale", action="store_true",
                    help="move folders bound to another config aside (<folder>.stale-<time>) and redo them")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.set_defaults(func=_cmd_sweep)

    ls = sub.add_parser("list", help="show the registered planners")
    ls.set_defaults(func=_cmd_list)

    s = sub.add_parser("summary", help="re-print the metrics of a results folder (or every one below it)")
    s.add_argument("dir", help="a results folder, an env folder or the results root")
    s.set_defaults(func=_cmd_summary)
    c = sub.add_parser("compare", help="paired comparison of two results folders on their shared scenarios")
    c.add_argument("a", help="results folder of planner A (e.g. results/env2/infotaxis)")
    c.add_argument("b", help="results folder of planner B")
    c.set_defaults(func=_cmd_compare)
    tb = sub.add_parser("tables", help="the paper's Tables III-VI and a stop-rule table from results (Markdown, LaTeX)")
    tb.add_argument("--results", default="results", help="results root (default: ./results)")
    tb.add_argument("--out", default="paper_tables", help="output folder (default: ./paper_tables)")
    tb.add_argument("--paper", default="paper_tables/paper_numbers.toml", metavar="FILE",
                    help="the paper's numbers (default: ./paper_tables/paper_numbers.toml)")
    tb.add_argument("--skip-bad", action="store_true",
                    help="leave out (and name) results folders that do not read or are not their own "
                         "(truncated, binary or header-only episodes.csv, a missing or foreign manifest, a "
                         "dangling symlink) instead of refusing to write anything")
    tb.add_argument("--allow-fewer", action="store_true",
                    help="write tables even when they fill fewer cells than the ones in --out (every cell "
                         "that goes is listed)")
    tb.set_defaults(func=_cmd_tables)

    pe = sub.add_parser("plot-episode", help="draw one episode of a planner (path, readings, particles, estimate)")
    pe.add_argument("--agent", required=True, help="registered name (see `ste-bench list`) or package.module:Class")
    pe.add_argument("--env", required=True, help="env1, env2 (or 1, 2), real_a, real_b, or a .toml path")
    pe.add_argument("--scenario", type=int, required=True, metavar="ID",
                    help="scenario id: of the env's frozen eval set (0..999), or of the --seed S draw")
    pe.add_argument("--seed", type=int, default=None, help="draw the scenario from the eval branch with this seed")
    pe.add_argument("--checkpoint", default=None, metavar="PATH", help="trained model of a learned planner")
    pe.add_argument("--allow-other-env", action="store_true", help="draw a checkpoint on an env it was not trained on")
    pe.add_argument("--allow-incomplete", action="store_true",
                    help="draw the last checkpoint of an unfinished training")
    pe.add_argument("--config", action="append", default=[], metavar="KEY=VALUE",
                    help="planner hyperparameter, repeatable")
    pe.add_argument("--env-set", action="append", default=[], metavar="KEY=VALUE",
                    help="override an env field, repeatable")
    pe.add_argument("--snapshots", type=int, default=4, help="panels of particles, evenly spaced in time (default 4)")
    pe.add_argument("--out", default=None, metavar="FILE",
                    help="PNG or PDF by suffix (default: episode_<planner>_<env>_<id>.png here)")
    pe.set_defaults(func=_cmd_plot_episode)

    fg = sub.add_parser("figures", help="the paper's figures (Figs. 1b, 4-7) from results, as PNG and PDF")
    fg.add_argument("--results", default="results", help="results root (default: ./results)")
    fg.add_argument("--out", default="paper_tables/figures", help="output folder (default: paper_tables/figures)")
    fg.add_argument("--only", action="append", default=None, metavar="NAME",
                    help="make only this figure, repeatable (fig1b, fig4, fig5, fig6, fig7, robustness)")
    fg.set_defaults(func=_cmd_figures)

    au = sub.add_parser("audit", help="drive reference behaviours through a learned planner's training env and "
                                      "show what its reward pays each (no training)")
    au.add_argument("--agent", required=True, help="a learned planner (see `ste-bench list`)")
    au.add_argument("--env", required=True, help="env1, env2 (or 1, 2), real_a, real_b, or a .toml path")
    au.add_argument("--variant", default="default", help="the agent's training variant (default: default)")
    au.add_argument("--profile", default="short", help="training profile whose filter and step limit to use "
                                                       "(default short)")
    au.add_argument("--seed", type=int, default=7, help="eval-branch draw of the validation scenarios (default 7)")
    au.add_argument("--episodes", type=int, default=60, help="validation scenarios (default 60)")
    au.add_argument("--checkpoint", default=None, metavar="PATH", help="also drive this trained model")
    au.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="audit another reading of the agent's config, e.g. reward.trace_floor=1.0 (repeatable)")
    au.add_argument("--markdown", default=None, metavar="FILE", help="also write the Markdown table here")
    au.add_argument("--json", default=None, metavar="FILE", help="also write the numbers as JSON here")
    au.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    au.set_defaults(func=_cmd_audit)
    return p


def _debug_wanted(argv: list[str]) -> bool:
    return "--debug" in argv or os.environ.get("STE_BENCH_DEBUG", "").strip() not in ("", "0")


def _report(err: BaseException, debug: bool) -> None:
    """With --debug, the traceback (and a worker's) before the one line."""
    if not debug:
        return
    traceback.print_exception(err)
    worker_tb = getattr(err, "worker_traceback", "")
    if worker_tb:
        print(f"--- in the worker process:\n{worker_tb}", file=sys.stderr)


def _silence_stdout() -> None:
    """After a broken pipe (``ste-bench summary ... | head``): point stdout at /dev/null so the
    interpreter's final flush does not raise again."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code.

    0 ok; 1 the planner's code failed (at import, in ``__init__`` or in an episode: rows before it kept)
    or an internal error; 2 bad input (one line, nothing changed); 130 Ctrl-C and 143 SIGTERM (rows
    written so far kept); 141 the reader of stdout went away.
    With ``--debug`` (or ``STE_BENCH_DEBUG=1``) every error also prints its traceback.
    """
    from .errors import Interrupted, PlannerError, Terminated, UserCodeError, handle_sigterm

    argv = sys.argv[1:] if argv is None else list(argv)
    debug = _debug_wanted(argv)
    argv = [a for a in argv if a != "--debug"]
    try:
        args = build_parser().parse_args(argv)
    except _UsageError as err:
        return _fail(str(err))
    try:
        with handle_sigterm():
            code = args.func(args)
            sys.stdout.flush()  # a closed pipe surfaces here, not in the interpreter's exit
            return code
    except Interrupted as err:
        print(f"ste-bench: {err}", file=sys.stderr)
        return EXIT_TERMINATED if err.how.startswith("terminated") else EXIT_INTERRUPTED
    except Terminated:
        print(f"ste-bench: terminated (SIGTERM); {_after_stop(args)}", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print(f"ste-bench: interrupted; {_after_stop(args)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except PlannerError as err:
        _report(err, debug)
        return _fail(f"{err} (rows written before it are kept; rerun with --debug for the traceback)",
                     EXIT_PLANNER_FAILED)
    except UserCodeError as err:  # the planner's module or __init__ failed: nothing was written
        _report(err, debug)
        return _fail(str(err), EXIT_PLANNER_FAILED)
    except ValueError as err:
        _report(err, debug)
        return _fail(str(err))
    except OSError as err:
        _report(err, debug)
        what = f"{err.filename}: " if err.filename else ""
        return _fail(f"cannot read or write {what}{err.strerror or err}; make the folder writable, free disk "
                     "space, or use --out ANOTHER_DIR (existing results are untouched)")
    except Exception as err:  # a bug in ste-bench itself: still one line, the traceback on request
        _report(err, debug)
        return _fail(f"internal error {type(err).__name__}: {err}; rerun with --debug and report the traceback",
                     EXIT_PLANNER_FAILED)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
