"""episodes.csv read through pandas gives, bit for bit, what a plain csv + int/float parse of the
committed results gives; the header, truncation and duplicate checks still refuse bad files."""

from __future__ import annotations

import csv
import io
import math
import struct
from pathlib import Path

import pytest

from ste_bench.runner import rows
from ste_bench.runner.episode import ROW_COLUMNS
from ste_bench.runner.records import find_results, load_results

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = find_results(ROOT / "results")


def _plain_parse(path: Path) -> list[dict]:
    """The reference: Python's csv module and the builtin int/float, column by column."""
    out = []
    with open(path, newline="") as f:
        reader = csv.reader(f)
        assert tuple(next(reader)) == ROW_COLUMNS
        for fields in reader:
            row = {}
            for c, v in zip(ROW_COLUMNS, fields, strict=True):
                if c in rows.INT_COLUMNS:
                    row[c] = int(v)
                elif c in rows.BOOL_COLUMNS:
                    row[c] = {"True": True, "False": False}[v]
                elif c in rows.FLOAT_COLUMNS:
                    row[c] = float(v)
                else:
                    row[c] = v
            out.append(row)
    return sorted(out, key=lambda r: r["scenario_id"])


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def test_pandas_reading_is_bit_identical_on_every_committed_results_file():
    assert COMMITTED, f"no committed results under {ROOT / 'results'}: they are part of the repository"
    n = 0
    for path in COMMITTED:
        df = load_results(path)
        ref = _plain_parse(path)
        assert len(df) == len(ref), path
        for c in ROW_COLUMNS:
            got = df[c].tolist()
            want = [r[c] for r in ref]
            if c in rows.FLOAT_COLUMNS:
                assert [_bits(v) for v in got] == [_bits(v) for v in want], (path, c)
            else:
                assert got == want, (path, c)
        assert str(df["scenario_id"].dtype) == "int64" and df["success"].dtype == bool
        n += len(df)
    assert n >= 1000


def _row(i: int, **over) -> dict:
    r = {c: 0 for c in ROW_COLUMNS}
    r.update(planner="p", env="env1", variant="default", reason="converged", scenario_id=i, success=True,
             converged=True, error_m=0.1 + i / 3, decision_time_mean_s=math.nan)
    r.update(over)
    return r


def test_round_trip_of_awkward_floats(tmp_path):
    values = [0.1 + 0.2, 1e-310, 5e-324, 1.7976931348623157e308, -0.0, math.inf, -math.inf, math.nan]
    text = rows.HEADER_LINE + "".join(rows.format_row(_row(i, error_m=v)) for i, v in enumerate(values))
    (tmp_path / rows.CSV_NAME).write_text(text)
    got = load_results(tmp_path)["error_m"].tolist()
    assert [_bits(v) for v in got[:-1]] == [_bits(v) for v in values[:-1]] and math.isnan(got[-1])


@pytest.mark.parametrize("body, match", [
    ("x,y\n", "header differs"),
    (rows.HEADER_LINE + rows.format_row(_row(0)) + rows.format_row(_row(0)), "duplicate scenario_id 0"),
    (rows.HEADER_LINE + rows.format_row(_row(0)).replace("True", "Maybe", 1), "does not parse"),
    (rows.HEADER_LINE + rows.format_row(_row(0)).rstrip("\n") + ",extra\n", "does not parse"),
    (rows.HEADER_LINE + rows.format_row(_row(0))[:-20], "truncated"),
])
def test_bad_files_are_refused_in_one_line(tmp_path, body, match):
    (tmp_path / rows.CSV_NAME).write_text(body)
    with pytest.raises(rows.ResultsError, match=match) as info:
        load_results(tmp_path)
    assert "\n" not in str(info.value)


def test_repair_backs_up_and_keeps_the_complete_rows(tmp_path):
    path = tmp_path / rows.CSV_NAME
    full = rows.HEADER_LINE + rows.format_row(_row(0)) + rows.format_row(_row(1))
    path.write_text(full + rows.format_row(_row(2))[:-9])
    backup = rows.repair(path)
    assert backup is not None and backup.read_text().startswith(full) and path.read_text() == full
    assert rows.repair(path) is None
    assert not list(tmp_path.glob("*.tmp"))
    assert io.StringIO(path.read_text()).read().count("\n") == 3
