"""The sweep's spec of the paper's tables (paper_tables/specs/paper.toml) lists the cells that
``report.table_rows`` declares: the rows make tables draws and the folders make results fills are
one list, held equal here."""

from __future__ import annotations

import tomllib
from pathlib import Path

from ste_bench.report import table_rows as T

SPEC = Path(__file__).resolve().parents[1] / "paper_tables" / "specs" / "paper.toml"


def _cells(table: str) -> set[tuple[str, str]]:
    """(planner, variant) of the spec's cells of ``table`` ("default" where a cell names none)."""
    out = set()
    for cell in tomllib.loads(SPEC.read_text())["cells"]:
        if cell["table"] != table:
            continue
        for variant in cell.get("variants", [cell.get("variant", "default")]):
            out.add((cell["planner"], variant))
    return out


def test_table_iii_main_rows_floors_and_explanatory_sections_are_the_declared_ones():
    assert _cells("III") == {(key, "default") for key, _ in T.PAPER_PLANNERS}
    assert _cells("III floor") == {(leaf, "default") for leaf, _ in T.FLOORS}
    assert _cells("III headings") == {(key, f"h{n}") for key, _ in T.PAPER_PLANNERS[:2] for n in T.MORE_HEADINGS}
    assert _cells("III legacy") == {(key, T.LEGACY_GRID_LEAF) for key, _ in T.PAPER_PLANNERS[:2]}
    assert _cells("III beyond") == {(key, "default" if n == 4 else f"h{n}") for key, _ in T.BEYOND
                                    for n in T.BEYOND_HEADINGS}
    assert _cells("III info_obs") == {(key, T.INFO_VARIANT) for key, _ in T.INFO_STATE}


def test_tables_iv_and_v_are_the_declared_ablations_and_eta_grid():
    assert _cells("IV") == {("cig_rl", key) for key, _ in T.ABLATIONS if key != "default"}
    etas = {T._eta_of(variant) for _, variant in _cells("V")}
    assert etas == set(T.ETAS) - {T.DEFAULT_ETA}
