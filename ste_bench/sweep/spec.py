"""Sweep specs: every table cell (planner, variant, env, profile, seeds) in one TOML file.

``ste-bench sweep --spec FILE`` (``sweep/``) reads one of these, trains what is missing and
evaluates what is stale.  ``paper_tables/specs/paper.toml`` lists the paper's tables;
``paper_tables/specs/smoke.toml`` is a small one for tests.  The format::

    [defaults]                       # every key optional; each applies to every cell that does not set it
    envs = ["env1", "env2"]          # env presets (or .toml paths)
    episodes = 1000                  # the first N frozen eval scenarios of each env
    out = "results"                  # results root: rows go to OUT/<env>/<planner>[__<variant>]/
    train_out = "results"            # training root: checkpoints go to TRAIN_OUT/train/<env>/...
    profile = "short"                # training profile of learned planners (smoke, screen, short, paper)
    seeds = [0]                      # training seeds of learned planners
    env_set = { }                    # env overrides for evaluation, as --env-set (merged under a cell's)

    [[cells]]                        # one entry per row of a table; it expands to envs x variants (x seeds)
    table = "III"                    # a free label, shown in the plan
    planner = "infotaxis"            # a registered name or package.module:Class
    env = "env1"                     # or envs = [...]
    variant = "h8"                   # or variants = [...]; see below
    config = { n_headings = 8 }      # planner config, as --config (training-free planners only)
    env_set = { convergence_threshold = 1.0 }   # as --env-set: evaluation only (never retrains)
    out = "results/stop_1m"          # this cell's results root
    episodes = 1000
    seeds = [0, 1]                   # or seed = 0 (learned planners only)
    profile = "short"                # (learned planners only; `sweep --profile P` overrides every cell)
    eval_seed = 7                    # evaluate on `episodes` scenarios of the eval-branch draw `--seed 7`
                                     # (validation scenarios, for choosing configurations) instead of the
                                     # first `episodes` frozen ones (the numbers we report)
    eval_label = "stoch"             # learned planners: appended to the results label (required with config)

What a cell stands for:

* **Training-free planner**: ``ste-bench run --agent PLANNER --env ENV --episodes N --out OUT
  [--variant V] [--config K=V ...] [--env-set K=V ...]`` (``variant`` is the results-folder label).
* **Learned planner**: for each seed, ``ste-bench train --agent PLANNER --env ENV --profile P --variant V
  --seed S --out TRAIN_OUT`` (``variant`` is the training variant: ``wo_curiosity``, ``eta_2.5``), then
  ``ste-bench run --agent PLANNER --env ENV --checkpoint <that folder> --out OUT [--env-set ...]`` (the
  results folder is labelled by the checkpoint: ``cig_rl__short``, ``cig_rl__wo_curiosity-short-seed1``).
  ``env_set`` changes the evaluation only: a stop-rule row scores the checkpoint trained on the preset.
  ``config`` of a learned cell holds *evaluation options* (``action = "stochastic"``, ``feasible = true``:
  ``ste_bench/agents/README.md``), never training ones (those are the variant's), and needs an
  ``eval_label`` so that two evaluation modes of one checkpoint never share a results folder
  (``cig_rl__short-seed1-stoch``).
* A planner that is not registered (yet) is listed in the plan as "not available yet" and skipped;
  the rest of the sweep runs.

Values are TOML values (``config = { reading_grid = "legacy" }``); relative paths are relative to the
current directory, like the CLI's ``--out``.  A malformed spec (an unknown key, a wrong type) is refused
as a whole (``SpecError``, one line naming the cell and the key); a cell whose values are wrong in a way
only the planner or env can tell (an unknown variant, a bad config value) fails on its own when the
sweep plans it, and the others run.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

DEFAULTS = {"envs": ("env1", "env2"), "episodes": 1000, "out": "results", "train_out": "results",
            "profile": "short", "seeds": (0,), "env_set": {}}
_DEFAULT_KEYS = set(DEFAULTS)
_CELL_KEYS = {"table", "planner", "env", "envs", "variant", "variants", "config", "env_set", "out", "train_out",
              "episodes", "seed", "seeds", "profile", "note", "eval_seed", "eval_label"}


class SpecError(ValueError):
    """The spec file cannot be read or breaks the format (one line: the file, the cell, the key)."""


@dataclass(frozen=True)
class Cell:
    """One (planner, env, variant) of a spec, with the seeds and profile a learned planner trains with.

    Attributes:
        index: 1-based position of its ``[[cells]]`` entry in the file (for messages).
        table: the entry's free label.
        planner: registered name or ``module:Class``.
        env: env preset name or path.
        variant: results label (training-free) or training variant (learned).
        config: planner config (training-free planners).
        env_set: evaluation env overrides as ``KEY=VALUE`` strings (``envs.overrides``).
        episodes, out, train_out, profile, seeds: as in the module docstring.
        eval_seed: None: the first ``episodes`` frozen eval scenarios; S: ``episodes`` scenarios of the
            eval-branch draw with seed S (validation).
        eval_label: suffix of a learned planner's results label ("" for none).
    """

    index: int
    table: str
    planner: str
    env: str
    variant: str
    config: dict = field(default_factory=dict)
    env_set: tuple[str, ...] = ()
    episodes: int = 1000
    out: str = "results"
    train_out: str = "results"
    profile: str = "short"
    seeds: tuple[int, ...] = (0,)
    eval_seed: int | None = None
    eval_label: str = ""

    def scenario_source(self) -> dict:
        """The run record's scenario source: ``{"kind": "frozen"}`` or ``{"kind": "seed", "seed": S}``."""
        return {"kind": "frozen"} if self.eval_seed is None else {"kind": "seed", "seed": self.eval_seed}

    def label(self) -> str:
        leaf = self.planner if self.variant == "default" else f"{self.planner}__{self.variant}"
        return f"{leaf} {self.env}"


@dataclass(frozen=True)
class Spec:
    path: Path
    cells: tuple[Cell, ...]


def toml_text(value) -> str:
    """A TOML value as the text ``--config`` / ``--env-set`` would be given (``parse_config_value`` reads
    it back to the same value)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    raise TypeError(f"unsupported value {value!r}")


def _names(where: str, entry: dict, one: str, many: str, default) -> tuple:
    if one in entry and many in entry:
        raise SpecError(f"{where}: give {one} or {many}, not both")
    if one in entry:
        values = [entry[one]]
    elif many in entry:
        values = entry[many]
        if not isinstance(values, list) or not values:
            raise SpecError(f"{where}: {many} must be a non-empty list")
    else:
        values = list(default)
    return tuple(values)


def _check_type(where: str, key: str, value, kind, what: str) -> None:
    if isinstance(value, bool) and kind is not bool or not isinstance(value, kind):
        raise SpecError(f"{where}: {key} = {value!r} must be {what}")


def _str_list(where: str, key: str, values: tuple) -> None:
    for v in values:
        _check_type(where, key, v, str, "a string (or a list of strings)")


def load_spec(path: str | Path) -> Spec:
    """Read and check a spec file; returns its cells in file order (envs, then variants, per entry).

    Raises:
        SpecError: unreadable file, TOML syntax, an unknown key or a value of the wrong type.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SpecError(f"spec {p} does not exist; see paper_tables/specs/ for examples") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SpecError(f"cannot read spec {p}: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise SpecError(f"spec {p} is not valid TOML: {err}") from None
    unknown = set(data) - {"defaults", "cells"}
    if unknown:
        raise SpecError(f"spec {p}: unknown top-level key(s) {', '.join(sorted(unknown))}; expected [defaults] "
                        "and [[cells]]")
    defaults = dict(DEFAULTS)
    given = data.get("defaults", {})
    if not isinstance(given, dict):
        raise SpecError(f"spec {p}: defaults must be a table ([defaults])")
    bad = set(given) - _DEFAULT_KEYS
    if bad:
        raise SpecError(f"spec {p} [defaults]: unknown key(s) {', '.join(sorted(bad))}; choose from "
                        f"{', '.join(sorted(_DEFAULT_KEYS))}")
    defaults.update(given)
    entries = data.get("cells", [])
    if not isinstance(entries, list) or not entries or not all(isinstance(e, dict) for e in entries):
        raise SpecError(f"spec {p}: needs at least one [[cells]] entry")
    cells = []
    for i, entry in enumerate(entries, start=1):
        where = f"spec {p} cell {i}" + (f" ({entry['planner']})" if isinstance(entry.get("planner"), str) else "")
        bad = set(entry) - _CELL_KEYS
        if bad:
            raise SpecError(f"{where}: unknown key(s) {', '.join(sorted(bad))}; choose from "
                            f"{', '.join(sorted(_CELL_KEYS))}")
        if "planner" not in entry:
            raise SpecError(f"{where}: needs planner = \"NAME\"")
        _check_type(where, "planner", entry["planner"], str, "a string")
        envs = _names(where, entry, "env", "envs", defaults["envs"])
        variants = _names(where, entry, "variant", "variants", ["default"])
        seeds = _names(where, entry, "seed", "seeds", defaults["seeds"])
        _str_list(where, "envs", envs)
        _str_list(where, "variants", variants)
        for s in seeds:
            _check_type(where, "seeds", s, int, "an integer >= 0")
            if s < 0:
                raise SpecError(f"{where}: seed {s} must be >= 0")
        for key in ("table", "out", "train_out", "profile", "note", "eval_label"):
            if key in entry:
                _check_type(where, key, entry[key], str, "a string")
        for key in ("out", "train_out", "profile"):
            _check_type(f"spec {p} [defaults]", key, defaults[key], str, "a string")
        episodes = entry.get("episodes", defaults["episodes"])
        _check_type(where, "episodes", episodes, int, "an integer >= 1")
        if episodes < 1:
            raise SpecError(f"{where}: episodes = {episodes} must be >= 1")
        eval_seed = entry.get("eval_seed")
        if eval_seed is not None:
            _check_type(where, "eval_seed", eval_seed, int, "an integer >= 0")
            if eval_seed < 0:
                raise SpecError(f"{where}: eval_seed = {eval_seed} must be >= 0")
        config = entry.get("config", {})
        _check_type(where, "config", config, dict, "a table, e.g. config = { n_headings = 8 }")
        env_set = {**defaults["env_set"], **entry.get("env_set", {})}
        _check_type(where, "env_set", entry.get("env_set", {}), dict,
                    "a table, e.g. env_set = { convergence_threshold = 1.0 }")
        try:
            env_items = tuple(f"{k}={toml_text(v)}" for k, v in env_set.items())
        except TypeError as err:
            raise SpecError(f"{where}: env_set: {err}") from None
        for env in envs:
            for variant in variants:
                cells.append(Cell(index=i, table=entry.get("table", ""), planner=entry["planner"], env=env,
                                  variant=variant, config=dict(config), env_set=env_items, episodes=episodes,
                                  out=entry.get("out", defaults["out"]),
                                  train_out=entry.get("train_out", defaults["train_out"]),
                                  profile=entry.get("profile", defaults["profile"]), seeds=tuple(seeds),
                                  eval_seed=eval_seed, eval_label=entry.get("eval_label", "")))
    return Spec(p, tuple(cells))
