"""The maintenance scripts on bad input: `scripts/check_reproduces.py`, `rescore.py`, `move_stats.py` and
`audit_summary.py` give one line naming the file for each corrupt input (never a traceback), bad
arguments exit 2, and a failed run leaves what it would have rewritten as it was.

Each script's ``main`` runs in-process on small folders in ``tmp_path``.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path

import pytest

from ste_bench.cli import main as cli_main

from .cli_harness import ROOT, TINY_TOML

GO_WEST = "tests.planners_for_tests:GoWest"


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"script_{name}", ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


check_reproduces = _script("check_reproduces")
audit_summary = _script("audit_summary")
rescore = _script("rescore")
move_stats = _script("move_stats")


def _one_stderr_line(capsys, prefix: str) -> str:
    captured = capsys.readouterr()
    lines = [x for x in captured.err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith(prefix) and "Traceback" not in captured.err, captured.err
    return lines[0]


# ----------------------------------------------------------------------------- check_reproduces

@pytest.fixture(scope="module")
def made_run(tmp_path_factory) -> Path:
    """A real 2-episode run of a test planner on a tiny env (R/tiny/go_west)."""
    base = tmp_path_factory.mktemp("made_run")
    (base / "tiny.toml").write_text(TINY_TOML)
    assert cli_main(["run", "--agent", GO_WEST, "--env", str(base / "tiny.toml"), "--seed", "0", "--episodes", "2",
                     "--no-progress", "--out", str(base / "R")]) == 0
    return base / "R" / "tiny" / "go_west"


@pytest.fixture
def run_copy(made_run, tmp_path) -> Path:
    shutil.copytree(made_run, tmp_path / "go_west")
    return tmp_path / "go_west"


def test_a_good_folder_reproduces(run_copy, capsys):
    assert check_reproduces.main([str(run_copy), "--sample", "2"]) == 0
    assert "2/2 rows identical" in capsys.readouterr().out


@pytest.mark.parametrize("sample", ["0", "-3"])
def test_a_sample_below_one_is_a_usage_error(run_copy, capsys, sample):
    assert check_reproduces.main([str(run_copy), "--sample", sample]) == 2
    assert f"--sample {sample} must be >= 1" in _one_stderr_line(capsys, "check_reproduces: ")


def test_a_path_without_results_is_a_usage_error(tmp_path, capsys):
    assert check_reproduces.main([str(tmp_path)]) == 2
    assert "no episodes.csv" in _one_stderr_line(capsys, "check_reproduces: ")


def _drop(key: str):
    def edit(m: dict) -> dict:
        node = m
        *parents, last = key.split(".")
        for k in parents:
            node = node[k]
        del node[last]
        return m
    return edit


MANIFEST_CASES = {
    "a list": (lambda text: "[1, 2]", "is not a JSON object"),
    "truncated": (lambda text: text[: len(text) // 2], "manifest.json"),
    "empty": (lambda text: "", "manifest.json"),
    "binary": (lambda text: "\udcff\x00\x01", "manifest.json"),
    "no runs": (lambda text: json.dumps(_drop("runs")(json.loads(text))), "'runs' must be a non-empty list"),
    "no env": (lambda text: json.dumps(_drop("config.env")(json.loads(text))), "config.env is missing"),
    "no scenarios": (lambda text: json.dumps(_drop("config.scenarios")(json.loads(text))),
                     "config.scenarios is missing"),
    "no fingerprint": (lambda text: json.dumps(_drop("config.env.fingerprint")(json.loads(text))),
                       "config.env.fingerprint is missing"),
    "no scenario seed": (lambda text: json.dumps(_drop("config.scenarios.seed")(json.loads(text))),
                         "missing or mistyped entry"),
}


@pytest.mark.parametrize("case", sorted(MANIFEST_CASES))
def test_a_corrupt_manifest_is_one_line_naming_it(run_copy, capsys, case):
    edit, expected = MANIFEST_CASES[case]
    path = run_copy / "manifest.json"
    text = edit(path.read_text())
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    before = path.read_bytes()
    assert check_reproduces.main([str(run_copy), "--sample", "1"]) == 1
    out = capsys.readouterr()
    assert "Traceback" not in out.err and out.err == ""
    line = next(x for x in out.out.splitlines() if "CANNOT CHECK" in x)
    assert expected in line and str(run_copy) in line, line
    assert path.read_bytes() == before


@pytest.mark.parametrize("case", sorted(MANIFEST_CASES))
@pytest.mark.parametrize("script, label", [("rescore", "NOT RE-SCORED"), ("move_stats", "NO LINE")])
def test_rescore_and_move_stats_name_a_corrupt_manifest_in_one_line(run_copy, tmp_path, capsys, case, script,
                                                                    label):
    edit, expected = MANIFEST_CASES[case]
    path = run_copy / "manifest.json"
    path.write_bytes(edit(path.read_text()).encode("utf-8", "surrogateescape"))
    before = sorted((p.name, p.read_bytes()) for p in run_copy.iterdir())
    args = [str(run_copy), "--backup", str(tmp_path / "backup")] if script == "rescore" else \
        [str(run_copy), "--root", str(tmp_path), "--episodes", "1"]
    assert {"rescore": rescore, "move_stats": move_stats}[script].main(args) == 1
    out = capsys.readouterr()
    assert "Traceback" not in out.err + out.out
    line = next(x for x in out.out.splitlines() if label in x)
    assert expected in line and str(run_copy) in line, line
    assert sorted((p.name, p.read_bytes()) for p in run_copy.iterdir()) == before


# ----------------------------------------------------------------------------- audit_summary

AUDIT = ROOT / "results" / "audit" / "agdc_env1.json"


@pytest.fixture
def audits(tmp_path) -> tuple[Path, Path]:
    """(a folder holding one committed audit, a doc with the table markers)."""
    folder = tmp_path / "audit"
    folder.mkdir()
    shutil.copy(AUDIT, folder / AUDIT.name)
    doc = tmp_path / "doc.md"
    doc.write_text(f"intro\n{audit_summary.BEGIN}\nold\n{audit_summary.END}\nend\n")
    return folder, doc


def test_a_good_folder_rewrites_the_table_between_the_markers(audits, capsys):
    folder, doc = audits
    assert audit_summary.main([str(folder), "--doc", str(doc)]) == 0
    text = doc.read_text()
    assert text.startswith("intro\n") and text.endswith("end\n") and "| `agdc` |" in text and "\nold\n" not in text
    assert audit_summary.main([str(folder), "--doc", str(doc), "--check"]) == 0


def _audit_edit(fn):
    def edit(text: str) -> str:
        a = json.loads(text)
        fn(a)
        return json.dumps(a)
    return edit


AUDIT_CASES = {
    "a list": (lambda text: "[]", "is a JSON list, not an audit object"),
    "truncated": (lambda text: text[:100], "is not JSON"),
    "empty": (lambda text: "", "is not JSON"),
    "binary": (lambda text: "\udcff\udcfe\x00", "is not JSON"),
    "no agent": (_audit_edit(lambda a: a.pop("agent")), "'agent' is missing"),
    "gamma a string": (_audit_edit(lambda a: a.update(gamma="0.99")), "'gamma' is missing or not a number"),
    "no behaviour": (_audit_edit(lambda a: a["behaviours"].pop("random_heading")),
                     "behaviours.random_heading lacks"),
    "no ranking pair": (_audit_edit(lambda a: a.update(ranking=[])), "ranking lacks the pair infotaxis > "),
}


@pytest.mark.parametrize("case", sorted(AUDIT_CASES))
def test_a_corrupt_audit_is_one_line_naming_it_and_the_doc_is_unchanged(audits, capsys, case):
    folder, doc = audits
    edit, expected = AUDIT_CASES[case]
    bad = folder / "zz_bad.json"
    bad.write_bytes(edit(AUDIT.read_text()).encode("utf-8", "surrogateescape"))
    before = doc.read_bytes()
    assert audit_summary.main([str(folder), "--doc", str(doc)]) == 2
    line = _one_stderr_line(capsys, "audit_summary: ")
    assert expected in line and str(bad) in line, line
    assert doc.read_bytes() == before


@pytest.mark.parametrize("case", ["no folder", "empty folder", "doc without markers", "no doc"])
def test_a_missing_folder_or_doc_is_one_line_and_rc_2(audits, tmp_path, capsys, case):
    folder, doc = audits
    if case == "no folder":
        folder = tmp_path / "nope"
    elif case == "empty folder":
        folder = tmp_path / "empty"
        folder.mkdir()
    elif case == "doc without markers":
        doc.write_text("no markers here\n")
    else:
        doc = tmp_path / "missing.md"
    assert audit_summary.main([str(folder), "--doc", str(doc)]) == 2
    _one_stderr_line(capsys, "audit_summary: ")
