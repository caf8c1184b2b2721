"""The results folders that `make tables` reads: found, checked against their manifests, described.

A results root (``results/``) holds ``<env>/<planner>[__<label>]/`` folders under the env's own stop
rule, ``stop_1m/<env>/...`` folders made with ``--env-set convergence_threshold=1.0`` and
``robustness/<level>/<env>/...`` folders made under a model-mismatch level (``sim.mismatch.LEVELS``).  ``scan``
reads every folder of the envs asked for under one rule and returns a ``Folder`` per usable folder
plus a ``Skip`` (with its one-line reason) per refused one.  A folder is used only when it reads and its
manifest agrees with where it lies:

* the manifest's env name is the env folder's name, and its planner name and variant label give the
  folder's name (``planner`` for the default variant, ``planner__label`` otherwise);
* the scenarios are the frozen evaluation set (so every planner is paired on the same scenario ids);
* the stop rule in ``manifest.json["config"]["env"]["spec"]`` is the one the root stands for (the
  env preset's rule under ``results/<env>/``, ``position_std_m < 1.0`` under ``results/stop_1m/``),
  read from the manifest rather than trusted from the folder name;
* so is the model mismatch (``sim.mismatch.model_fields``): the env preset's own outside
  ``robustness/`` (none for env1 and env2; the calibrated one of real_a and real_b), the level the
  folder lies under inside it;
* ``episodes.csv`` reads cleanly (no truncated final row, from a run still writing or killed: rerun
  the evaluation or ``--repair`` it; no binary or foreign file, no duplicate scenario id, no row of
  another folder) and holds at least one row.

A refused folder is either *bad* (``Skip.bad``: it cannot be read, or its files are not its own: a
missing, unreadable or foreign manifest, another folder's manifest or rows, a corrupt, truncated or
header-only episodes.csv, a dangling symlink), which `ste-bench tables` refuses unless ``--skip-bad``,
or merely *not for these tables* (other scenarios, another stop rule; a folder moved aside by
``sweep --rerun-stale``), which is left out and named.

Nothing here depends on the clock or the current checkout: a ``Folder`` is a pure function of the
folder's files, which is what lets CI check committed tables against committed results.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

from .. import protocol
from ..runner.records import CSV_NAME, MANIFEST_NAME, ResultsError, check_row_count, load_results, read_manifest
from ..sim.mismatch import LEVELS, level_of, model_fields

#: Where each stop rule's folders live under the results root, and the rule itself (None: the env
#: preset's own rule).
RULES = {
    "default": {"subdir": "", "metric": None, "threshold": None, "model": "none"},
    "stop_1m": {"subdir": "stop_1m", "metric": "position_std_m", "threshold": 1.0, "model": "none"},
}
#: The robustness table's model-mismatch levels (``sim.mismatch.LEVELS``): ``robustness/<level>/<env>/``,
#: under the env preset's stop rule, each folder's model read from its manifest.
RULES.update({f"robust_{level}": {"subdir": f"robustness/{level}", "metric": None, "threshold": None,
                                  "model": level} for level in LEVELS if level != "none"})


@dataclass(frozen=True)
class Folder:
    """One usable results folder, with what its manifest says about it."""

    rel: str                 # path under the results root, e.g. "env1/cig_rl__short" (POSIX separators)
    env: str
    leaf: str                # the folder's own name, e.g. "cig_rl__short"
    planner: str             # manifest config.planner.name
    label: str               # manifest config.variant ("default", "h8", "short-seed1", ...)
    learned: bool            # evaluated from a training checkpoint
    trained_variant: str | None   # learned only: the training variant ("default", "wo_curiosity", "eta_2.5")
    profile: str | None           # learned only: the training budget profile
    seed: int | None              # learned only: the training seed
    trained_env: str | None       # learned only: the env it was trained on
    metric: str
    threshold: float
    csv_sha256: str
    commits: tuple[str, ...]      # git commits of the manifest's runs, first appearance order
    complete: bool                # the last run record says "complete" (a later complete run finished
                                  # what an interrupted or failed one left)
    planner_config: dict = field(compare=False, repr=False)  # manifest config.planner.config
    df: object = field(compare=False, repr=False)  # the rows (pandas DataFrame, sorted by scenario_id)

    @property
    def n(self) -> int:
        return len(self.df)

    @property
    def pre_protocol(self) -> bool:
        """A learned folder whose checkpoint was trained before the training protocol (``protocol``:
        version 0, its agent config names no ``env_rules``; trained under the suite's refusal, scored
        under ``out_of_area``, exploration over 10 % of the run)."""
        return self.learned and protocol.version_of(agent_config=self.planner_config.get("agent_config") or {}) \
            == protocol.BEFORE


def _rule_of(spec: dict) -> tuple[str, float]:
    return str(spec.get("convergence_metric")), float(spec.get("convergence_threshold", "nan"))


def _preset_rule(env: str) -> tuple[str, float] | None:
    from ..envs import load_env

    try:
        spec = load_env(env)
    except (ValueError, OSError):
        return None
    return spec.convergence_metric, float(spec.convergence_threshold)


def _preset_model(env: str) -> dict:
    """The model-mismatch fields of the env preset (``sim.mismatch.model_fields``)."""
    from ..envs import load_env

    return model_fields(load_env(env).to_dict())


def _model_text(fields: dict) -> str:
    from ..envs import MODEL_FIELDS

    set_ = {k: v for k, v in fields.items() if MODEL_FIELDS[k] != v}
    return "none" if not set_ else ", ".join(f"{k} = {v}" for k, v in sorted(set_.items()))


@dataclass(frozen=True)
class Skip:
    """A results folder left out of the tables, and why (one line)."""

    rel: str                 # path under the results root
    reason: str
    bad: bool = False        # it cannot be read or is not its own: `tables` refuses it unless --skip-bad

    @property
    def note(self) -> str:
        return f"`{self.rel}`: skipped, {self.reason}"


#: The mark of a folder that ``sweep --rerun-stale`` moved aside (``<folder>.stale-<time>``).
STALE_MARK = ".stale-"


def describe(path: Path, rel: str, env: str, rule: str) -> tuple[Folder | None, Skip | None]:
    """(the Folder, None) when ``path`` is usable under ``rule``, else (None, why it is skipped)."""
    if STALE_MARK in path.name:
        return None, Skip(rel, "it was moved aside by `ste-bench sweep --rerun-stale` (a folder bound to an "
                               "older config)")
    try:
        manifest = read_manifest(path)
    except ResultsError as err:
        return None, Skip(rel, f"its manifest does not read ({err})", bad=True)
    if manifest is None:
        return None, Skip(rel, f"it has no {MANIFEST_NAME}, so its config is unknown", bad=True)
    config = manifest["config"]
    spec = config.get("env") if isinstance(config.get("env"), dict) else {}
    spec = spec.get("spec") if isinstance(spec.get("spec"), dict) else {}
    planner = config.get("planner") if isinstance(config.get("planner"), dict) else {}
    name, label = str(planner.get("name", "")), str(config.get("variant", "default"))
    expected_leaf = name if label == "default" else f"{name}__{label}"
    if spec.get("name") != env:
        return None, Skip(rel, f"its manifest says env {spec.get('name')!r}, not {env!r}", bad=True)
    if path.name != expected_leaf:
        return None, Skip(rel, f"its manifest says planner {name!r} with label {label!r} "
                               f"(folder {expected_leaf!r})", bad=True)
    scenarios = config.get("scenarios")
    if not isinstance(scenarios, dict) or scenarios.get("kind") != "frozen":
        return None, Skip(rel, f"made on scenarios {config.get('scenarios')}, not the frozen set")
    try:
        metric, threshold = _rule_of(spec)
    except (TypeError, ValueError):
        return None, Skip(rel, f"its manifest's stop rule {spec.get('convergence_threshold')!r} is not a number",
                          bad=True)
    want = RULES[rule]
    want_rule = (_preset_rule(env) if want["threshold"] is None else (want["metric"], float(want["threshold"])))
    if want_rule is None:
        return None, Skip(rel, f"{env!r} is not an env preset, so its default stop rule is unknown")
    if (metric, threshold) != want_rule:
        return None, Skip(rel, f"its manifest's stop rule is {metric} < {threshold:g}, but folders "
                               f"here must use {want_rule[0]} < {want_rule[1]:g}")
    if want["model"] == "none":  # the env preset's own model (the paper's: none, for env1 and env2)
        preset = _preset_model(env)
        if model_fields(spec) != preset:
            level = level_of(spec)
            have = "none" if level == "none" else (f"the level {level!r}" if level else "not the preset's")
            return None, Skip(rel, f"its manifest's model mismatch is {have}, but folders here must have the env "
                                   f"preset's own model ({_model_text(preset)}; `ste_bench/sim/mismatch.py`)")
    elif level_of(spec) != want["model"]:
        level = level_of(spec)
        return None, Skip(rel, f"its manifest's model mismatch is {level or 'not one of the levels'!s}, but "
                               f"folders here must have the mismatch level {want['model']!r} "
                               "(`ste_bench/sim/mismatch.py`)")
    try:
        df = load_results(path, config)
    except ResultsError as err:
        return None, Skip(rel, str(err), bad=True)
    if len(df) == 0:
        return None, Skip(rel, f"its {path / CSV_NAME} holds the header but no rows (a run that wrote nothing, "
                               "or an emptied file); rerun the evaluation or move the folder away", bad=True)
    try:
        check_row_count(path, manifest, len(df))
    except ResultsError as err:
        return None, Skip(rel, str(err), bad=True)
    pconf = planner.get("config") or {}
    ckpt = pconf.get("checkpoint") if isinstance(pconf, dict) else None
    learned = isinstance(ckpt, dict)
    runs = [r for r in manifest.get("runs") or [] if isinstance(r, dict)]
    commits: list[str] = []
    for run in runs:
        c = str(run.get("git_commit") or "unknown")
        if c not in commits:
            commits.append(c)
    return Folder(
        rel=rel, env=env, leaf=path.name, planner=name, label=label, learned=learned,
        trained_variant=str(pconf.get("variant", "default")) if learned else None,
        profile=str(ckpt.get("profile")) if learned else None,
        seed=int(ckpt.get("seed", 0)) if learned else None,
        trained_env=str(ckpt.get("env")) if learned else None,
        metric=metric, threshold=threshold,
        csv_sha256=hashlib.sha256((path / CSV_NAME).read_bytes()).hexdigest(),
        commits=tuple(commits),
        complete=bool(runs) and runs[-1].get("status") == "complete",
        planner_config=pconf if isinstance(pconf, dict) else {},
        df=df,
    ), None


@dataclass
class Catalog:
    """Every usable folder of a results root, by (rule, env), and the folders skipped (with why)."""

    root: Path
    folders: dict[tuple[str, str], dict[str, Folder]] = field(default_factory=dict)
    skipped: list[Skip] = field(default_factory=list)

    @property
    def notes(self) -> list[str]:
        """One line per skipped folder, as the tables' notes print it."""
        return [s.note for s in self.skipped]

    @property
    def bad(self) -> list[Skip]:
        """The skipped folders that cannot be read or are not their own (``Skip.bad``)."""
        return [s for s in self.skipped if s.bad]

    @property
    def n_folders(self) -> int:
        return sum(len(d) for d in self.folders.values())

    def skip(self, rel: str, reason: str, bad: bool = False) -> None:
        """Leave ``rel`` out (once) for ``reason``."""
        entry = Skip(rel, reason, bad)
        if entry not in self.skipped:
            self.skipped.append(entry)

    def get(self, rule: str, env: str, leaf: str) -> Folder | None:
        return self.folders.get((rule, env), {}).get(leaf)

    def in_env(self, rule: str, env: str) -> list[Folder]:
        """The folders of one env under one rule, sorted by folder name."""
        d = self.folders.get((rule, env), {})
        return [d[k] for k in sorted(d)]


def _entry_problem(path: Path) -> str | None:
    """Why the entry ``path`` of an env folder is a bad results folder before its files are read (a
    dangling symlink, an episodes.csv that is not a file, a manifest without rows), else None."""
    csv = path / CSV_NAME
    if path.is_symlink() and not path.exists():
        return f"it is a dangling symlink (to {path.readlink()}); remove it or restore its target"
    if csv.is_symlink() and not csv.exists():
        return f"its {CSV_NAME} is a dangling symlink (to {csv.readlink()}); remove it or restore its target"
    if csv.exists() and not csv.is_file():
        return f"its {CSV_NAME} is not a file"
    if not csv.exists() and (path / MANIFEST_NAME).exists():
        return f"it has a {MANIFEST_NAME} but no {CSV_NAME}; rerun the evaluation or move the folder away"
    return None


def scan(root: str | Path, envs: tuple[str, ...], rules: tuple[str, ...] = tuple(RULES)) -> Catalog:
    """Read every results folder ``root/[<rule subdir>/]<env>/<leaf>/`` of ``envs`` (a missing root or
    env folder is simply empty; plain files and folders holding neither an episodes.csv nor a manifest
    are ignored; a dangling symlink is a bad folder)."""
    root = Path(root)
    cat = Catalog(root)
    for rule in rules:
        sub = RULES[rule]["subdir"]
        for env in envs:
            env_dir = root / sub / env if sub else root / env
            found: dict[str, Folder] = {}
            if env_dir.is_dir():
                for path in sorted(env_dir.iterdir()):
                    rel = "/".join(x for x in (sub, env, path.name) if x)
                    problem = _entry_problem(path)
                    if problem is not None:
                        cat.skip(rel, problem, bad=True)
                        continue
                    if not (path / CSV_NAME).is_file():
                        continue
                    folder, skipped = describe(path, rel, env, rule)
                    if folder is not None:
                        found[folder.leaf] = folder
                    else:
                        cat.skipped.append(skipped)
            cat.folders[(rule, env)] = found
    if set(rules) == set(RULES):
        _name_misplaced(cat, root, envs)
    return cat


def _name_misplaced(cat: Catalog, root: Path, envs: tuple[str, ...]) -> None:
    """Name (as skipped, not bad) every results folder under the rule subfolders (``stop_1m/``,
    ``robustness/``) that is not at a place the tables read: an unknown level, an env not read, a
    folder one level too high or too deep."""
    from ..runner.records import find_results

    read = {root / (RULES[r]["subdir"] or ".") / env for r in RULES for env in envs}
    for top in sorted({RULES[r]["subdir"].split("/")[0] for r in RULES if RULES[r]["subdir"]}):
        base = root / top
        if base.is_symlink() or not base.exists():
            continue
        if not base.is_dir():
            cat.skip(top, "it is a file where the tables expect a folder of results; move it away")
            continue
        for csv_path in find_results(base):
            folder = csv_path.parent
            if folder.parent in read:
                continue
            levels = ", ".join(lv for lv in LEVELS if lv != "none")
            cat.skip(folder.relative_to(root).as_posix(),
                     "it is not where the tables read results (`<env>/<folder>`, `stop_1m/<env>/<folder>`, "
                     f"`robustness/<level>/<env>/<folder>`; levels {levels}; envs {', '.join(envs)}): move it "
                     "there or out of the results root")
