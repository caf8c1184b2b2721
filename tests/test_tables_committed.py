"""The committed paper_tables/ are exactly what `make tables` produces from the committed results/.

A stale table (results added or changed, code changed, without rerunning `make tables`) fails here:
rerun `make tables` and commit paper_tables/ with the results.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ste_bench.report import tables as T

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "results"
TABLES = REPO / "paper_tables"


@pytest.mark.slow
def test_committed_tables_are_what_make_tables_gives(tmp_path):
    assert RESULTS.is_dir() and TABLES.is_dir(), "results/ and paper_tables/ are committed: they must be here"
    T.make_tables(RESULTS, tmp_path, TABLES / "paper_numbers.toml")
    made = sorted(p.name for p in tmp_path.iterdir())
    assert made == sorted([f"{s}.{x}" for s in T.FILES for x in ("md", "tex")] + ["README.md"])
    stale = [name for name in made
             if not (TABLES / name).is_file()
             or (TABLES / name).read_text(encoding="utf-8") != (tmp_path / name).read_text(encoding="utf-8")]
    assert not stale, f"paper_tables/{', '.join(stale)} differ from what `make tables` gives: rerun `make tables`"
