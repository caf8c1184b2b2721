"""Results folders: one per (env, planner, variant), bound to its config, one writer at a time.

Layout::

    OUT/<env>/<planner>[__<variant>]/episodes.csv    one row per episode (schema: ``rows.py``)
    OUT/<env>/<planner>[__<variant>]/manifest.json   resolved config + one record per invocation
    OUT/<env>/<planner>[__<variant>]/.ste-bench.lock held while a run writes (``results_lock``)

Rules (docs/design.md, "Results on disk"): writers never silently overwrite; interrupted runs resume.

* ``manifest.json["config"]`` is the resolved config (env spec + fingerprint, planner class + config,
  variant, scenario source, schema).  A rerun with the same config skips the scenario ids already in
  ``episodes.csv``; a different config is refused before anything is touched.
* One writer per folder: a run holds an exclusive ``flock`` on the lock file for its whole life; a
  second run into the same folder is refused in one line.  The kernel drops the lock when the process
  ends, however it ends, so a killed run never leaves a stale lock.
* A run record left ``"running"`` by a killed process is stamped ``"interrupted"`` when the folder is
  next opened (the lock proves its writer is gone).
* A corrupt or foreign file is refused with a one-line ``ResultsError`` (a row whose env, planner or
  variant is not the manifest's is another folder's: ``row_identity``); a truncated final line is
  refused too, and ``repair=True`` backs the original up and keeps the complete rows (``rows.repair``).
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from pathlib import Path

from ..names import check_name
from ..provenance import (
    git_commit,
    jsonable,
    now_iso,
    read_json_file,
    release_space,
    reserve_space,
    versions,
    write_json_atomic,
)
from . import rows
from .rows import (  # noqa: F401  (re-exported: the results API in one place)
    CSV_NAME,
    HEADER_LINE,
    ResultsError,
    RowWriter,
    format_row,
    read_rows,
)

SCHEMA_VERSION = 1
MANIFEST_NAME = "manifest.json"
LOCK_NAME = ".ste-bench.lock"
#: Thread variables that the runner pins to 1 in every worker (parallelism is across episodes).
THREAD_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


# ----------------------------------------------------------------------------- paths and config

def run_dir(out_dir: str | Path, env_name: str, planner_name: str, variant: str = "default") -> Path:
    """``OUT/<env>/<planner>`` for the default variant, ``OUT/<env>/<planner>__<variant>`` otherwise.

    Each name must be one safe path component (``names.check_name``), so nothing lands outside OUT.
    """
    check_name("env name", env_name)
    check_name("planner name", planner_name)
    check_name("variant", variant)
    leaf = planner_name if variant == "default" else f"{planner_name}__{variant}"
    return Path(out_dir) / env_name / leaf


def resolved_config(env, planner, planner_config: dict, variant: str, scenario_source: dict) -> dict:
    """The config that a results folder is bound to (compared on resume).

    Args:
        env: the ``EnvSpec``.
        planner: the built planner (its class path and ``config()`` are recorded).
        planner_config: the keyword config the planner was built from (as given).
        variant: free-form variant label.
        scenario_source: ``{"kind": "frozen"}`` or ``{"kind": "seed", "seed": S}``; the scenario count
            is not part of it, so a longer run resumes a shorter one.
    """
    cls = type(planner)
    return jsonable({
        "schema": SCHEMA_VERSION,
        "env": {"spec": env.to_dict(), "fingerprint": env.fingerprint()},
        "planner": {
            "name": planner.name,
            "class": f"{cls.__module__}:{cls.__qualname__}",
            # The resolved hyperparameters; a planner without a config dataclass is bound to the
            # keyword config it was given instead.
            "config": planner.config() or planner_config,
        },
        "variant": variant,
        "scenarios": scenario_source,
    })


def first_difference(a, b, prefix: str = "") -> str | None:
    """Dotted path of the first field where two JSON-like values differ, or None when equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            where = f"{prefix}.{key}" if prefix else str(key)
            if key not in a or key not in b:
                return where
            d = first_difference(a[key], b[key], where)
            if d:
                return d
        return None
    if a != b:
        return prefix or "<root>"
    return None


def thread_settings(workers: int) -> dict:
    """Worker count and the thread environment variables the workers run with."""
    env = {k: "1" for k in THREAD_VARS} if workers > 1 else {k: os.environ.get(k) for k in THREAD_VARS}
    return {"workers": workers, "cpu_count": os.cpu_count(), **env}


def run_record(n_requested: int, workers: int, threads: dict | None = None) -> dict:
    """Metadata of one invocation (appended to the manifest's ``runs``)."""
    return {
        "started": now_iso(),
        "finished": None,
        "status": "running",
        "n_requested": n_requested,
        "n_new": 0,
        "git_commit": git_commit(),
        "versions": versions(),
        "threads": threads or thread_settings(workers),
        "command": sys.argv,
        "cwd": os.getcwd(),
    }


# ----------------------------------------------------------------------------- manifest

def read_manifest(directory: Path) -> dict | None:
    """The folder's manifest, None when it has none; ``ResultsError`` when it is not a ste-bench manifest
    (not JSON, not an object, no ``config`` table)."""
    data = read_json_file(Path(directory) / MANIFEST_NAME, ResultsError, "move it away or use --out NEW_DIR")
    if data is not None and not isinstance(data.get("config"), dict):
        raise ResultsError(f"{Path(directory) / MANIFEST_NAME} is not a ste-bench manifest; "
                           f"use --out NEW_DIR or delete {directory}")
    return data


def row_identity(config: dict) -> dict:
    """What every row of a folder bound to ``config`` holds: ``{"env", "planner", "variant"}`` (the
    ``expect`` of ``rows.read_rows``); a field the config lacks is left out."""
    spec = (config.get("env") or {}).get("spec") if isinstance(config.get("env"), dict) else None
    planner = config.get("planner")
    out = {"env": spec.get("name") if isinstance(spec, dict) else None,
           "planner": planner.get("name") if isinstance(planner, dict) else None,
           "variant": config.get("variant")}
    return {k: v for k, v in out.items() if isinstance(v, str)}


def write_manifest(directory: Path, manifest: dict) -> None:
    write_json_atomic(Path(directory) / MANIFEST_NAME, manifest)


# ----------------------------------------------------------------------------- one writer

@contextmanager
def results_lock(directory: Path):
    """Hold the folder's exclusive lock for the duration; a second holder is refused at once.

    filelock's Unix lock is an ``flock`` on ``.ste-bench.lock``: the kernel releases it when the
    holding process ends (also on kill -9), so there are no stale locks to clean up.

    Raises:
        ResultsError: another process holds the lock.
        OSError: the folder cannot hold a lock file (read-only, full).
    """
    from filelock import FileLock, Timeout

    lock = FileLock(Path(directory) / LOCK_NAME, timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise ResultsError(f"another ste-bench run is writing into {directory} (it holds {LOCK_NAME}); "
                           "wait for it to finish, or use --out NEW_DIR") from None
    try:
        yield
    finally:
        lock.release()


def _stamp_interrupted(manifest: dict) -> None:
    """Runs still marked "running" belong to a process that is gone (we hold the lock): say so."""
    for run in manifest.get("runs", []):
        if run.get("status") == "running":
            run["status"] = "interrupted"
            run["note"] = f"the process ended without finishing (killed?); detected {now_iso()}"


def check_compatible(directory: str | Path, config: dict) -> dict | None:
    """The folder's manifest (None for a new folder) after checking that it is bound to ``config``.

    Raises:
        ResultsError: a different config, or rows with no manifest.  Reads only.
    """
    d = Path(directory)
    manifest = read_manifest(d)
    if manifest is None and (d / CSV_NAME).exists():
        raise ResultsError(f"{d / CSV_NAME} has no {MANIFEST_NAME} beside it, so its config is unknown; "
                           f"use --out NEW_DIR or delete {d}")
    if manifest is not None:
        diff = first_difference(manifest["config"], config)
        if diff is not None:
            raise ResultsError(f"results in {d} were made with a different config (field {diff}); "
                               f"use --out NEW_DIR or delete {d}")
    return manifest


def done_ids(directory: str | Path, config: dict | None = None) -> tuple[set[int], bool]:
    """(scenario ids of the complete rows in the folder's episodes.csv, whether its last line is
    truncated); (empty, False) when there is no episodes.csv.  Raises ``ResultsError`` for a corrupt file,
    and with ``config`` (the folder's) for a row of another folder (``row_identity``)."""
    csv_path = Path(directory) / CSV_NAME
    if not csv_path.exists():
        return set(), False
    existing, truncated = read_rows(csv_path, row_identity(config) if config is not None else None)
    return set(existing["scenario_id"].tolist()), truncated is not None


def prepare_run_dir(directory: str | Path, config: dict, record: dict, repair: bool = False) -> set[int]:
    """Check (or create) a results folder for ``config`` and return the scenario ids already done.

    Call it while holding ``results_lock(directory)``.  Creates the folder, the manifest and the
    header line on first use; appends ``record`` to the manifest's ``runs`` once every check passed.

    Raises:
        ResultsError: different config, foreign or corrupt file, or a truncated final row (when not
            ``repair``).  Nothing is modified when it raises.
        OSError: the folder is not writable or the disk is full (no temporary file is left).
    """
    d = Path(directory)
    csv_path = d / CSV_NAME
    manifest = check_compatible(d, config)
    done, truncated = done_ids(d, config)
    if truncated:
        if not repair:
            raise ResultsError(f"{csv_path} ends in a truncated row (the run was killed mid-write); "
                               "rerun with --repair to keep the complete rows (the original is backed up)")
        rows.repair(csv_path)
    d.mkdir(parents=True, exist_ok=True)
    if manifest is None:
        manifest = {"config": config, "runs": []}
    _stamp_interrupted(manifest)
    manifest.setdefault("runs", []).append(record)
    # The space the run's last stamp needs, held until finish_run: a run that fills the disk still ends
    # "failed", never "running".
    reserve_space(d / MANIFEST_NAME, manifest)
    try:
        write_manifest(d, manifest)
    except OSError:
        release_space(d / MANIFEST_NAME)
        raise
    if not csv_path.exists():
        try:
            with open(csv_path, "x", encoding="utf-8", newline="") as f:
                f.write(HEADER_LINE)
        except OSError:
            csv_path.unlink(missing_ok=True)  # a half-written header would make the folder unusable
            finish_run(d, "failed", 0)  # never a record left "running"
            raise
    return done


def finish_run(directory: str | Path, status: str, n_new: int) -> None:
    """Stamp the last run record of the manifest with its end time, status and new-row count."""
    d = Path(directory)
    manifest = read_manifest(d)
    if manifest is None or not manifest.get("runs"):
        return
    manifest["runs"][-1].update(finished=now_iso(), status=status, n_new=n_new)
    write_manifest(d, manifest)  # on a full disk, with the space prepare_run_dir reserved
    release_space(d / MANIFEST_NAME)


# ----------------------------------------------------------------------------- loading

def find_results(path: str | Path) -> list[Path]:
    """Every episodes.csv at or below ``path`` (a results folder, an env folder or OUT), sorted."""
    p = Path(path)
    if p.is_file():
        return [p]
    if (p / CSV_NAME).is_file():
        return [p / CSV_NAME]
    return sorted(p.rglob(CSV_NAME))


def rows_written(manifest: dict) -> int:
    """The fewest rows a results folder must hold by its manifest: the rows its runs say they wrote
    (``n_new``; a run killed before its end under-counts, never over-counts) and, when its last run
    finished, every scenario that run asked for (``n_requested``)."""
    runs = [r for r in (manifest.get("runs") or []) if isinstance(r, dict)]
    wrote = sum(int(r.get("n_new") or 0) for r in runs if isinstance(r.get("n_new") or 0, int))
    last = runs[-1] if runs else {}
    asked = int(last.get("n_requested") or 0) if last.get("status") == "complete" else 0
    return max(wrote, asked)


def check_row_count(path: str | Path, manifest: dict | None, n_rows: int) -> None:
    """Refuse a folder whose episodes.csv holds fewer rows than its manifest says were written
    (``rows_written``): rows were lost, so its numbers would be wrong without a word.

    Raises:
        ResultsError: one line naming the folder, both counts and the fix.
    """
    if not manifest:
        return
    need = rows_written(manifest)
    if n_rows < need:
        raise ResultsError(f"{Path(path) / CSV_NAME} holds {n_rows} rows but its manifest records {need} written: "
                           "rows were lost; restore the file (e.g. `git checkout` it) or rerun the same `ste-bench "
                           "run` command, which refills the missing scenarios")


def load_results(path: str | Path, config: dict | None = None):
    """Load one results folder (or its episodes.csv) into a pandas DataFrame sorted by scenario_id.

    With ``config`` (the folder's manifest config) every row must be the folder's own (``row_identity``).

    Raises:
        ResultsError: missing, foreign, corrupt or truncated file (a truncated final row is reported,
            not silently dropped: run with ``--repair`` first), or a row of another folder.
    """
    p = Path(path)
    csv_path = p if p.suffix == ".csv" or p.is_file() else p / CSV_NAME
    if not csv_path.is_file():
        raise ResultsError(f"no {CSV_NAME} in {p}; give a results folder made by `ste-bench run`")
    df, truncated = read_rows(csv_path, row_identity(config) if config is not None else None)
    if truncated is not None:
        raise ResultsError(f"{csv_path} ends in a truncated row; rerun the same `ste-bench run` command "
                           "with --repair to fix it (the original is backed up)")
    return df.sort_values("scenario_id", kind="stable").reset_index(drop=True)
