"""Check that the current code reproduces committed result rows bit for bit.

For each results folder (``OUT/<env>/<planner>[__<variant>]``, as written by ``ste-bench run``) this
rebuilds what the rows were made from, using only the folder's ``manifest.json``:

* the env: ``config.env.spec`` (its fingerprint must equal ``config.env.fingerprint``);
* the scenarios: ``config.scenarios`` (``{"kind": "frozen"}``: the env's frozen eval set;
  ``{"kind": "seed", "seed": S}``: the eval branch drawn with seed S);
* the planner: the last run's ``planner_spec`` and ``planner_config_given`` (a learned planner's
  ``checkpoint`` path is taken relative to the repository when the recorded absolute path does not
  exist here).  The rebuilt planner's resolved config must equal ``config.planner``, else the check
  stops for that folder: the rows were made by a differently configured planner.

It then re-runs a fixed, evenly spaced sample of the committed scenario ids in this process with
``ste_bench.runner.episode.run_episode`` (after the same JIT warm-up as ``evaluate``) and compares
every column except ``TIMING_COLUMNS`` with the committed row (read with
``ste_bench.runner.records.load_results``).  Floats are compared by their ``repr``, which is exact
(two floats have the same ``repr`` if and only if they are the same double, ``-0.0`` included).

Usage::

    NUMBA_NUM_THREADS=1 .venv/bin/python scripts/check_reproduces.py results/env1/infotaxis \\
        results/env2/entrotaxis --sample 20
    .venv/bin/python scripts/check_reproduces.py results --sample 5     # every folder under results/
    .venv/bin/python scripts/check_reproduces.py results/env1/infotaxis --ids 0,17,999

Rows are bit-identical on one kind of CPU, not across kinds (``provenance.cpu_kind``): a folder whose
last run recorded another kind is reported as not compared (a folder made before the kind was
recorded is compared).  CI runs this on every committed folder (``tests/test_committed_rows.py``).

Exit status: 0 when every compared row is identical, 1 when a row differs or a folder cannot be
rebuilt, 2 on a usage error.  Run it before and after a refactoring that must not change behaviour.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# The workers of `ste-bench run` are single-threaded; do the same before Numba is imported.
for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from ste_bench.envs import EnvSpec  # noqa: E402
from ste_bench.provenance import cpu_kind  # noqa: E402
from ste_bench.registry import make_planner  # noqa: E402
from ste_bench.runner import records  # noqa: E402
from ste_bench.runner.episode import ROW_COLUMNS, TIMING_COLUMNS, run_episode, warm_up  # noqa: E402
from ste_bench.sim.scenario import frozen_eval_scenarios, sample_scenarios  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
#: The columns compared: every column of a row except those that measure time.
COMPARED: tuple[str, ...] = tuple(c for c in ROW_COLUMNS if c not in TIMING_COLUMNS)


class CannotRebuild(Exception):
    """The folder's manifest does not let us rebuild its env, scenarios or planner."""


def sample_ids(ids: list[int], k: int) -> list[int]:
    """``k`` ids at evenly spaced positions of the sorted ``ids`` (first and last included); all when
    ``k >= len(ids)``.  The same folder and ``k`` always give the same ids."""
    ids = sorted(ids)
    if k >= len(ids):
        return ids
    if k <= 0:
        return []
    pos = np.unique(np.linspace(0, len(ids) - 1, k).round().astype(int))
    return [ids[i] for i in pos]


def env_from_manifest(config: dict) -> EnvSpec:
    spec = dict(config["env"]["spec"])
    for key, value in spec.items():
        if isinstance(value, list):
            spec[key] = tuple(value)
    try:
        env = EnvSpec(**spec)
    except (TypeError, ValueError) as err:
        raise CannotRebuild(f"the recorded env spec does not build: {err}") from None
    if env.fingerprint() != config["env"]["fingerprint"]:
        raise CannotRebuild(f"env fingerprint {env.fingerprint()} != recorded {config['env']['fingerprint']}")
    return env


def scenarios_by_id(env: EnvSpec, source: dict, ids: list[int]) -> dict:
    if source.get("kind") == "frozen":
        frozen = {s.scenario_id: s for s in frozen_eval_scenarios(env)}
        return {i: frozen[i] for i in ids}
    if source.get("kind") == "seed":
        return {i: sample_scenarios(env, 1, seed=int(source["seed"]), start=i)[0] for i in ids}
    raise CannotRebuild(f"unknown scenario source {source!r}")


def _local_path(recorded: str, cwd: str | None) -> str:
    """A recorded path as it lies in this checkout: unchanged when it exists, else re-rooted at REPO."""
    p = Path(recorded)
    if p.exists():
        return recorded
    if cwd and p.is_absolute():
        try:
            candidate = REPO / p.relative_to(cwd)
        except ValueError:
            candidate = None
        if candidate is not None and candidate.exists():
            return str(candidate)
    if not p.is_absolute() and (REPO / p).exists():
        return str(REPO / p)
    return recorded


def planner_from_manifest(manifest: dict, env: EnvSpec):
    config = manifest["config"]
    run = manifest["runs"][-1]
    spec = run.get("planner_spec") or config["planner"]["class"]
    given = dict(run.get("planner_config_given") or {})
    if isinstance(given.get("checkpoint"), str):
        given["checkpoint"] = _local_path(given["checkpoint"], run.get("cwd"))
    try:
        planner = make_planner(spec, **given)
    except Exception as err:  # noqa: BLE001 - any failure to build is reported the same way
        raise CannotRebuild(f"cannot build planner {spec!r} with {given}: {err}") from None
    rebuilt = records.resolved_config(env, planner, given, config["variant"], config["scenarios"])
    where = records.first_difference(rebuilt, config)
    if where is not None:
        raise CannotRebuild(f"the rebuilt planner's config differs from the manifest at {where!r}")
    return planner


def _same(a, b) -> bool:
    if isinstance(a, float | np.floating) or isinstance(b, float | np.floating):
        return repr(float(a)) == repr(float(b))
    if isinstance(a, bool | np.bool_) or isinstance(b, bool | np.bool_):
        return bool(a) == bool(b)
    if isinstance(a, int | np.integer) and isinstance(b, int | np.integer):
        return int(a) == int(b)
    return str(a) == str(b)


class OtherCPU(Exception):
    """The folder's rows were made on another kind of CPU (``provenance.cpu_kind``): bit-for-bit
    comparison is not meaningful here (the last digits of vectorised reductions differ by kind)."""


def read_folder_manifest(folder: Path) -> dict:
    """The folder's manifest with what a rebuild reads; ``CannotRebuild`` naming the file and what is wrong
    (missing, not JSON, not a ste-bench manifest, a missing or mistyped key)."""
    path = folder / records.MANIFEST_NAME
    manifest = records.read_manifest(folder)
    if manifest is None:
        raise CannotRebuild(f"{path} is missing: this folder was not written by ste-bench run")
    config = manifest["config"]
    runs = manifest.get("runs")
    if not isinstance(runs, list) or not runs or not isinstance(runs[-1], dict):
        raise CannotRebuild(f"{path}: 'runs' must be a non-empty list of run records")
    for key, kind in (("env", dict), ("scenarios", dict), ("planner", dict), ("variant", str)):
        if not isinstance(config.get(key), kind):
            raise CannotRebuild(f"{path}: config.{key} is missing or not a {kind.__name__}")
    for key in ("spec", "fingerprint"):
        if key not in config["env"]:
            raise CannotRebuild(f"{path}: config.env.{key} is missing")
    if not isinstance(config["env"]["spec"], dict):
        raise CannotRebuild(f"{path}: config.env.spec is not a table")
    return manifest


def check_folder(folder: Path, k: int, ids: list[int] | None, out=sys.stdout) -> tuple[int, int]:
    """Re-run ``k`` sampled rows (or ``ids``) of ``folder``; returns (rows compared, rows differing).

    Raises ``OtherCPU`` when the folder's last run recorded a CPU kind other than this machine's (a
    folder made before the kind was recorded is compared)."""
    manifest = read_folder_manifest(folder)
    made_on = manifest["runs"][-1].get("versions", {}).get("cpu")
    if made_on is not None and made_on != cpu_kind():
        raise OtherCPU(f"made on {made_on}, this machine is {cpu_kind()}; re-score it here with "
                       "scripts/rescore.py to compare")
    config = manifest["config"]
    env = env_from_manifest(config)
    planner = planner_from_manifest(manifest, env)
    df = records.load_results(folder)
    committed = {int(r["scenario_id"]): r for r in df.to_dict("records")}
    chosen = sample_ids(list(committed), k) if ids is None else ids
    missing = [i for i in chosen if i not in committed]
    if missing:
        raise CannotRebuild(f"scenario ids {missing} have no committed row")
    scenarios = scenarios_by_id(env, config["scenarios"], chosen)
    if chosen:
        warm_up(planner, env, scenarios[chosen[0]])
    n_bad = 0
    t0 = time.perf_counter()
    for sid in chosen:
        row = run_episode(planner, env, scenarios[sid], config["variant"])
        old = committed[sid]
        diff = [c for c in COMPARED if not _same(old[c], row[c])]
        if diff:
            n_bad += 1
            detail = ", ".join(f"{c}: committed {old[c]!r} now {row[c]!r}" for c in diff)
            print(f"  scenario {sid}: DIFFERS ({detail})", file=out)
    print(f"{folder}: {len(chosen) - n_bad}/{len(chosen)} rows identical in {len(COMPARED)} columns "
          f"({len(committed)} committed rows; {time.perf_counter() - t0:.1f} s)", file=out)
    return len(chosen), n_bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="+", help="results folders, or a root to search for episodes.csv")
    ap.add_argument("--sample", type=int, default=20, help="rows per folder, evenly spaced (default 20)")
    ap.add_argument("--ids", default=None, help="comma-separated scenario ids instead of --sample")
    args = ap.parse_args(argv)
    if args.sample < 1:
        print(f"check_reproduces: --sample {args.sample} must be >= 1 (rows per folder)", file=sys.stderr)
        return 2
    ids = None
    if args.ids:
        try:
            ids = [int(x) for x in args.ids.split(",") if x.strip()]
        except ValueError:
            print(f"check_reproduces: --ids {args.ids!r} must be comma-separated integers", file=sys.stderr)
            return 2
    folders: list[Path] = []
    for p in args.paths:
        found = [c.parent for c in records.find_results(p)]
        if not found:
            print(f"check_reproduces: no {records.CSV_NAME} at or below {p}", file=sys.stderr)
            return 2
        folders += found
    total = bad = 0
    failed: list[str] = []
    other_cpu: list[str] = []
    for folder in folders:
        try:
            n, b = check_folder(folder, args.sample, ids)
        except OtherCPU as err:
            print(f"{folder}: NOT COMPARED: {err}")
            other_cpu.append(str(folder))
            continue
        except (CannotRebuild, records.ResultsError, ValueError) as err:
            print(f"{folder}: CANNOT CHECK: {err}")
            failed.append(str(folder))
            continue
        except (KeyError, TypeError, AttributeError) as err:  # a manifest entry of the wrong shape
            print(f"{folder}: CANNOT CHECK: {folder / records.MANIFEST_NAME} has a missing or mistyped entry "
                  f"({type(err).__name__}: {err})")
            failed.append(str(folder))
            continue
        total += n
        bad += b
    print(f"total: {total - bad}/{total} rows identical over {len(folders) - len(failed) - len(other_cpu)} folders"
          + (f"; {len(failed)} folders not checked: {', '.join(failed)}" if failed else "")
          + (f"; {len(other_cpu)} folders made on another CPU kind, not compared" if other_cpu else ""))
    return 0 if bad == 0 and not failed else 1


if __name__ == "__main__":
    sys.exit(main())
