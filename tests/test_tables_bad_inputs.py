"""`ste-bench tables` on bad input: a missing or empty ``--results``, a bad results folder (truncated,
binary or header-only episodes.csv, a duplicate row, a row of another env, an unknown reason, a manifest
that is a list, truncated, missing or another folder's, a dangling symlink) and an empty or malformed
``--paper`` each fail in one line and write nothing; ``--skip-bad`` leaves a bad folder out and names it;
a table that would fill fewer cells than the one it replaces is refused unless ``--allow-fewer``, which
lists every cell that goes.

Every case runs the CLI in-process on small folders in ``tmp_path`` (never on the repository's results).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from ste_bench.cli import main
from ste_bench.runner import records

from .cli_harness import snapshot

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "fixtures" / "tables_results"
PAPER = HERE.parent / "paper_tables" / "paper_numbers.toml"


def _error(capsys) -> str:
    """The one stderr line of a failed command (asserted: exactly one, the error prefix, no traceback)."""
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: ") and "Traceback" not in err, err
    return lines[0]


@pytest.fixture(scope="module")
def tables_base(tmp_path_factory) -> tuple[Path, Path]:
    """(a results root: the tables fixture without its mislabelled folder, the tables it gives)."""
    base = tmp_path_factory.mktemp("tables_base")
    res = base / "res"
    shutil.copytree(FIXTURE, res, ignore=shutil.ignore_patterns("_make_fixture.py"))
    shutil.rmtree(res / "env1" / "mislabelled")  # another folder's manifest: a bad folder of its own case
    out = base / "out"
    assert main(["tables", "--results", str(res), "--out", str(out), "--paper", str(PAPER)]) == 0
    return res, out


@pytest.fixture
def tables_copy(tables_base, tmp_path, capsys) -> tuple[Path, Path]:
    res, out = tmp_path / "res", tmp_path / "out"
    shutil.copytree(tables_base[0], res, symlinks=True)
    shutil.copytree(tables_base[1], out)
    capsys.readouterr()
    return res, out


def _tables(res: Path, out: Path, *extra: str, paper: Path = PAPER) -> int:
    return main(["tables", "--results", str(res), "--out", str(out), "--paper", str(paper), *extra])


def _csv(res: Path, leaf: str = "env1/infotaxis") -> Path:
    return res / leaf / records.CSV_NAME


def _truncate(res):
    p = _csv(res)
    p.write_bytes(p.read_bytes()[:-40])


def _binary(res):
    _csv(res).write_bytes(bytes(range(256)) * 4)


def _header_only(res):
    _csv(res).write_text(records.HEADER_LINE)


def _duplicate_row(res):
    p = _csv(res)
    lines = p.read_text().splitlines(keepends=True)
    p.write_text("".join(lines + lines[-1:]))


def _row_of_another_env(res):
    p = _csv(res)
    lines = p.read_text().splitlines(keepends=True)
    lines[3] = lines[3].replace(",env1,", ",env2,", 1)
    p.write_text("".join(lines))


def _unknown_reason(res):
    p = _csv(res)
    lines = p.read_text().splitlines(keepends=True)
    lines[2] = lines[2].replace(",converged,", ",exploded,").replace(",max_steps,", ",exploded,")
    p.write_text("".join(lines))


def _manifest_list(res):
    (res / "env1/infotaxis/manifest.json").write_text("[1, 2, 3]")


def _manifest_truncated(res):
    m = res / "env1/infotaxis/manifest.json"
    m.write_text(m.read_text()[:50])


def _manifest_missing(res):
    (res / "env1/infotaxis/manifest.json").unlink()


def _manifest_of_another_planner(res):
    shutil.copy(res / "env1/entrotaxis/manifest.json", res / "env1/infotaxis/manifest.json")


def _manifest_of_another_env(res):
    shutil.copy(res / "env2/infotaxis/manifest.json", res / "env1/infotaxis/manifest.json")


def _dangling_folder_symlink(res):
    os.symlink(res / "nowhere", res / "env1" / "ghost")


def _dangling_csv_symlink(res):
    p = _csv(res)
    p.unlink()
    os.symlink(res / "nowhere.csv", p)


BAD_FOLDERS = {
    "truncated episodes.csv": (_truncate, "env1/infotaxis", r"env1/infotaxis/episodes\.csv ends in a truncated row"),
    "binary episodes.csv": (_binary, "env1/infotaxis", r"env1/infotaxis/episodes\.csv is not a text file"),
    "header-only episodes.csv": (_header_only, "env1/infotaxis", "holds the header but no rows"),
    "duplicate row": (_duplicate_row, "env1/infotaxis", "duplicate scenario_id"),
    "row of another env": (_row_of_another_env, "env1/infotaxis",
                           r"episodes\.csv line 4: env 'env2' is not this folder's 'env1'"),
    "unknown reason": (_unknown_reason, "env1/infotaxis", r"episodes\.csv line 3: reason 'exploded' is not one of"),
    "manifest is a list": (_manifest_list, "env1/infotaxis", "is not a JSON object"),
    "manifest truncated": (_manifest_truncated, "env1/infotaxis", "is not valid JSON"),
    "manifest missing": (_manifest_missing, "env1/infotaxis", r"it has no manifest\.json"),
    "another planner's manifest": (_manifest_of_another_planner, "env1/infotaxis",
                                   "its manifest says planner 'entrotaxis'"),
    "another env's manifest": (_manifest_of_another_env, "env1/infotaxis", "its manifest says env 'env2', not 'env1'"),
    "dangling folder symlink": (_dangling_folder_symlink, "env1/ghost", "it is a dangling symlink"),
    "dangling episodes.csv symlink": (_dangling_csv_symlink, "env1/infotaxis", "episodes.csv is a dangling symlink"),
}


@pytest.mark.parametrize("case", sorted(BAD_FOLDERS))
def test_a_bad_results_folder_fails_tables_and_writes_nothing(tables_copy, capsys, case):
    import re

    res, out = tables_copy
    damage, rel, reason = BAD_FOLDERS[case]
    damage(res)
    before = snapshot(out)
    assert _tables(res, out) == 2
    line = _error(capsys)
    assert re.search(rf"bad results folder\(s\) under .*: {re.escape(rel)}: .*{reason}", line), line
    assert "--skip-bad" in line
    assert snapshot(out) == before


@pytest.mark.parametrize("case", sorted(BAD_FOLDERS))
def test_skip_bad_leaves_the_folder_out_and_names_it(tables_copy, capsys, case):
    import re

    res, out = tables_copy
    damage, rel, reason = BAD_FOLDERS[case]
    damage(res)
    # The Infotaxis cells go with the folder: --allow-fewer too (a dangling extra folder loses none).
    assert _tables(res, out, "--skip-bad", "--allow-fewer") == 0
    stdout = capsys.readouterr().out
    assert re.search(rf"^skipped {re.escape(rel)} \(bad; --skip-bad\): .*{reason}", stdout, re.M), stdout
    assert f"`{rel}`: skipped" in (out / "README.md").read_text()


def test_the_fixture_with_a_bad_folder_needs_skip_bad(tmp_path, capsys):
    assert _tables(FIXTURE, tmp_path / "out") == 2
    assert "env1/mislabelled: its manifest says planner 'infotaxis' with label 'other'" in _error(capsys)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("results, why", [
    ("resluts", r"--results .*resluts does not exist"),
    ("a_file", r"--results .*a_file is a file, not a folder"),
    ("empty", r"--results .*empty holds no usable results"),
    ("only_skipped", r"--results .*only_skipped holds no usable results \(1 folder\(s\) skipped: env1/infotaxis: "
                     r"made on scenarios"),
])
def test_tables_refuses_a_missing_or_empty_results_root(tables_copy, tmp_path, capsys, results, why):
    import re

    _, out = tables_copy
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "empty" / "env1").mkdir(parents=True)
    only = tmp_path / "only_skipped" / "env1" / "infotaxis"
    shutil.copytree(tables_copy[0] / "env1" / "infotaxis", only)
    m = json.loads((only / "manifest.json").read_text())
    m["config"]["scenarios"] = {"kind": "seed", "seed": 3}
    (only / "manifest.json").write_text(json.dumps(m))
    before = snapshot(out)
    assert _tables(tmp_path / results, out) == 2
    assert re.search(why, _error(capsys))
    assert snapshot(out) == before


def test_a_typo_in_results_leaves_a_fresh_out_folder_uncreated(tmp_path, capsys):
    assert _tables(tmp_path / "resluts", tmp_path / "paper_tables") == 2
    assert "does not exist" in _error(capsys)
    assert not (tmp_path / "paper_tables").exists()


PAPERS = {
    "empty": ("", "holds no numbers"),
    "malformed TOML": ("[table3.env1\n", "is not valid TOML"),
    "a table that is a number": ("table3 = 3\ntable4 = {}\ntable5 = {}\ntable6 = {}\n", "table3 must be a table"),
    "a misspelt row": ("[table3.env1]\ninfotaxs = { sr = 1.0 }\n[table4]\n[table5]\n[table6]\n",
                       r"table3\.env1\.infotaxs is not a key of table3"),
    "a missing table": ("[table3.env1]\ninfotaxis = { sr = 1.0 }\n", r"lacks \[table4\]"),
    "a text value": ("[table3.env1]\ninfotaxis = { sr = '87' }\n[table4]\n[table5]\n[table6]\n",
                     "sr = '87' must be a finite number"),
    "an unknown table": ("table7 = {}\n", "unknown table 'table7'"),
    "binary": (None, "is not a text file"),
}


@pytest.mark.parametrize("case", sorted(PAPERS))
def test_a_bad_paper_file_fails_in_one_line(tables_copy, tmp_path, capsys, case):
    import re

    res, out = tables_copy
    text, why = PAPERS[case]
    paper = tmp_path / "paper.toml"
    if text is None:
        paper.write_bytes(b"\xff\xfe\x00" * 10)
    else:
        paper.write_text(text)
    before = snapshot(out)
    assert _tables(res, out, paper=paper) == 2
    assert re.search(why, _error(capsys))
    assert snapshot(out) == before


def test_fewer_filled_cells_are_refused_unless_allow_fewer(tables_copy, capsys):
    res, out = tables_copy
    shutil.rmtree(res / "env1" / "infotaxis")
    before = snapshot(out)
    assert _tables(res, out) == 2
    line = _error(capsys)
    assert "the new tables fill fewer cells than those in" in line and "table3.md (" in line
    assert "table3.md: row 'Infotaxis', column 'Env 1 SR (%)'" in line and "--allow-fewer" in line
    assert snapshot(out) == before

    assert _tables(res, out, "--allow-fewer") == 0
    stdout = capsys.readouterr().out
    assert "cell gone: table3.md: row 'Infotaxis', column 'Env 1 SR (%)' (was '" in stdout
    assert "cell gone: table3.md: row 'Infotaxis', column 'Env 1 MTD (m)'" in stdout
    assert snapshot(out) != before
    # Now the written tables are the baseline: the same results again lose nothing.
    assert _tables(res, out) == 0
    assert "cell gone" not in capsys.readouterr().out


def test_tables_names_every_skipped_folder_on_the_console(tables_copy, capsys):
    res, out = tables_copy
    moved = res / "env1" / "entrotaxis.stale-20240101-000000"
    shutil.copytree(res / "env1" / "entrotaxis", moved)
    assert _tables(res, out) == 0
    stdout = capsys.readouterr().out
    assert "skipped stop_1m/env1/entrotaxis: its manifest's stop rule is position_std_m < 0.1" in stdout
    assert "skipped env1/infotaxis__h16: its name promises {'n_headings': 16}" in stdout
    assert f"skipped env1/{moved.name}: it was moved aside by `ste-bench sweep --rerun-stale`" in stdout
    assert "(5 skipped," in stdout  # and the two robustness folders of the fixture


def test_refilling_the_same_tables_changes_no_file(tables_copy, capsys):
    res, out = tables_copy
    before = snapshot(out)
    assert _tables(res, out) == 0
    assert snapshot(out) == before and "cell gone" not in capsys.readouterr().out


