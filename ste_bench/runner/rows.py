"""The episodes.csv file: its row schema, writing one row at a time, reading it back, repairing it.

* **Writing** is by hand, on purpose: ``RowWriter`` appends each row with ONE ``os.write`` of a whole
  line on an ``O_APPEND`` descriptor, so a kill loses at most the episode in flight and leaves at worst
  one truncated final line (no trailing newline).  Floats are written with ``repr`` so they read back
  bit for bit.
* **Reading** checks what pandas cannot know (the exact header, a truncated final line, duplicate
  scenario ids, a ``reason`` outside ``episode.REASONS``, and with ``expect`` a row of another folder:
  its ``env``, ``planner`` or ``variant`` not the folder's) and leaves the parsing and typing to
  ``pandas.read_csv`` with one dtype per column.
  The values are bit-identical to what was written (tested on every committed results file).
* **Repair** drops a truncated final line after moving the original to a timestamped backup.
"""

from __future__ import annotations

import csv
import io
import os
from datetime import datetime
from pathlib import Path

from .episode import REASONS, ROW_COLUMNS

CSV_NAME = "episodes.csv"
HEADER_LINE = ",".join(ROW_COLUMNS) + "\n"

INT_COLUMNS = frozenset({"env_version", "scenario_id", "episode_seed", "steps", "n_resamples", "n_decisions"})
BOOL_COLUMNS = frozenset({"success", "converged"})
STR_COLUMNS = frozenset({"planner", "env", "variant", "reason"})
FLOAT_COLUMNS = frozenset(ROW_COLUMNS) - INT_COLUMNS - BOOL_COLUMNS - STR_COLUMNS
#: The pandas dtype of every column.
DTYPES: dict[str, object] = {
    c: ("int64" if c in INT_COLUMNS else bool if c in BOOL_COLUMNS else str if c in STR_COLUMNS else "float64")
    for c in ROW_COLUMNS
}


class ResultsError(ValueError):
    """A results folder cannot be used as asked; the message is one line and names the fix."""


# ----------------------------------------------------------------------------- writing

def format_row(row: dict) -> str:
    """One CSV line (with newline) for a result row; floats in ``repr`` so they round-trip exactly."""
    missing = [c for c in ROW_COLUMNS if c not in row]
    if missing:
        raise ValueError(f"result row lacks columns {missing}")
    vals = []
    for c in ROW_COLUMNS:
        v = row[c]
        if c in FLOAT_COLUMNS:
            vals.append(repr(float(v)))
        elif c in BOOL_COLUMNS:
            vals.append("True" if v else "False")
        else:
            vals.append(str(v))
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(vals)
    return buf.getvalue()


class RowWriter:
    """Appends result rows to an episodes.csv: one unbuffered ``write`` per full line."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        self.n_written = 0

    def write(self, row: dict) -> None:
        data = format_row(row).encode("utf-8")
        # O_APPEND + one write(): the line lands whole or (on a kill mid-call) truncated at the end.
        try:
            start = os.fstat(self._fd).st_size
            n = os.write(self._fd, data)
        except OSError as err:
            raise OSError(err.errno, err.strerror or str(err), str(self.path)) from err
        if n != len(data):  # short writes on regular files mean a full disk (or a file size limit)
            try:  # the part-line goes again (truncating needs no space): the file keeps whole rows only
                os.ftruncate(self._fd, start)
            except OSError:
                pass
            raise OSError(28, f"short write ({n} of {len(data)} bytes): is the disk full?", str(self.path))
        self.n_written += 1

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RowWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ----------------------------------------------------------------------------- reading

def read_text(path: Path) -> str:
    """The file as text; a binary file is a ``ResultsError``."""
    try:
        return Path(path).read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise ResultsError(f"{path} is not a text file; use --out NEW_DIR or move it away") from None


def split_truncated(text: str, where: str) -> tuple[str, str | None]:
    """Check the header; return (complete body lines, the truncated final line or None)."""
    if not text.startswith(HEADER_LINE):
        raise ResultsError(f"{where} is not a ste-bench episodes file (its header differs); "
                           "use --out NEW_DIR or move the file away")
    body = text[len(HEADER_LINE):]
    if body and not body.endswith("\n"):
        cut = body.rfind("\n") + 1
        return body[:cut], body[cut:]
    return body, None


def _pandas_kwargs() -> dict:
    import pandas as pd

    # pandas >= 3 parses floats round-trip exactly by default (and deprecates the option); pandas 2's
    # default "high" precision can differ in the last bit, so ask it for Python's round-trip parser.
    return {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def parse_body(body: str, where: str, expect: dict | None = None):
    """The complete rows of an episodes.csv body as a DataFrame in file order, typed by ``DTYPES``.

    Args:
        expect: column -> the value every row must hold (``records.row_identity`` of the folder's
            manifest: its env, planner and variant), or None to check none.

    Raises:
        ResultsError: a row with the wrong number of fields or an unparsable value, a duplicate
            scenario id, a ``reason`` that is not one of ``REASONS``, or a row whose ``expect`` column
            differs (a row of another results folder); the message names the file and the line.
    """
    import pandas as pd

    try:
        df = pd.read_csv(io.StringIO(body), names=list(ROW_COLUMNS), header=None, dtype=DTYPES,
                         keep_default_na=False, na_values={c: ["nan"] for c in FLOAT_COLUMNS}, engine="c",
                         **_pandas_kwargs())
    except (ValueError, pd.errors.ParserError) as err:
        raise ResultsError(f"{where}: a row does not parse ({' '.join(str(err).split())}); the file is corrupt, "
                           "use --out NEW_DIR or move it away") from None
    dup = df["scenario_id"].duplicated()
    if dup.any():
        line = int(dup.to_numpy().argmax()) + 2
        raise ResultsError(f"{where} line {line}: duplicate scenario_id {int(df['scenario_id'][dup].iloc[0])}; "
                           "the file is corrupt, use --out NEW_DIR or delete it")
    bad = ~df["reason"].isin(REASONS)
    if bad.any():
        i = int(bad.to_numpy().argmax())
        raise ResultsError(f"{where} line {i + 2}: reason {df['reason'].iloc[i]!r} is not one of "
                           f"{', '.join(REASONS)}; the file is corrupt, use --out NEW_DIR or move it away")
    for column, value in (expect or {}).items():
        bad = df[column] != value
        if bad.any():
            i = int(bad.to_numpy().argmax())
            raise ResultsError(f"{where} line {i + 2}: {column} {df[column].iloc[i]!r} is not this folder's "
                               f"{value!r} (its manifest): the row belongs to another results folder; use "
                               "--out NEW_DIR or move the file away")
    return df


def read_rows(path: Path, expect: dict | None = None):
    """(rows DataFrame in file order, truncated final line or None) of an episodes.csv; ``expect`` as
    in ``parse_body``."""
    body, truncated = split_truncated(read_text(path), str(path))
    return parse_body(body, str(path), expect), truncated


def repair(path: Path) -> Path | None:
    """Drop a truncated final line: move ``path`` to ``<path>.bak-<timestamp>``, rewrite complete rows.

    Returns the backup path, or None when there was nothing to repair.  Never deletes data: the
    original stays in the backup.
    """
    text = read_text(path)
    body, truncated = split_truncated(text, str(path))
    parse_body(body, str(path))  # refuse to "repair" a file that is corrupt elsewhere
    if truncated is None:
        return None
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    backup = path.with_name(f"{path.name}.bak-{stamp}")
    i = 1
    while backup.exists():
        backup = path.with_name(f"{path.name}.bak-{stamp}-{i}")
        i += 1
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text[: len(text) - len(truncated)])
        os.replace(path, backup)
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise
    return backup
