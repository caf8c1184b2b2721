"""The tests themselves can fail: checked on the source of every test file with ``ast``.

* every ``pytest.raises`` names the message it expects (``match=``): a bare ``pytest.raises(ValueError)``
  passes on any ValueError, the wrong one included;
* no test skips because a dependency that `make install` and CI always install (the ``dev``, ``drl`` and
  ``ray`` extras) is missing (``pytest.importorskip``), nor because committed ``results/`` or
  ``paper_tables/`` files are missing: those are part of the repository, so a missing one is a bug;
* a planner a test registers is gone after the test (the autouse fixture of ``tests/conftest.py``).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from ste_bench import register, registered

ROOT = Path(__file__).resolve().parents[1]
TEST_FILES = sorted(p for folder in ("tests", "benchmarks") for p in (ROOT / folder).rglob("*.py"))

#: ``"path/from/root.py:line"`` -> why that ``pytest.raises`` cannot name its message.  Keep it empty:
#: an exception without a message can be given one (a test double's ``raise X("...")``).
RAISES_WITHOUT_MATCH_ALLOWED: dict[str, str] = {}

#: Fragments of a skip condition that mean "a committed file is missing".
_COMMITTED_FILE_CHECKS = (".exists(", ".is_dir(", ".is_file(", "COMMITTED", "RESULTS", "results", "paper_tables")


def _where(path: Path, node: ast.AST) -> str:
    return f"{path.relative_to(ROOT).as_posix()}:{node.lineno}"


def _pytest_attr(node: ast.AST) -> str | None:
    """``"raises"`` for ``pytest.raises`` (and ``"mark.skipif"`` for ``pytest.mark.skipif``), else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name) and node.id == "pytest" and parts:
        return ".".join(reversed(parts))
    return None


def _calls(name: str):
    """``(path, call)`` for each call of ``pytest.<name>`` (or of ``<name>`` imported from pytest)."""
    for path in TEST_FILES:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        imported = {alias.asname or alias.name for node in ast.walk(tree)
                    if isinstance(node, ast.ImportFrom) and node.module == "pytest"
                    for alias in node.names if alias.name == name.rpartition(".")[2]}
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and (_pytest_attr(node.func) == name
                                               or isinstance(node.func, ast.Name) and node.func.id in imported):
                yield path, node


def test_the_checks_below_see_the_test_files():
    assert len(TEST_FILES) > 50 and Path(__file__) in TEST_FILES
    assert len(list(_calls("raises"))) > 100


def test_every_pytest_raises_names_its_message():
    bare = [f"{_where(path, call)}: {ast.unparse(call)}" for path, call in _calls("raises")
            if not any(k.arg == "match" for k in call.keywords)
            and _where(path, call) not in RAISES_WITHOUT_MATCH_ALLOWED]
    assert not bare, ("pytest.raises without match= (use `with pytest.raises(Error, match=...)`, with a "
                      "distinctive fragment of the message, re.escape'd where it has regex characters):\n"
                      + "\n".join(bare))


def test_the_exemptions_are_still_needed():
    sites = {_where(path, call) for path, call in _calls("raises")}
    stale = sorted(set(RAISES_WITHOUT_MATCH_ALLOWED) - sites)
    assert not stale, f"RAISES_WITHOUT_MATCH_ALLOWED names no pytest.raises any more: {stale}"


def test_no_test_skips_for_a_dependency_that_ci_installs():
    sites = [f"{_where(path, call)}: {ast.unparse(call)}" for path, call in _calls("importorskip")
             if path.is_relative_to(ROOT / "tests")]
    assert not sites, ("the dev, drl and ray extras are installed by `make install` and CI: import the "
                       "module (a missing one then fails) instead of skipping:\n" + "\n".join(sites))


def test_no_test_skips_when_committed_files_are_missing():
    found = []
    for path in TEST_FILES:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and _pytest_attr(node.func) == "mark.skipif":
                condition = " ".join(ast.unparse(a) for a in node.args)
                if any(f in condition for f in _COMMITTED_FILE_CHECKS):
                    found.append(f"{_where(path, node)}: {ast.unparse(node)}")
            if isinstance(node, ast.If) and any(f in ast.unparse(node.test) for f in _COMMITTED_FILE_CHECKS):
                skips = [c for c in ast.walk(node) if isinstance(c, ast.Call) and _pytest_attr(c.func) == "skip"]
                found += [f"{_where(path, c)}: {ast.unparse(c)} under `if {ast.unparse(node.test)}`" for c in skips]
    assert not found, ("committed results/ and paper_tables/ are part of the repository: assert that they "
                       "exist instead of skipping:\n" + "\n".join(found))


# The pair below runs in file order (pytest's default; xdist's --dist loadfile keeps a file on one worker).
# Run alone, the second passes trivially; run with the first, it fails if the registry is not restored.
_PROBE = "hygiene_probe_planner"


def test_a_planner_registered_by_a_test_is_there_during_the_test():
    assert _PROBE not in registered()
    register(_PROBE, "tests.planners_for_tests:Circler")
    assert registered()[_PROBE] == "tests.planners_for_tests:Circler"


def test_and_gone_after_it():
    assert _PROBE not in registered()
    assert {"infotaxis", "entrotaxis", "cig_rl"} <= set(registered())


# ----------------------------------------------------------------------------- no history in the code

#: Where the project describes what is: the package, its docs, the README, the tests, the benchmarks, the
#: scripts, the specs, the build.  History lives in commit messages and a method card's "Version history".
_DESCRIBED_ROOTS = ("ste_bench", "docs", "tests", "benchmarks", "scripts", "paper_tables/specs", ".ci")
DESCRIBED_FILES = sorted(
    p for p in [*(f for d in _DESCRIBED_ROOTS for f in (ROOT / d).rglob("*")),
                ROOT / "README.md", ROOT / "Makefile", ROOT / "pyproject.toml"]
    if p.is_file() and p.suffix in {".py", ".md", ".toml", ".sh", ""} and "__pycache__" not in p.parts
    and "data" not in p.relative_to(ROOT).parts)

#: An issue number (the word, an optional "#", digits), or the work log's "the issue" / "this issue".
_ISSUE_TALK = re.compile(r"\bissues? ?#?\d+|\b(?:the|this|that|an?) issue\b|\bissue's\b"
                         r"|\((?:items?|see item) \d+[^)]*\)|\bof item \d+\b", re.IGNORECASE)


def test_no_issue_numbers_or_work_log_talk_in_code_docs_or_tests():
    assert len(DESCRIBED_FILES) > 150
    found = [f"{p.relative_to(ROOT)}:{n}: {line.strip()}"
             for p in DESCRIBED_FILES if p != Path(__file__)
             for n, line in enumerate(p.read_text(encoding="utf-8", errors="replace").splitlines(), 1)
             if _ISSUE_TALK.search(line)]
    assert not found, "\n".join(found)


def test_no_test_module_is_named_after_an_issue():
    named = [p.name for p in TEST_FILES if re.search(r"issue|reliability_cases|item_?\d", p.stem)]
    assert not named, named


def test_the_issue_pattern_finds_what_it_is_for():
    n = 22  # built at run time, so this file cites no issue number itself
    for text in (f"issue {n}'s protocol", f"Issue #{n}", f"issues {n}", "(item 1 of the issue)", "this issue's learner",
                 "the refusal (item 5).", "the 2x of item 1 is"):
        assert _ISSUE_TALK.search(text), text
    for text in ("a known issue with numba", "issued by the runner", f"tissue {n}"):
        assert not _ISSUE_TALK.search(text), text
