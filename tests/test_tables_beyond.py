"""Table III's section of training-free planners beyond the paper (``tables.BEYOND``): its rows where
their folders exist, none otherwise, and each row paired against Infotaxis at the same heading count."""

from __future__ import annotations

from ste_bench.report import tables as T

from .synthetic_results import PAPER_NUMBERS, first_successes, free_folder

PAPER = PAPER_NUMBERS
_success = first_successes


def test_rows_and_pairs_against_infotaxis_at_the_same_heading_count(tmp_path):
    root = tmp_path / "results"
    for env in ("env1", "env2"):
        free_folder(root, env, "infotaxis", _success(0.9), {"n_headings": 4}, steps_ok=80)
        free_folder(root, env, "infotaxis", _success(0.95), {"n_headings": 16}, variant="h16", steps_ok=70)
        free_folder(root, env, "space_aware_infotaxis", _success(0.9), {"n_headings": 4}, steps_ok=70)
        free_folder(root, env, "dcee", _success(0.2), {"n_headings": 16}, variant="h16", steps_ok=90)
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    assert T.BEYOND_TITLE in md
    sai = next(x for x in md.splitlines() if x.startswith("| Space-aware infotaxis, 4 headings"))
    assert "| 90.0 [" in sai
    assert "| DCEE, 16 headings (`dcee__h16`) |" in md
    assert "DCEE, 4 headings" not in md and "space_aware_infotaxis__h16" not in md.split("## Training-free")[1]
    pairs = md.split("## Training-free planners beyond the paper")[1].splitlines()
    line = next(x for x in pairs if x.startswith("| `env1/space_aware_infotaxis` | `env1/infotaxis` |"))
    assert "| +0.0 [" in line and "| -20.0 [-20.0, -20.0] |" in line  # 70 against 80 steps of 2 m
    line = next(x for x in pairs if x.startswith("| `env2/dcee__h16` | `env2/infotaxis__h16` |"))
    assert "| -75.0 [" in line and "| 0 / 150 |" in line and "| +40.0 [+40.0, +40.0] |" in line
    assert "* `space_aware_infotaxis`: space-aware infotaxis" in md


def test_a_suite_without_them_has_no_such_section(tmp_path):
    root = tmp_path / "results"
    free_folder(root, "env1", "infotaxis", _success(0.9), {"n_headings": 4})
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    assert T.BEYOND_TITLE not in md and "Training-free planners beyond" not in md and "dcee" not in md


def test_a_folder_that_lost_rows_is_refused_naming_both_counts(tmp_path, capsys):
    from ste_bench.cli import main

    root = tmp_path / "results"
    d = free_folder(root, "env1", "infotaxis", _success(0.9), {"n_headings": 4})
    other = free_folder(root, "env1", "entrotaxis", _success(0.9), {"n_headings": 4})
    lines = (d / "episodes.csv").read_text().splitlines(keepends=True)
    (d / "episodes.csv").write_text("".join(lines[:101]))  # the header and 100 of the 200 rows
    try:
        T.build(root, T.load_paper(PAPER))
        raise AssertionError("a folder that lost rows was used")
    except ValueError as err:
        assert "holds 100 rows but its manifest records 200 written" in str(err)
    assert main(["compare", str(other), str(d)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rows were lost" in err[0]


def test_folders_where_the_tables_do_not_read_are_named(tmp_path):
    import shutil

    root = tmp_path / "results"
    free_folder(root, "env1", "infotaxis", _success(0.9), {"n_headings": 4})
    src = free_folder(tmp_path / "elsewhere", "env1", "infotaxis", _success(0.9), {"n_headings": 4})
    for rel in ("robustness/bogus/env1/infotaxis", "robustness/mild/env9/infotaxis", "robustness/mild/infotaxis",
                "stop_1m/infotaxis"):
        shutil.copytree(src, root / rel)
    readme = T.build(root, T.load_paper(PAPER))["README.md"]
    for rel in ("robustness/bogus/env1/infotaxis", "robustness/mild/env9/infotaxis", "robustness/mild/infotaxis",
                "stop_1m/infotaxis"):
        assert f"`{rel}`: skipped" in readme and "not where the tables read results" in readme, rel
