"""The cases of the issue "Reliability of the newer commands", items 1, 6 and 7, kept fixed.

* `ste-bench tables` (item 1): a missing or empty ``--results``, a bad results folder (truncated,
  binary or header-only episodes.csv, a duplicate row, a row of another env, an unknown reason, a
  manifest that is a list, truncated, missing or another folder's, a dangling symlink) and an empty or
  malformed ``--paper`` each fail in one line and write nothing; ``--skip-bad`` leaves a bad folder out
  and names it; a table that would fill fewer cells than the one it replaces is refused unless
  ``--allow-fewer``, which lists every cell that goes.
* Sweep specs (item 6): every field checked before anything runs, one line naming the field and the
  cell; a registered planner whose extra is missing is still "not available here".
* `summary` and a rerun into a folder (item 7): no manifest, a row of another env, an unknown reason.

Every case runs the CLI in-process on small folders in ``tmp_path`` (never on the repository's results).
"""

from __future__ import annotations

import json
import os
import shutil
import textwrap
from pathlib import Path

import pytest

from ste_bench.cli import main
from ste_bench.runner import records
from ste_bench.runner.episode import ROW_COLUMNS

from .cli_harness import TINY_TOML, snapshot

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "fixtures" / "tables_results"
PAPER = HERE.parent / "paper_tables" / "paper_numbers.toml"
GO_WEST = "tests.planners_for_tests:GoWest"


def _error(capsys) -> str:
    """The one stderr line of a failed command (asserted: exactly one, the error prefix, no traceback)."""
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: ") and "Traceback" not in err, err
    return lines[0]


# ----------------------------------------------------------------------------- item 1: tables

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


# ----------------------------------------------------------------------------- item 6: sweep specs

SPEC_CASES = {
    "defaults envs a string": ("[defaults]\nenvs = 'env1'\n[[cells]]\nplanner = 'infotaxis'\n",
                               r"\[defaults\]: envs must be a list of env names, got a string"),
    "cell envs a string": ("[[cells]]\nplanner = 'infotaxis'\nenvs = 'env1'\n",
                           r"cell 1 \(infotaxis\): envs must be a list of env names, got a string"),
    "envs holding a number": ("[[cells]]\nplanner = 'infotaxis'\nenvs = [1]\n",
                              "envs must be a list of env names, but it holds an integer"),
    "env_set a number": ("[[cells]]\nplanner = 'infotaxis'\nenv_set = 3\n",
                         r"cell 1 \(infotaxis\): env_set must be a table, e\.g\. .* got an integer"),
    "defaults env_set a string": ("[defaults]\nenv_set = 'x'\n[[cells]]\nplanner = 'infotaxis'\n",
                                  r"\[defaults\]: env_set must be a table"),
    "env_set unknown field": ("[[cells]]\nplanner = 'infotaxis'\nenv_set = { nope = 1 }\n",
                              "env_set nope: not an editable env field"),
    "env_set bad value": ("[[cells]]\nplanner = 'infotaxis'\nenv_set = { n_particles = 2.5 }\n",
                          r"env_set n_particles=2\.5: must be an integer"),
    "env_set scenario field, frozen": ("[[cells]]\nplanner = 'infotaxis'\nenv_set = { q_range = [1.0, 2.0] }\n",
                                       "env_set q_range changes how scenarios are drawn.*set eval_seed"),
    "misspelt planner": ("[[cells]]\ntable = 'III'\nplanner = 'infotaxs'\n",
                         r"cell 1 \(infotaxs, table III\): planner 'infotaxs' is not registered: choose one of "
                         r".*infotaxis"),
    "misspelt planner, second cell": ("[[cells]]\nplanner = 'infotaxis'\n[[cells]]\nplanner = 'cig_rll'\n",
                                      r"cell 2 \(cig_rll\): planner 'cig_rll' is not registered"),
    "malformed planner path": ("[[cells]]\nplanner = 'pkg.mod:'\n", "has no class name after ':'"),
    "planner a number": ("[[cells]]\nplanner = 1\n", "planner must be a string, got an integer"),
    "unsafe eval_label": ("[[cells]]\nplanner = 'cig_rl'\neval_label = '../../x'\n",
                          r"cell 1 \(cig_rl\): eval_label '\.\./\.\./x' is not a safe name"),
    "unsafe variant": ("[[cells]]\nplanner = 'infotaxis'\nvariant = '../x'\n", r"variant '\.\./x' is not a safe name"),
    "unknown learned variant": ("[[cells]]\nplanner = 'cig_rl'\nvariant = 'no_such_variant'\n",
                                "unknown cig_rl variant 'no_such_variant': choose one of default"),
    "unknown env": ("[[cells]]\nplanner = 'infotaxis'\nenv = 'env3'\n", "env 'env3': unknown env 'env3'"),
    "missing env file": ("[[cells]]\nplanner = 'infotaxis'\nenv = 'nowhere.toml'\n",
                         r"env file nowhere\.toml does not exist"),
    "seeds a number": ("[[cells]]\nplanner = 'cig_rl'\nseeds = 0\n",
                       "seeds must be a list of training seeds .*got an integer"),
    "negative seed": ("[[cells]]\nplanner = 'cig_rl'\nseeds = [0, -1]\n", "seed -1 must be >= 0"),
    "fractional seed": ("[[cells]]\nplanner = 'cig_rl'\nseeds = [1.5]\n", "but it holds a number"),
    "repeated seed": ("[[cells]]\nplanner = 'cig_rl'\nseeds = [0, 0]\n", r"seeds = \[0, 0\] repeats a seed"),
    "boolean seed": ("[[cells]]\nplanner = 'cig_rl'\nseed = true\n", "seed must be an integer >= 0, got a boolean"),
    "defaults seeds negative": ("[defaults]\nseeds = [-2]\n[[cells]]\nplanner = 'cig_rl'\n",
                                r"\[defaults\]: seed -2 must be >= 0"),
    "zero episodes": ("[[cells]]\nplanner = 'infotaxis'\nepisodes = 0\n", "episodes = 0 must be >= 1"),
    "a trillion episodes": ("[[cells]]\nplanner = 'infotaxis'\nepisodes = 1000000000000\n",
                            "episodes = 1000000000000 must be <= 1,000,000"),
    "episodes a string": ("[[cells]]\nplanner = 'infotaxis'\nepisodes = '10'\n",
                          "episodes must be an integer >= 1, got a string"),
    "defaults episodes fractional": ("[defaults]\nepisodes = 2.5\n[[cells]]\nplanner = 'infotaxis'\n",
                                     r"\[defaults\]: episodes must be an integer >= 1, got a number"),
    "negative eval_seed": ("[[cells]]\nplanner = 'infotaxis'\neval_seed = -1\n", "eval_seed = -1 must be >= 0"),
    "unknown profile": ("[[cells]]\nplanner = 'cig_rl'\nprofile = 'shrt'\n",
                        "profile: unknown training profile 'shrt'"),
    "defaults profile a number": ("[defaults]\nprofile = 3\n[[cells]]\nplanner = 'cig_rl'\n",
                                  r"\[defaults\]: profile must be a string"),
    "empty out": ("[[cells]]\nplanner = 'infotaxis'\nout = ''\n", "out = '' must be a folder path"),
    "out is a file": ("[[cells]]\nplanner = 'infotaxis'\nout = 'a_file'\n", "out = 'a_file' is a file, not a folder"),
    "train_out a number": ("[[cells]]\nplanner = 'cig_rl'\ntrain_out = 3\n", "train_out must be a string"),
    "table a number": ("[[cells]]\nplanner = 'infotaxis'\ntable = 3\n", "table must be a string"),
    "config a list": ("[[cells]]\nplanner = 'infotaxis'\nconfig = [1]\n", "config must be a table"),
    "learned config without eval_label": ("[[cells]]\nplanner = 'cig_rl'\nconfig = { action = 'stochastic' }\n",
                                          "needs an eval_label"),
}


@pytest.mark.parametrize("case", sorted(SPEC_CASES))
def test_a_bad_spec_field_is_refused_before_anything_runs(tmp_path, monkeypatch, capsys, case):
    import re

    monkeypatch.chdir(tmp_path)
    body, why = SPEC_CASES[case]
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "s.toml").write_text(body)
    before = snapshot(tmp_path)
    assert main(["sweep", "--spec", "s.toml"]) == 2  # not --dry-run: nothing may run or be written
    line = _error(capsys)
    assert line.startswith("ste-bench: error: spec s.toml ") and re.search(why, line), line
    assert snapshot(tmp_path) == before


def test_a_registered_planner_without_its_extra_is_not_available_here(tmp_path, monkeypatch, capsys):
    from ste_bench import register

    register("needs_extra_probe", "no_such_module_for_reliability_probe:Planner", extra="drl")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(textwrap.dedent("""
        [defaults]
        envs = ["env1"]
        episodes = 2
        [[cells]]
        planner = "needs_extra_probe"
    """))
    assert main(["sweep", "--spec", "s.toml", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "not available here: planner 'needs_extra_probe' needs `pip install -e .[drl]`" in out
    assert "1 not available here, 0 failing" in out


def test_the_committed_specs_pass_the_checks():
    from ste_bench.sweep.spec import load_spec

    root = HERE.parent / "paper_tables" / "specs"
    counts = {p.name: len(load_spec(p).cells) for p in sorted(root.glob("*.toml"))}
    assert set(counts) == {"cig_rl_study.toml", "paper.toml", "robustness.toml", "smoke.toml"}
    assert min(counts.values()) > 0


# ----------------------------------------------------------------------------- item 7: summary and reruns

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


def test_an_unknown_sweep_profile_is_refused_before_anything_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text("[defaults]\nenvs = ['env1']\n[[cells]]\nplanner = 'cig_rl'\n")
    before = snapshot(tmp_path)
    assert main(["sweep", "--spec", "s.toml", "--profile", "shrt"]) == 2
    assert "--profile: unknown training profile 'shrt'" in _error(capsys)
    assert snapshot(tmp_path) == before
