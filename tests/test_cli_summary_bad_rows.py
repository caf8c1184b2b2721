"""`summary` and a rerun into a folder on bad input: no manifest, a row of another env, planner or
variant, an unknown reason, each one line; a good folder still prints.

Every case runs the CLI in-process on a small real run in ``tmp_path``.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from ste_bench.cli import main
from ste_bench.runner import records
from ste_bench.runner.episode import ROW_COLUMNS

from .cli_harness import TINY_TOML, snapshot

GO_WEST = "tests.planners_for_tests:GoWest"


def _error(capsys) -> str:
    """The one stderr line of a failed command (asserted: exactly one, the error prefix, no traceback)."""
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: ") and "Traceback" not in err, err
    return lines[0]


RUN = ["run", "--agent", GO_WEST, "--env", "tiny.toml", "--seed", "0", "--no-progress", "--out", "R"]


@pytest.fixture(scope="module")
def made_run(tmp_path_factory) -> Path:
    """A folder holding a real 3-episode run (R/tiny/go_west, made once)."""
    base = tmp_path_factory.mktemp("made_run")
    (base / "tiny.toml").write_text(TINY_TOML)
    cwd = os.getcwd()
    os.chdir(base)
    try:
        assert main([*RUN, "--episodes", "3"]) == 0
    finally:
        os.chdir(cwd)
    return base


@pytest.fixture
def run_copy(made_run, tmp_path, monkeypatch, capsys) -> Path:
    shutil.copytree(made_run, tmp_path / "w")
    monkeypatch.chdir(tmp_path / "w")
    capsys.readouterr()
    return Path("R/tiny/go_west")


def _edit_row(folder: Path, line: int, column: str, value: str) -> None:
    """Set ``column`` of the row on ``line`` (1-based, the header is line 1) of the folder's episodes.csv."""
    p = folder / records.CSV_NAME
    lines = p.read_text().splitlines(keepends=True)
    fields = lines[line - 1].rstrip("\n").split(",")
    fields[ROW_COLUMNS.index(column)] = value
    lines[line - 1] = ",".join(fields) + "\n"
    p.write_text("".join(lines))


ROW_CASES = {
    "row of another env": (2, "env", "env1", r"episodes\.csv line 2: env 'env1' is not this folder's 'tiny'"),
    "row of another planner": (3, "planner", "circler",
                               r"episodes\.csv line 3: planner 'circler' is not this folder's 'go_west'"),
    "row of another variant": (2, "variant", "h8", r"episodes\.csv line 2: variant 'h8' is not this folder's"),
    "unknown reason": (4, "reason", "exploded",
                       r"episodes\.csv line 4: reason 'exploded' is not one of converged, max_steps, stopped, "
                       "out_of_area"),
}


@pytest.mark.parametrize("case", sorted(ROW_CASES))
def test_a_foreign_or_unknown_row_is_refused_by_summary_and_by_a_rerun(run_copy, capsys, case):
    import re

    line_no, column, value, why = ROW_CASES[case]
    _edit_row(run_copy, line_no, column, value)
    assert main(["summary", str(run_copy)]) == 2
    assert re.search(why, _error(capsys))
    assert capsys.readouterr().out == ""
    before = snapshot(run_copy)
    assert main([*RUN, "--episodes", "4"]) == 2
    assert re.search(why, _error(capsys))
    assert snapshot(run_copy) == before


def test_summary_of_a_folder_without_a_manifest_fails_in_one_line(run_copy, capsys):
    (run_copy / records.MANIFEST_NAME).unlink()
    assert main(["summary", str(run_copy)]) == 2
    line = _error(capsys)
    assert "go_west/episodes.csv has no manifest.json beside it" in line and "config (env, success radius)" in line
    assert capsys.readouterr().out == ""


def test_summary_refuses_a_root_with_one_bad_folder_before_printing(run_copy, capsys):
    other = run_copy.parent / "go_west__copy"
    shutil.copytree(run_copy, other)
    (other / records.MANIFEST_NAME).unlink()
    assert main(["summary", "R"]) == 2
    assert "go_west__copy/episodes.csv has no manifest.json" in _error(capsys)
    assert capsys.readouterr().out == ""


def test_summary_of_a_good_folder_still_prints(run_copy, capsys):
    assert main(["summary", str(run_copy)]) == 0
    out = capsys.readouterr().out
    assert "go_west on tiny" in out and "error <= 1 m" in out and "termination:" in out
