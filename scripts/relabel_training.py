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

Each rewritten manifest gets a ``relabelled`` note (from, to, why).  Nothing is moved when a
destination exists.  ``scripts/check_reproduces.py`` on the moved folders checks the result.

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
import json
import shutil
import sys
from pathlib import Path

from ste_bench import provenance
from ste_bench.agents.common.binding import training_dir
from ste_bench.agents.common.checkpoint import MANIFEST_NAME, CheckpointError, read_manifest, results_label
from ste_bench.agents.common.configs import config_to_dict
from ste_bench.registry import planner_class
from ste_bench.report.move_stats import read_move_stats, write_move_stats
from ste_bench.runner import records

REPO = Path(__file__).resolve().parent.parent
SKIPPED_TOP = ("train", "_scratch", "pre_protocol")


class RelabelError(Exception):
    """A relabel that would change more than the label, or would overwrite something."""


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


def relabel(train_dir: Path, new_variant: str, why: str, results_root: Path, dry_run: bool) -> list[str]:
    """Relabel one training folder and its results folders; returns what was (or would be) done."""
    manifest = read_manifest(train_dir)
    if manifest is None:
        raise RelabelError(f"{train_dir} has no manifest.json; give a training folder made by `ste-bench train`")
    agent, env, seed = manifest["agent"], manifest["env"]["name"], manifest["seed"]
    profile, old_variant = manifest["profile"]["name"], manifest.get("variant", "default")
    cls = planner_class(agent)
    wanted = provenance.jsonable(config_to_dict(cls.variant_config(new_variant)))
    if wanted != manifest["agent_config"]:
        diff = records.first_difference(manifest["agent_config"], wanted)
        raise RelabelError(f"{train_dir}: variant {new_variant!r} of {agent} is not the config this checkpoint "
                           f"trained with (first difference: agent_config.{diff}); relabelling would lie")
    new_train = training_dir(results_root, env, agent, new_variant, profile, seed)
    if new_train.exists():
        raise RelabelError(f"{new_train} exists; move it away first")
    new_manifest = {**manifest, "variant": new_variant}
    note = {"from": old_variant, "to": new_variant, "why": why}
    new_manifest["relabelled"] = note
    sha = manifest["model_sha256"]
    done = [f"train {train_dir} -> {new_train}"]
    moves = []
    old_label, new_label = results_label(manifest, env), results_label(new_manifest, env)
    for mf in sorted(results_root.glob(f"**/{records.MANIFEST_NAME}")):
        rel = mf.relative_to(results_root)
        if rel.parts[0] in SKIPPED_TOP:
            continue
        m = json.loads(mf.read_text())
        planner_cfg = m.get("config", {}).get("planner", {}).get("config", {})
        if not isinstance(planner_cfg.get("checkpoint"), dict) or planner_cfg["checkpoint"].get("model_sha256") != sha:
            continue
        label = m["config"]["variant"]
        if not label.startswith(old_label):
            raise RelabelError(f"{mf.parent}: label {label!r} does not start with {old_label!r}")
        label_new = new_label + label[len(old_label):]
        folder_new = records.run_dir(mf.parent.parent.parent, m["config"]["env"]["spec"]["name"],
                                     m["config"]["planner"]["name"], label_new)
        if folder_new.exists():
            raise RelabelError(f"{folder_new} exists; move it away first")
        moves.append((mf.parent, folder_new, m, label, label_new))
        done.append(f"results {mf.parent} -> {folder_new}")
    if dry_run:
        return done
    # rewrite everything first in memory, so a refusal leaves the files as they were
    rewritten = [(old, new, m, lab, lab_new, _relabel_rows(old / records.CSV_NAME, lab, lab_new))
                 for old, new, m, lab, lab_new in moves]
    new_train.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(train_dir), str(new_train))
    provenance.write_json_atomic(new_train / MANIFEST_NAME, new_manifest)
    ckpt = str(new_train.resolve().relative_to(REPO)) if new_train.resolve().is_relative_to(REPO) else str(new_train)
    stats = read_move_stats(results_root)
    for old, new, m, _, lab_new, csv_text in rewritten:
        m["config"]["variant"] = lab_new
        m["config"]["planner"]["config"]["variant"] = new_variant
        for run in m["runs"]:
            if "checkpoint" in run.get("planner_config_given", {}):
                run["planner_config_given"]["checkpoint"] = ckpt
        m["relabelled"] = note
        shutil.move(str(old), str(new))
        with (new / records.CSV_NAME).open("w", newline="") as fh:
            fh.write(csv_text)
        records.write_manifest(new, m)
        line = stats.pop(str(old.relative_to(results_root)), None)
        if line is not None:  # the replayed moves are the same; only the rows' sha256 follows the label
            key = str(new.relative_to(results_root))
            digest = hashlib.sha256((new / records.CSV_NAME).read_bytes()).hexdigest()
            stats[key] = dataclasses.replace(line, folder=key, csv_sha256=digest)
    if stats:
        write_move_stats(results_root, stats)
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
    except (RelabelError, CheckpointError, FileNotFoundError, KeyError, ValueError) as exc:
        print(f"relabel_training: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
