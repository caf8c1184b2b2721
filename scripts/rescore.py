"""Re-score committed results folders under the current code: every row again, from the folder's manifest.

For each folder (``OUT/<env>/<planner>[__<variant>]``) this rebuilds the env, the scenario source, the
planner and its config exactly as ``scripts/check_reproduces.py`` does (from ``manifest.json`` alone;
the rebuilt config must equal the recorded one), runs every scenario id the folder holds with
``ste_bench.runner.evaluate.evaluate`` into a scratch folder, checks the new folder is bound to the same
config and holds the same ids, and only then puts it in place of the old one (the old one is moved to
``--backup``, and git keeps it).  A folder that cannot be rebuilt is left untouched and named.

Use it when a change alters rows (or rows were made on another kind of CPU: ``provenance.cpu_kind``),
so that every committed folder reproduces under the current code; commit the code first, so that the
manifests name it.

Usage::

    NUMBA_NUM_THREADS=1 .venv/bin/python scripts/rescore.py results/env1/infotaxis results/env2/entrotaxis
    .venv/bin/python scripts/rescore.py --from-file stale.txt --workers 2
    .venv/bin/python scripts/rescore.py --new-keys results/env1/head_to_estimate   # a field added since

Exit status: 0 when every folder was re-scored, 1 when one could not be, 2 on a usage error.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).resolve().parent))

from check_reproduces import (  # noqa: E402
    CannotRebuild,
    _local_path,
    env_from_manifest,
    planner_from_manifest,
    read_folder_manifest,
    scenarios_by_id,
)

from ste_bench.runner import records  # noqa: E402
from ste_bench.runner.evaluate import evaluate  # noqa: E402


def added_keys_only(old, new, where: str = "") -> str | None:
    """None when ``new`` holds every key of ``old`` with the same value (recursively in dicts) and
    perhaps more; else the first path where they differ otherwise."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key, value in old.items():
            path = f"{where}.{key}" if where else str(key)
            if key not in new:
                return path
            diff = added_keys_only(value, new[key], path)
            if diff is not None:
                return diff
        return None
    return records.first_difference(old, new, where)


def _check_bound(rebuilt: dict, config: dict, new_keys: bool) -> str | None:
    return added_keys_only(config, rebuilt) if new_keys else records.first_difference(rebuilt, config)


def rescore_folder(folder: Path, workers: int, backup: Path, new_keys: bool = False) -> str:
    """Re-run every row of ``folder`` and swap the new folder in; returns a one-line summary.  With
    ``new_keys`` the re-scored folder may record config keys the old one lacks (a planner field added
    since, at its new default), and nothing else may differ."""
    manifest = read_folder_manifest(folder)  # one line naming the file when it is not a results manifest
    config = manifest["config"]
    env = env_from_manifest(config)
    if not new_keys:
        planner_from_manifest(manifest, env)  # refuses a folder whose config cannot be rebuilt
    run = manifest["runs"][-1]
    spec = run.get("planner_spec") or config["planner"]["class"]
    given = dict(run.get("planner_config_given") or {})
    if isinstance(given.get("checkpoint"), str):
        given["checkpoint"] = _local_path(given["checkpoint"], run.get("cwd"))
    ids = sorted(int(i) for i in records.load_results(folder)["scenario_id"])
    by_id = scenarios_by_id(env, config["scenarios"], ids)
    scenarios = [by_id[i] for i in ids]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="rescore-", dir=folder.parent.parent) as tmp:
        result = evaluate(spec, given, env, scenarios, workers, tmp, variant=config["variant"], progress=False,
                          scenario_source=config["scenarios"])
        new = result.run_dir
        if new.name != folder.name:
            raise CannotRebuild(f"the re-scored folder is named {new.name}, not {folder.name}")
        where = _check_bound(records.read_manifest(new)["config"], config, new_keys)
        if where is not None:
            raise CannotRebuild(f"the re-scored folder is bound to a different config (field {where})")
        new_ids = sorted(int(i) for i in records.load_results(new)["scenario_id"])
        if new_ids != ids:
            raise CannotRebuild("the re-scored folder does not hold the same scenario ids")
        (new / records.LOCK_NAME).unlink(missing_ok=True)
        dest = backup / str(folder).lstrip("/")
        dest.parent.mkdir(parents=True, exist_ok=True)
        if dest.exists():
            shutil.rmtree(dest)
        shutil.move(str(folder), str(dest))
        shutil.move(str(new), str(folder))
    _carry_over(dest, folder)
    old = records.load_results(dest)
    now = records.load_results(folder)
    changed = int((old["success"].astype(bool) != now["success"].astype(bool)).sum())
    return (f"{folder}: {len(ids)} rows re-scored in {time.perf_counter() - t0:.0f} s; SR {old['success'].mean():.3f}"
            f" -> {now['success'].mean():.3f} ({changed} outcomes changed)")


def write_summary(folder: Path) -> None:
    """``summary.txt``: what ``ste-bench summary FOLDER`` prints (the scripts that evaluate write it)."""
    import contextlib
    import io

    from ste_bench.cli import main as cli_main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        cli_main(["summary", str(folder)])
    (folder / "summary.txt").write_text(buf.getvalue())


def _carry_over(old: Path, new: Path) -> None:
    """Files of the old folder besides its rows and manifest: ``summary.txt`` is written again from the
    new rows; anything else is copied unchanged (and named)."""
    own = {records.CSV_NAME, records.MANIFEST_NAME, records.LOCK_NAME}
    for path in sorted(old.iterdir()):
        if path.name in own:
            continue
        if path.name == "summary.txt":
            write_summary(new)
        else:
            shutil.copy2(path, new / path.name)
            print(f"  {path.name}: copied unchanged into {new}", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="*", help="results folders to re-score")
    ap.add_argument("--from-file", default=None, help="a file with one results folder per line (first word)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes per evaluation (default 2)")
    ap.add_argument("--backup", default="/tmp/ste-bench-rescore-backup", help="where the old folders go")
    ap.add_argument("--new-keys", action="store_true",
                    help="accept a planner config that only adds fields to the recorded one (a field added "
                         "since, e.g. head_to_estimate's stay_inside); everything else must match")
    args = ap.parse_args(argv)
    folders = [Path(f) for f in args.folders]
    if args.from_file:
        lines = Path(args.from_file).read_text().splitlines()
        folders += [Path(line.split()[0].rstrip(":")) for line in lines if line.strip()]
    if not folders:
        print("rescore: name at least one results folder (or --from-file)", file=sys.stderr)
        return 2
    missing = [str(f) for f in folders if not (f / records.MANIFEST_NAME).is_file()]
    if missing:
        print(f"rescore: no {records.MANIFEST_NAME} in {', '.join(missing)}", file=sys.stderr)
        return 2
    failed = []
    for folder in folders:
        try:
            print(rescore_folder(folder, args.workers, Path(args.backup), args.new_keys), flush=True)
        except (CannotRebuild, records.ResultsError, ValueError, OSError) as err:
            print(f"{folder}: NOT RE-SCORED: {err}", flush=True)
            failed.append(str(folder))
        except (KeyError, TypeError, AttributeError) as err:  # a manifest entry of the wrong shape
            print(f"{folder}: NOT RE-SCORED: {folder / records.MANIFEST_NAME} has a missing or mistyped entry "
                  f"({type(err).__name__}: {err})", flush=True)
            failed.append(str(folder))
    print(f"rescore: {len(folders) - len(failed)} of {len(folders)} folders re-scored"
          + (f"; not re-scored: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
