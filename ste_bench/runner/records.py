"""Results on disk: one folder per (env, planner, variant), append-only rows, resumable runs.

Layout::

    OUT/<env>/<planner>[__<variant>]/episodes.csv    one row per episode (``ROW_COLUMNS``)
    OUT/<env>/<planner>[__<variant>]/manifest.json   resolved config + one record per invocation

Rules (DESIGN.md section 5: writers never silently overwrite; interrupted runs resume):

* Rows are appended with one ``write()`` of a whole line on an unbuffered file, so a kill loses at most
  the episode in flight and leaves at worst one truncated final line (no trailing newline).
* ``manifest.json["config"]`` is the resolved config (env spec + fingerprint, planner class + config,
  variant, scenario source, schema).  A rerun with the same config skips the scenario ids already in
  ``episodes.csv``; a different config is refused before anything is touched.
* A corrupt or foreign file is refused with a one-line ``ResultsError``; a truncated final line is
  refused too, and ``repair=True`` moves the original to ``episodes.csv.bak-<timestamp>`` and rewrites
  only the complete rows.
* Floats are written with ``repr`` so they read back bit for bit.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

from .episode import ROW_COLUMNS

SCHEMA_VERSION = 1
CSV_NAME = "episodes.csv"
MANIFEST_NAME = "manifest.json"
HEADER_LINE = ",".join(ROW_COLUMNS) + "\n"

_INT_COLUMNS = {"env_version", "scenario_id", "episode_seed", "steps", "n_resamples", "n_decisions"}
_BOOL_COLUMNS = {"success", "converged"}
_STR_COLUMNS = {"planner", "env", "variant", "reason"}
_FLOAT_COLUMNS = set(ROW_COLUMNS) - _INT_COLUMNS - _BOOL_COLUMNS - _STR_COLUMNS


class ResultsError(ValueError):
    """A results folder cannot be used as asked; the message is one line and names the fix."""


# ----------------------------------------------------------------------------- paths and config

def run_dir(out_dir: str | Path, env_name: str, planner_name: str, variant: str = "default") -> Path:
    """``OUT/<env>/<planner>`` for the default variant, ``OUT/<env>/<planner>__<variant>`` otherwise."""
    leaf = planner_name if variant == "default" else f"{planner_name}__{variant}"
    return Path(out_dir) / env_name / leaf


def _jsonable(obj):
    """A JSON round trip, so tuples/lists and other spellings of the same config compare equal."""
    return json.loads(json.dumps(obj, sort_keys=True, default=str))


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
    return _jsonable({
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


def _git_commit() -> str:
    try:
        here = Path(__file__).resolve().parent
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=5, check=False)
        commit = out.stdout.strip()
        if out.returncode != 0 or not commit:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5, check=False)
        return commit + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _versions() -> dict:
    import numba
    import numpy

    from .. import __version__

    return {"python": platform.python_version(), "numpy": numpy.__version__, "numba": numba.__version__,
            "ste_bench": __version__, "platform": platform.platform()}


def thread_settings(workers: int) -> dict:
    """Worker count and the thread environment variables the workers inherit."""
    keys = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
    return {"workers": workers, "cpu_count": os.cpu_count(), **{k: os.environ.get(k) for k in keys}}


def now_iso() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def run_record(n_requested: int, workers: int, threads: dict | None = None) -> dict:
    """Metadata of one invocation (appended to the manifest's ``runs``)."""
    return {
        "started": now_iso(),
        "finished": None,
        "status": "running",
        "n_requested": n_requested,
        "n_new": 0,
        "git_commit": _git_commit(),
        "versions": _versions(),
        "threads": threads or thread_settings(workers),
        "command": sys.argv,
        "cwd": os.getcwd(),
    }


# ----------------------------------------------------------------------------- manifest

def read_json_file(path: Path, error: type[Exception], fix: str) -> dict | None:
    """A JSON object from ``path``; None when the file does not exist; ``error(message)`` naming
    ``fix`` when it is unreadable or not an object.  Shared by results and training manifests."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise error(f"{path} is not valid JSON ({err}); {fix}") from None
    if not isinstance(data, dict):
        raise error(f"{path} is not a JSON object; {fix}")
    return data


def write_json_atomic(path: Path, data: dict) -> None:
    """Write atomically (temp file + rename) so a kill never leaves half a file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False, default=str) + "\n")
    os.replace(tmp, path)


def read_manifest(directory: Path) -> dict | None:
    data = read_json_file(Path(directory) / MANIFEST_NAME, ResultsError, "move it away or use --out NEW_DIR")
    if data is not None and "config" not in data:
        raise ResultsError(f"{Path(directory) / MANIFEST_NAME} is not a ste-bench manifest; "
                           f"use --out NEW_DIR or delete {directory}")
    return data


def write_manifest(directory: Path, manifest: dict) -> None:
    write_json_atomic(Path(directory) / MANIFEST_NAME, manifest)


# ----------------------------------------------------------------------------- rows

def format_row(row: dict) -> str:
    """One CSV line (with newline) for a result row; floats in ``repr`` so they round-trip exactly."""
    missing = [c for c in ROW_COLUMNS if c not in row]
    if missing:
        raise ValueError(f"result row lacks columns {missing}")
    vals = []
    for c in ROW_COLUMNS:
        v = row[c]
        if c in _FLOAT_COLUMNS:
            vals.append(repr(float(v)))
        elif c in _BOOL_COLUMNS:
            vals.append("True" if v else "False")
        else:
            vals.append(str(v))
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(vals)
    return buf.getvalue()


def _parse_row(fields: list[str], where: str) -> dict:
    if len(fields) != len(ROW_COLUMNS):
        raise ResultsError(f"{where}: {len(fields)} fields, expected {len(ROW_COLUMNS)}")
    row = {}
    for c, v in zip(ROW_COLUMNS, fields, strict=True):
        try:
            if c in _INT_COLUMNS:
                row[c] = int(v)
            elif c in _BOOL_COLUMNS:
                if v not in ("True", "False"):
                    raise ValueError(v)
                row[c] = v == "True"
            elif c in _FLOAT_COLUMNS:
                row[c] = float(v)
            else:
                row[c] = v
        except ValueError:
            raise ResultsError(f"{where}: column {c} has unparsable value {v!r}") from None
    return row


def parse_results(text: str, where: str) -> tuple[list[dict], str | None]:
    """Parse an episodes.csv text into rows.

    Returns:
        (rows, truncated): ``truncated`` is the incomplete final line (no trailing newline), or None.

    Raises:
        ResultsError: wrong header, an unparsable complete row, or duplicate scenario ids.
    """
    if not text.startswith(HEADER_LINE):
        raise ResultsError(f"{where} is not a ste-bench episodes file (its header differs); "
                           "use --out NEW_DIR or move the file away")
    body = text[len(HEADER_LINE):]
    truncated = None
    if body and not body.endswith("\n"):
        cut = body.rfind("\n") + 1
        body, truncated = body[:cut], body[cut:]
    rows, seen = [], set()
    for n, fields in enumerate(csv.reader(io.StringIO(body)), start=2):
        row = _parse_row(fields, f"{where} line {n}")
        sid = row["scenario_id"]
        if sid in seen:
            raise ResultsError(f"{where} line {n}: duplicate scenario_id {sid}; the file is corrupt, "
                               "use --out NEW_DIR or delete it")
        seen.add(sid)
        rows.append(row)
    return rows, truncated


def _read_csv_text(path: Path) -> str:
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise ResultsError(f"{path} is not a text file; use --out NEW_DIR or move it away") from None


def repair_results(path: Path) -> Path | None:
    """Drop a truncated final line: move ``path`` to ``<path>.bak-<timestamp>``, rewrite complete rows.

    Returns the backup path, or None when there was nothing to repair.  Never deletes data: the
    original stays in the backup.
    """
    text = _read_csv_text(path)
    rows, truncated = parse_results(text, str(path))
    if truncated is None:
        return None
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    backup = path.with_name(f"{path.name}.bak-{stamp}")
    i = 1
    while backup.exists():
        backup = path.with_name(f"{path.name}.bak-{stamp}-{i}")
        i += 1
    os.replace(path, backup)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text[: len(text) - len(truncated)])
    os.replace(tmp, path)
    return backup


def prepare_run_dir(directory: str | Path, config: dict, record: dict, repair: bool = False) -> set[int]:
    """Check (or create) a results folder for ``config`` and return the scenario ids already done.

    Creates the folder, the manifest and the header line on first use.  Appends ``record`` to the
    manifest's ``runs`` once every check has passed.

    Raises:
        ResultsError: different config, foreign or corrupt file, or a truncated final row (when not
            ``repair``).  Nothing is modified when it raises.
    """
    d = Path(directory)
    csv_path = d / CSV_NAME
    manifest = read_manifest(d)
    if manifest is None and csv_path.exists():
        raise ResultsError(f"{csv_path} has no {MANIFEST_NAME} beside it, so its config is unknown; "
                           f"use --out NEW_DIR or delete {d}")
    if manifest is not None:
        diff = first_difference(manifest["config"], config)
        if diff is not None:
            raise ResultsError(f"results in {d} were made with a different config (field {diff}); "
                               f"use --out NEW_DIR or delete {d}")
    done: set[int] = set()
    if csv_path.exists():
        rows, truncated = parse_results(_read_csv_text(csv_path), str(csv_path))
        if truncated is not None:
            if not repair:
                raise ResultsError(f"{csv_path} ends in a truncated row (the run was killed mid-write); "
                                   "rerun with --repair to keep the complete rows (the original is backed up)"
                                   )
            repair_results(csv_path)
        done = {r["scenario_id"] for r in rows}
    d.mkdir(parents=True, exist_ok=True)
    if manifest is None:
        manifest = {"config": config, "runs": []}
    manifest.setdefault("runs", []).append(record)
    write_manifest(d, manifest)
    if not csv_path.exists():
        with open(csv_path, "x", encoding="utf-8", newline="") as f:
            f.write(HEADER_LINE)
    return done


def finish_run(directory: str | Path, status: str, n_new: int) -> None:
    """Stamp the last run record of the manifest with its end time, status and new-row count."""
    d = Path(directory)
    manifest = read_manifest(d)
    if manifest is None or not manifest.get("runs"):
        return
    manifest["runs"][-1].update(finished=now_iso(), status=status, n_new=n_new)
    write_manifest(d, manifest)


class RowWriter:
    """Appends result rows to an episodes.csv: one unbuffered ``write`` per full line."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        self.n_written = 0

    def write(self, row: dict) -> None:
        data = format_row(row).encode("utf-8")
        # O_APPEND + one write(): the line lands whole or (on a kill mid-call) truncated at the end.
        n = os.write(self._fd, data)
        if n != len(data):  # pragma: no cover - short writes on regular files mean a full disk
            raise OSError(f"short write to {self.path} ({n} of {len(data)} bytes): is the disk full?")
        self.n_written += 1

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RowWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ----------------------------------------------------------------------------- loading

def find_results(path: str | Path) -> list[Path]:
    """Every episodes.csv at or below ``path`` (a results folder, an env folder or OUT), sorted."""
    p = Path(path)
    if p.is_file():
        return [p]
    if (p / CSV_NAME).is_file():
        return [p / CSV_NAME]
    return sorted(p.rglob(CSV_NAME))


def load_results(path: str | Path):
    """Load one results folder (or its episodes.csv) into a pandas DataFrame sorted by scenario_id.

    Raises:
        ResultsError: missing, foreign, corrupt or truncated file (a truncated final row is reported,
            not silently dropped: run with ``--repair`` first).
    """
    import pandas as pd

    p = Path(path)
    csv_path = p if p.suffix == ".csv" or p.is_file() else p / CSV_NAME
    if not csv_path.is_file():
        raise ResultsError(f"no {CSV_NAME} in {p}; give a results folder made by `ste-bench run`")
    rows, truncated = parse_results(_read_csv_text(csv_path), str(csv_path))
    if truncated is not None:
        raise ResultsError(f"{csv_path} ends in a truncated row; rerun the same `ste-bench run` command "
                           "with --repair to fix it (the original is backed up)")
    df = pd.DataFrame(rows, columns=list(ROW_COLUMNS))
    for c in _INT_COLUMNS:
        df[c] = df[c].astype("int64")
    for c in _BOOL_COLUMNS:
        df[c] = df[c].astype(bool)
    for c in _FLOAT_COLUMNS:
        df[c] = df[c].astype("float64")
    return df.sort_values("scenario_id", kind="stable").reset_index(drop=True)
