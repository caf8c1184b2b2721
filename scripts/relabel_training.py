"""Give a committed training folder, and every results folder scored with its checkpoint, another variant
label, without retraining or re-scoring anything.

Why: when an agent's default changes to a reading that was trained as a labelled variant (the chosen
reading becomes the default, the old default stays as a labelled variant), the
committed checkpoints trained under the old default are exactly what ``--variant <old reading>`` now
trains, and the variant's checkpoints are exactly what the default now trains.  Relabelling moves them
to the folders those commands write, so ``ste-bench train`` and the sweep find them bound, instead of
spending the compute to train the same configs again.

Only a relabel that changes nothing but the label is allowed: the new variant's config under today's
code must equal the agent config the checkpoint trained with (``configs.config_to_dict``), else the
script refuses.  What it rewrites:

* the training folder: moved to ``training_dir(..., NEW_VARIANT, ...)``; its manifest's ``variant``;
* every results folder whose planner config names this checkpoint (its model's sha256), under
  ``results/`` (``train/``, ``_scratch/`` and ``pre_protocol/`` left out): moved to the label
  ``checkpoint.results_label`` gives the relabelled manifest (an evaluation suffix such as
  ``-stoch-feasible`` kept); its manifest's ``config.variant`` and ``config.planner.config.variant``, the
  recorded checkpoint path of every run; the ``variant`` column of every row (each other column is
  checked to be unchanged, text for text);
* ``results/move_stats.csv``: a moved folder's line follows it (its csv sha256 recomputed: the moves
  replayed are the same).

Each rewritten manifest gets a ``relabelled`` note (from, to, why).  ``scripts/check_reproduces.py`` on
the moved folders checks the result.

All or nothing: every input is read and checked before anything moves (the training folder must be a
real folder under ``<results>/train/``, every results manifest and rows file readable, ``move_stats.csv``
parseable, no destination existing), the new files are written beside the old ones, and then every
change is a rename, undone in reverse order if one fails.  A corrupt input is one line naming the file
(exit status 1), a bad argument exit status 2.

Usage::

    .venv/bin/python scripts/relabel_training.py results/train/env1/gmm_ig_rl/short-seed0 ig_x1 \\
        --why "the information weight 10 became the default" [--dry-run]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import io
import os
import sys
from pathlib import Path

from ste_bench import provenance
from ste_bench.agents.common.binding import training_dir
from ste_bench.agents.common.checkpoint import MANIFEST_NAME, CheckpointError, read_manifest, results_label
from ste_bench.agents.common.configs import config_to_dict
from ste_bench.registry import planner_class
from ste_bench.report.move_stats import MOVE_STATS_NAME, move_stats_text, read_move_stats
from ste_bench.runner import records

REPO = Path(__file__).resolve().parent.parent
SKIPPED_TOP = ("train", "_scratch", "pre_protocol")


class RelabelError(Exception):
    """A relabel that would change more than the label, would overwrite something, or cannot be done
    whole (exit status 1; nothing moved)."""


class UsageError(RelabelError):
    """An argument that names no training folder of the results root (exit status 2)."""


def _relabel_rows(csv_path: Path, old: str, new: str) -> str:
    """The text of ``csv_path`` with every row's ``variant`` ``old`` -> ``new``; every other field is
    checked to come out as it went in."""
    with csv_path.open(newline="") as fh:  # byte for byte: no newline translation
        text = fh.read()
    rows = list(csv.reader(io.StringIO(text)))
    col = rows[0].index("variant")
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(rows[0])
    for row in rows[1:]:
        if row[col] != old:
            raise RelabelError(f"{csv_path}: a row has variant {row[col]!r}, not {old!r}")
        writer.writerow(row[:col] + [new] + row[col + 1:])
    new_text = out.getvalue()
    back = list(csv.reader(io.StringIO(new_text)))
    same = len(back) == len(rows) and all(a[:col] + a[col + 1:] == b[:col] + b[col + 1:]
                                          for a, b in zip(rows, back, strict=True))
    if not same:
        raise RelabelError(f"{csv_path}: rewriting the variant column changed another field")
    if new_text.replace(f",{new},", f",{old},") != text:
        raise RelabelError(f"{csv_path}: the csv module would write it differently; relabel it by hand")
    return new_text


def _results_manifest(path: Path) -> dict | None:
    """A results folder's manifest when it names a checkpoint (its ``config.planner.config.checkpoint`` a
    table), else None; ``RelabelError`` naming the file when it cannot be read."""
    try:
        m = records.read_manifest(path.parent)
    except records.ResultsError as err:
        raise RelabelError(f"{err}; a relabel reads every results manifest: repair or move it first") from None
    planner = (m or {}).get("config", {}).get("planner")
    cfg = planner.get("config") if isinstance(planner, dict) else None
    return m if isinstance(cfg, dict) and isinstance(cfg.get("checkpoint"), dict) else None


def _shape(m: dict, where: Path) -> tuple[str, str, str]:
    """(variant label, env name, planner name) of a results manifest; ``RelabelError`` naming the file."""
    try:
        config = m["config"]
        label, env, planner = config["variant"], config["env"]["spec"]["name"], config["planner"]["name"]
        runs = m["runs"]
    except (KeyError, TypeError):
        raise RelabelError(f"{where}: lacks config.variant, config.env.spec.name, config.planner.name or runs; "
                           "a relabel rewrites them: repair it first") from None
    if not (isinstance(label, str) and isinstance(env, str) and isinstance(planner, str) and isinstance(runs, list)):
        raise RelabelError(f"{where}: config.variant, env and planner names must be strings and runs a list")
    return label, env, planner


class _Journal:
    """The renames of one relabel, undone in reverse order when one fails: all or nothing.

    New contents are written beside the originals first (``stage``), where a full disk or a read-only
    folder can still refuse them with nothing changed; after that every change is a rename on one
    filesystem (``os.rename``: atomic, needs no space), and a replaced file's original is kept under a
    ``.relabel-orig`` name until every rename has succeeded."""

    NEW, ORIG = ".relabel-new", ".relabel-orig"

    def __init__(self):
        self.staged: list[Path] = []
        self.renames: list[tuple[Path, Path]] = []
        self.originals: list[Path] = []
        self.made: list[Path] = []

    def makedirs(self, folder: Path) -> None:
        """``folder`` and its missing parents, removed again by ``discard``."""
        missing = [p for p in (folder, *folder.parents) if not p.exists()]
        for p in reversed(missing):
            p.mkdir()
            self.made.append(p)

    def stage(self, path: Path, text: str) -> None:
        tmp = path.with_name(f".{path.name}{self.NEW}")
        self.staged.append(tmp)
        with tmp.open("w", newline="") as fh:  # byte for byte: no newline translation
            fh.write(text)

    def rename(self, src: Path, dst: Path) -> None:
        os.rename(src, dst)
        self.renames.append((src, dst))

    def replace_file(self, path: Path) -> None:
        """``path`` gets the contents staged for it (under its folder's current name)."""
        orig = path.with_name(f".{path.name}{self.ORIG}")
        self.rename(path, orig)
        self.originals.append(orig)
        self.rename(path.with_name(f".{path.name}{self.NEW}"), path)

    def rollback(self) -> None:
        for src, dst in reversed(self.renames):
            os.rename(dst, src)
        self.renames.clear()
        self.discard()

    def discard(self) -> None:
        for tmp in self.staged:
            tmp.unlink(missing_ok=True)
        for folder in reversed(self.made):
            folder.rmdir()
        self.made.clear()

    def finish(self) -> None:
        for orig in self.originals:
            orig.unlink()


def _check_places(train_dir: Path, results_root: Path) -> tuple[Path, Path]:
    """(train_dir, results_root) resolved; ``UsageError`` unless train_dir is a real folder (not a link)
    under results_root/train and results_root a folder."""
    if not results_root.is_dir():
        raise UsageError(f"--results {results_root} is not a folder; pass the results root the training lies in")
    if train_dir.is_symlink():
        raise UsageError(f"{train_dir} is a symbolic link; pass the training folder it points to")
    if not train_dir.is_dir():
        raise UsageError(f"{train_dir} is not a folder; pass "
                         "results/train/<env>/<agent>[__<variant>]/<profile>-seed<S>")
    root, folder = results_root.resolve(), train_dir.resolve()
    if not folder.is_relative_to(root / "train") or folder.parent.parent.parent != root / "train":
        raise UsageError(f"{train_dir} is not a training folder of --results {results_root} "
                         "(<results>/train/<env>/<agent>[__<variant>]/<profile>-seed<S>)")
    return folder, root


def _check_writable(folders: list[Path]) -> None:
    for folder in folders:
        if not os.access(folder, os.W_OK | os.X_OK):
            raise RelabelError(f"{folder} is not writable; a relabel renames in it: nothing was moved")


def relabel(train_dir: Path, new_variant: str, why: str, results_root: Path, dry_run: bool) -> list[str]:
    """Relabel one training folder and its results folders; returns what was (or would be) done.

    Everything is read and checked first (manifests, rows, move stats, destinations, permissions), the
    new files are written beside the old, then every change is a rename, undone if one fails."""
    train_dir, results_root = _check_places(train_dir, results_root)
    manifest = read_manifest(train_dir)
    if manifest is None:
        raise RelabelError(f"{train_dir} has no manifest.json; give a training folder made by `ste-bench train`")
    try:
        agent, env, seed = manifest["agent"], manifest["env"]["name"], manifest["seed"]
        profile, old_variant = manifest["profile"]["name"], manifest.get("variant", "default")
        sha, agent_config = manifest["model_sha256"], manifest["agent_config"]
    except (KeyError, TypeError):
        raise RelabelError(f"{train_dir / MANIFEST_NAME}: lacks agent, env.name, seed, profile.name, model_sha256 "
                           "or agent_config; restore it from git") from None
    cls = planner_class(agent)
    wanted = provenance.jsonable(config_to_dict(cls.variant_config(new_variant)))
    if wanted != agent_config:
        diff = records.first_difference(agent_config, wanted)
        raise RelabelError(f"{train_dir}: variant {new_variant!r} of {agent} is not the config this checkpoint "
                           f"trained with (first difference: agent_config.{diff}); relabelling would lie")
    new_train = training_dir(results_root, env, agent, new_variant, profile, seed)
    if new_train.exists():
        raise RelabelError(f"{new_train} exists; move it away first")
    new_manifest = {**manifest, "variant": new_variant}
    note = {"from": old_variant, "to": new_variant, "why": why}
    new_manifest["relabelled"] = note
    done = [f"train {train_dir} -> {new_train}"]
    moves = []
    old_label, new_label = results_label(manifest, env), results_label(new_manifest, env)
    for mf in sorted(results_root.glob(f"**/{records.MANIFEST_NAME}")):
        if mf.relative_to(results_root).parts[0] in SKIPPED_TOP:
            continue
        m = _results_manifest(mf)
        if m is None or m["config"]["planner"]["config"]["checkpoint"].get("model_sha256") != sha:
            continue
        label, env_name, planner_name = _shape(m, mf)
        if not label.startswith(old_label):
            raise RelabelError(f"{mf.parent}: label {label!r} does not start with {old_label!r}")
        label_new = new_label + label[len(old_label):]
        folder_new = records.run_dir(mf.parent.parent.parent, env_name, planner_name, label_new)
        if folder_new.exists():
            raise RelabelError(f"{folder_new} exists; move it away first")
        moves.append((mf.parent, folder_new, m, label, label_new))
        done.append(f"results {mf.parent} -> {folder_new}")
    stats = read_move_stats(results_root)  # a corrupt file: one line naming it, before anything moves
    csv_texts = [_relabel_rows(old / records.CSV_NAME, lab, lab_new) for old, _, _, lab, lab_new in moves]
    if dry_run:
        return done
    ckpt = str(new_train.relative_to(REPO)) if new_train.is_relative_to(REPO) else str(new_train)
    staged_manifests = []
    for (old, new, m, _, lab_new), csv_text in zip(moves, csv_texts, strict=True):
        m["config"]["variant"] = lab_new
        m["config"]["planner"]["config"]["variant"] = new_variant
        for run in m["runs"]:
            if isinstance(run, dict) and "checkpoint" in run.get("planner_config_given", {}):
                run["planner_config_given"]["checkpoint"] = ckpt
        m["relabelled"] = note
        line = stats.pop(str(old.relative_to(results_root)), None)
        if line is not None:  # the replayed moves are the same; only the rows' sha256 follows the label
            key = str(new.relative_to(results_root))
            stats[key] = dataclasses.replace(line, folder=key,
                                             csv_sha256=hashlib.sha256(csv_text.encode()).hexdigest())
        staged_manifests.append(m)
    _check_writable([train_dir, train_dir.parent, results_root,
                     *(f for old, new, *_ in moves for f in (old, old.parent, new.parent))])
    journal = _Journal()
    stats_path = results_root / MOVE_STATS_NAME
    try:
        journal.makedirs(new_train.parent)
        journal.stage(train_dir / MANIFEST_NAME, provenance.json_text(new_manifest))
        for (old, *_), m, csv_text in zip(moves, staged_manifests, csv_texts, strict=True):
            journal.stage(old / records.MANIFEST_NAME, provenance.json_text(m))
            journal.stage(old / records.CSV_NAME, csv_text)
        if moves and stats_path.exists():
            journal.stage(stats_path, move_stats_text(stats))
    except OSError as err:
        journal.discard()
        raise RelabelError(f"cannot write {err.filename} ({err.strerror}); nothing was moved") from None
    try:
        journal.rename(train_dir, new_train)
        journal.replace_file(new_train / MANIFEST_NAME)
        for old, new, *_ in moves:
            journal.rename(old, new)
            journal.replace_file(new / records.MANIFEST_NAME)
            journal.replace_file(new / records.CSV_NAME)
        if moves and stats_path.exists():
            journal.replace_file(stats_path)
    except OSError as err:
        journal.rollback()
        raise RelabelError(f"cannot rename {err.filename} ({err.strerror}); every change was undone") from None
    journal.finish()
    return done


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("train_dir", type=Path, help="results/train/<env>/<agent>[__<variant>]/<profile>-seed<S>")
    ap.add_argument("new_variant", help="the variant label it gets (`default` for the agent's default)")
    ap.add_argument("--why", required=True, help="the reason, kept in every rewritten manifest")
    ap.add_argument("--results", type=Path, default=REPO / "results", help="the results root (default: results/)")
    ap.add_argument("--dry-run", action="store_true", help="print what would move; change nothing")
    args = ap.parse_args(argv)
    try:
        for line in relabel(args.train_dir, args.new_variant, args.why, args.results, args.dry_run):
            print(("would move " if args.dry_run else "moved ") + line)
    except UsageError as exc:
        print(f"relabel_training: {exc}", file=sys.stderr)
        return 2
    except (RelabelError, CheckpointError, ValueError) as exc:
        print(f"relabel_training: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
