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
* A registered planner whose pip extra is not installed is listed in the plan as "not available here:
  needs ..." and skipped; the rest of the sweep runs.

Values are TOML values (``config = { reading_grid = "legacy" }``); relative paths are relative to the
current directory, like the CLI's ``--out``.  ``load_spec`` checks every field before anything runs and
refuses a malformed spec as a whole (``SpecError``: one line naming the file, the cell's index, planner
and table, and the field):

* every key known; strings where strings go (``table``, ``note``, ``out``, ``train_out``, ``profile``);
* ``planner`` a registered name (a misspelt one is refused with the known names) or a well-formed
  ``package.module:Class`` path (imported when the sweep plans it);
* ``env`` / ``envs`` (and ``[defaults] envs``) a string / a non-empty list of env names, each a preset or
  an existing ``.toml`` file; ``variant`` / ``variants`` likewise, each a safe path component
  (``names.check_name``) and, for a learned planner, one of its training variants;
* ``eval_label`` a safe path component; a learned cell's ``config`` needs one;
* ``out`` / ``train_out`` non-empty paths that are not files; ``profile`` a training profile;
* ``seeds`` a non-empty list of distinct integers >= 0 (``seed`` one of them), ``episodes`` an integer
  from 1 to 1,000,000 (``sim.scenario.MAX_EPISODES``), ``eval_seed`` an integer >= 0;
* ``config`` and ``env_set`` tables; every ``env_set`` field an editable env field with a value the env
  accepts (checked on each of the cell's envs, as ``--env-set`` would be).

What only the planner can tell (a config value it refuses) fails its cell when the sweep plans it, and
the others run.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..config_values import toml_kind as _kind
from ..names import check_name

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


def _fail(where: str, msg: str) -> SpecError:
    return SpecError(f"{where}: {' '.join(str(msg).split())}")


def _string(where: str, key: str, value) -> str:
    if not isinstance(value, str):
        raise _fail(where, f"{key} must be a string, got {_kind(value)} ({value!r})")
    return value


def _string_list(where: str, key: str, value, what: str) -> tuple[str, ...]:
    """A non-empty list of strings (``what``: "env names")."""
    if not isinstance(value, list):
        example = f"; write {key} = [{toml_text(value)}]" if isinstance(value, str) else ""
        raise _fail(where, f"{key} must be a list of {what}, got {_kind(value)} ({value!r}){example}")
    if not value:
        raise _fail(where, f"{key} must be a non-empty list of {what}")
    for v in value:
        if not isinstance(v, str):
            raise _fail(where, f"{key} must be a list of {what}, but it holds {_kind(v)} ({v!r})")
    return tuple(value)


def _one_or_many(where: str, entry: dict, one: str, many: str, default: tuple, what: str) -> tuple[str, ...]:
    if one in entry and many in entry:
        raise _fail(where, f"give {one} or {many}, not both")
    if one in entry:
        return (_string(where, one, entry[one]),)
    if many in entry:
        return _string_list(where, many, entry[many], what)
    return tuple(default)


def _integer(where: str, key: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(where, f"{key} must be an integer >= {minimum}, got {_kind(value)} ({value!r})")
    if value < minimum:
        raise _fail(where, f"{key} = {value} must be >= {minimum}")
    return value


def _episodes(where: str, value) -> int:
    from ..sim.scenario import MAX_EPISODES

    n = _integer(where, "episodes", value, 1)
    if n > MAX_EPISODES:
        raise _fail(where, f"episodes = {n} must be <= {MAX_EPISODES:,} (one draw)")
    return n


def _seeds(where: str, key: str, value) -> tuple[int, ...]:
    if not isinstance(value, list):
        raise _fail(where, f"{key} must be a list of training seeds (integers >= 0), got {_kind(value)} "
                           f"({value!r}); e.g. {key} = [0, 1], or seed = 0")
    if not value:
        raise _fail(where, f"{key} must be a non-empty list of training seeds (integers >= 0)")
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int):
            raise _fail(where, f"{key} must be a list of integers >= 0, but it holds {_kind(v)} ({v!r})")
        if v < 0:
            raise _fail(where, f"seed {v} must be >= 0")
    if len(set(value)) != len(value):
        raise _fail(where, f"{key} = {value} repeats a seed")
    return tuple(value)


def _path(where: str, key: str, value) -> str:
    _string(where, key, value)
    if not value.strip() or "\0" in value:
        raise _fail(where, f"{key} = {value!r} must be a folder path (not empty)")
    if Path(value).exists() and not Path(value).is_dir():
        raise _fail(where, f"{key} = {value!r} is a file, not a folder; give a results folder")
    return value


def _profile(where: str, key: str, value) -> str:
    from ..agents.common.profiles import get_profile

    _string(where, key, value)
    try:
        get_profile(value)
    except ValueError as err:
        raise _fail(where, f"{key}: {err}") from None
    return value


def _table(where: str, key: str, value, example: str) -> dict:
    if not isinstance(value, dict):
        raise _fail(where, f"{key} must be a table, e.g. {key} = {example}, got {_kind(value)} ({value!r})")
    return value


def _env_set_items(where: str, env_set: dict) -> tuple[str, ...]:
    try:
        return tuple(f"{k}={toml_text(v)}" for k, v in env_set.items())
    except TypeError as err:
        raise _fail(where, f"env_set: {err}") from None


def _planner(where: str, value):
    """The planner name checked against the registry (or a path's syntax); returns its class when it
    imports here (None for a path, or a planner whose extra or own code is missing: the plan says so)."""
    from ..registry import _split_target, planner_class, registered

    name = _string(where, "planner", value)
    if ":" in name:
        try:
            _split_target(name)
        except ValueError as err:
            raise _fail(where, str(err)) from None
        return None
    if name not in registered():
        raise _fail(where, f"planner {name!r} is not registered: choose one of {', '.join(registered())} (see "
                           "`ste-bench list`), or give a 'package.module:Class' path")
    try:
        return planner_class(name)
    except Exception:  # noqa: BLE001 - a missing extra or a module that fails: the plan reports it per cell
        return None


class _Envs:
    """Env names and ``env_set`` overrides, each loaded once per spec."""

    def __init__(self):
        self._envs: dict[str, object] = {}

    def check(self, where: str, name: str, items: tuple[str, ...], frozen: bool) -> None:
        from ..envs import load_env
        from ..envs.overrides import apply_env_overrides

        if name not in self._envs:
            try:
                self._envs[name] = load_env(name)
            except ValueError as err:
                raise _fail(where, f"env {name!r}: {err}") from None
        try:
            apply_env_overrides(self._envs[name], list(items), frozen=frozen)
        except ValueError as err:
            msg = str(err).replace("--env-set ", "env_set ").replace("add --seed S", "set eval_seed")
            raise _fail(where, f"{msg} (env {name})") from None


def _check_variant(where: str, cls, variant: str) -> None:
    try:
        check_name("variant", variant)
    except ValueError as err:
        raise _fail(where, str(err)) from None
    check = getattr(cls, "variant_config", None) if cls is not None and cls.needs_training else None
    if callable(check):
        try:
            check(variant)
        except ValueError as err:
            raise _fail(where, f"variant: {err}") from None


def _defaults(p: Path, given) -> dict:
    where = f"spec {p} [defaults]"
    if not isinstance(given, dict):
        raise SpecError(f"spec {p}: defaults must be a table ([defaults]), got {_kind(given)}")
    bad = set(given) - _DEFAULT_KEYS
    if bad:
        raise _fail(where, f"unknown key(s) {', '.join(sorted(bad))}; choose from {', '.join(sorted(_DEFAULT_KEYS))}")
    d = dict(DEFAULTS)
    if "envs" in given:
        d["envs"] = _string_list(where, "envs", given["envs"], "env names")
    if "episodes" in given:
        d["episodes"] = _episodes(where, given["episodes"])
    for key in ("out", "train_out"):
        if key in given:
            d[key] = _path(where, key, given[key])
    if "profile" in given:
        d["profile"] = _profile(where, "profile", given["profile"])
    if "seeds" in given:
        d["seeds"] = _seeds(where, "seeds", given["seeds"])
    if "env_set" in given:
        d["env_set"] = _table(where, "env_set", given["env_set"], "{ convergence_threshold = 1.0 }")
        _env_set_items(where, d["env_set"])
    return d


def _cells(p: Path, i: int, entry: dict, defaults: dict, envs_cache: _Envs) -> list[Cell]:
    """The cells of the ``i``-th ``[[cells]]`` entry, every field checked."""
    label = entry.get("planner") if isinstance(entry.get("planner"), str) else None
    table = entry.get("table") if isinstance(entry.get("table"), str) and entry.get("table") else None
    who = ", ".join(x for x in (label, f"table {table}" if table else None) if x)
    where = f"spec {p} cell {i}" + (f" ({who})" if who else "")
    bad = set(entry) - _CELL_KEYS
    if bad:
        raise _fail(where, f"unknown key(s) {', '.join(sorted(bad))}; choose from {', '.join(sorted(_CELL_KEYS))}")
    if "planner" not in entry:
        raise _fail(where, "needs planner = \"NAME\"")
    for key in ("table", "note"):
        if key in entry:
            _string(where, key, entry[key])
    cls = _planner(where, entry["planner"])
    learned = bool(cls is not None and cls.needs_training)
    envs = _one_or_many(where, entry, "env", "envs", defaults["envs"], "env names")
    variants = _one_or_many(where, entry, "variant", "variants", ("default",), "variant names")
    for variant in variants:
        _check_variant(where, cls, variant)
    if "seed" in entry and "seeds" in entry:
        raise _fail(where, "give seed or seeds, not both")
    if "seed" in entry:
        seeds = (_integer(where, "seed", entry["seed"], 0),)
    elif "seeds" in entry:
        seeds = _seeds(where, "seeds", entry["seeds"])
    else:
        seeds = tuple(defaults["seeds"])
    out = _path(where, "out", entry["out"]) if "out" in entry else defaults["out"]
    train_out = _path(where, "train_out", entry["train_out"]) if "train_out" in entry else defaults["train_out"]
    profile = _profile(where, "profile", entry["profile"]) if "profile" in entry else defaults["profile"]
    episodes = _episodes(where, entry["episodes"]) if "episodes" in entry else defaults["episodes"]
    eval_seed = _integer(where, "eval_seed", entry["eval_seed"], 0) if "eval_seed" in entry else None
    eval_label = _string(where, "eval_label", entry.get("eval_label", ""))
    if eval_label:
        try:
            check_name("eval_label", eval_label)
        except ValueError as err:
            raise _fail(where, str(err)) from None
    config = _table(where, "config", entry.get("config", {}), "{ n_headings = 8 }")
    if learned and config and not eval_label:
        raise _fail(where, f"config = {config} of a learned planner holds evaluation options (action, feasible) "
                           "and needs an eval_label (e.g. eval_label = \"stoch\"); its training config comes "
                           "from its variant (e.g. variant = \"eta_2.5\")")
    own_set = _table(where, "env_set", entry.get("env_set", {}), "{ convergence_threshold = 1.0 }")
    env_items = _env_set_items(where, {**defaults["env_set"], **own_set})
    for env in envs:
        envs_cache.check(where, env, env_items, frozen=eval_seed is None)
    return [Cell(index=i, table=entry.get("table", ""), planner=entry["planner"], env=env, variant=variant,
                 config=dict(config), env_set=env_items, episodes=episodes, out=out, train_out=train_out,
                 profile=profile, seeds=seeds, eval_seed=eval_seed, eval_label=eval_label)
            for env in envs for variant in variants]


def load_spec(path: str | Path) -> Spec:
    """Read and check a spec file; returns its cells in file order (envs, then variants, per entry).

    Raises:
        SpecError: unreadable file, TOML syntax, or any field that breaks the format (module docstring),
            in one line naming the file, the cell and the field; nothing has run.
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
    defaults = _defaults(p, data.get("defaults", {}))
    entries = data.get("cells", [])
    if not isinstance(entries, list) or not entries or not all(isinstance(e, dict) for e in entries):
        raise SpecError(f"spec {p}: needs at least one [[cells]] entry")
    envs_cache = _Envs()
    cells = []
    for i, entry in enumerate(entries, start=1):
        cells += _cells(p, i, entry, defaults, envs_cache)
    return Spec(p, tuple(cells))
