"""The tables' significance marks: McNemar for a row of one folder, the seed-aware test for a row of 2+ seeds.

Synthetic results with made-up success patterns over the same 400 frozen scenario ids, built so that
the exact McNemar test of the lowest seeds (what a single-seed test says) and the seed-aware paired
test (``metrics.paired_pooled_comparison``: training seeds, then scenarios) disagree:

* env1: CIG-RL's seeds are far apart (SR 0.30, 0.70, 0.70) and PC-DQN's two seeds both score 0.45.
  McNemar of the lowest seeds: +15 pp, p ~ 1e-9; seed-aware: the reference's seed spread swamps it.
* env2: CIG-RL's three seeds learnt the same policy (SR 0.50 each); PC-DQN's seed 0 adds 5 successes
  (McNemar b = 5, c = 0: p = 0.0625) and its seed 1 adds 100; every resample of the seed-aware test
  is >= 0 and the interval excludes 0.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ste_bench.report import metrics as M
from ste_bench.report import tables as T

from .synthetic_results import learned_folder

N = 400
PAPER = Path(__file__).resolve().parent.parent / "paper_tables" / "paper_numbers.toml"


def _pattern(sr: float, seed: int) -> np.ndarray:
    """A success pattern with exactly round(sr * N) successes, shuffled by ``seed``."""
    s = np.zeros(N, dtype=bool)
    s[: round(sr * N)] = True
    return np.random.default_rng(seed).permutation(s)


def _with_extra(base: np.ndarray, k: int, seed: int) -> np.ndarray:
    """``base`` plus ``k`` more successes on scenarios it failed."""
    out = base.copy()
    out[np.random.default_rng(seed).choice(np.flatnonzero(~base), size=k, replace=False)] = True
    return out


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> tuple[Path, dict]:
    root = tmp_path_factory.mktemp("significance") / "results"
    ref1 = [_pattern(0.30, 1), _pattern(0.70, 2), _pattern(0.70, 3)]
    row1 = [_pattern(0.45, 4), _pattern(0.45, 5)]
    same = _pattern(0.50, 6)
    ref2 = [same, same.copy(), same.copy()]
    row2 = [_with_extra(same, 5, 7), _with_extra(same, 100, 8)]
    for env, ref, row in (("env1", ref1, row1), ("env2", ref2, row2)):
        for seed, s in enumerate(ref):
            learned_folder(root, env, "cig_rl", seed, s)
        for seed, s in enumerate(row):
            learned_folder(root, env, "pc_dqn", seed, s)
    return root, {"env1": (row1, ref1), "env2": (row2, ref2)}


def _sr_cells(md: str, label: str) -> list[str]:
    """The SR cells (env1, env2) of the row ``label`` of Table III's Markdown."""
    line = next(x for x in md.splitlines() if x.startswith(f"| {label} |"))
    cells = [c.strip() for c in line.strip("|").split("|")][1:]
    return [cells[0], cells[6]]  # per env: SR, SR paper, SR at end, MTD, MTD paper, Rev.


def test_the_two_tests_disagree_on_the_synthetic_rows(results):
    _, arrays = results
    for env, want_mcnemar, want_seed_aware in (("env1", True, False), ("env2", False, True)):
        row, ref = arrays[env]
        ids = np.arange(N)
        mc = M.paired_comparison(ids, row[0], np.zeros(N), ids, ref[0], np.zeros(N))
        pooled = M.paired_pooled_comparison([ids] * len(row), row, [ids] * len(ref), ref)
        assert (mc.mcnemar_p < T.ALPHA) is want_mcnemar, (env, mc.mcnemar_p)
        assert pooled.excludes_zero is want_seed_aware, (env, pooled.sr_diff)
        assert pooled.n_shared == N and pooled.n_seeds_a == len(row) and pooled.n_seeds_b == len(ref)
        assert pooled.sr_diff.value == pytest.approx(np.mean(row) - np.mean(ref))


def test_a_row_of_two_seeds_is_marked_by_the_seed_aware_test(results):
    root, _ = results
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    env1, env2 = _sr_cells(md, "PC-DQN")
    assert env1.startswith("45.0 [") and "short, seeds 0-1" in env1  # McNemar would mark it; seed-aware: no
    assert env2.startswith("63.1† [")                                  # McNemar would not; seed-aware: yes
    # Its seed rows are one folder each: McNemar against the reference's lowest seed.
    seed0 = next(x for x in md.splitlines() if x.startswith("| ↳ seed 0 (`pc_dqn__short`) |"))
    assert re.match(r"\| ↳ seed 0 \(`pc_dqn__short`\) \| 45\.0† \[.*\| 51\.2 \[", seed0)
    # The CIG-RL main row is the reference: not tested.
    assert "†" not in _sr_cells(md, "CIG-RL")[0] + _sr_cells(md, "CIG-RL")[1]


def test_the_notes_and_the_test_list_say_which_test(results):
    root, _ = results
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    note = next(x for x in md.splitlines() if x.startswith("* †:"))
    assert "A row of one results folder" in note and "exact McNemar test" in note
    assert "A row pooled over 2 or more training seeds: the seed-aware paired test" in note
    assert "`metrics.paired_pooled_comparison`" in note
    assert ("env1: `env1/cig_rl__short` (lowest seed), with `env1/cig_rl__short-seed1`, "
            "`env1/cig_rl__short-seed2` for the seed-aware test") in note
    tests = md.split("## Paired tests against the reference")[1]
    lines = tests.splitlines()
    pooled1 = next(x for x in lines if x.startswith("| `env1/pc_dqn__short`, `env1/pc_dqn__short-seed1` |"))
    assert "| `env1/cig_rl__short`, `env1/cig_rl__short-seed1`, `env1/cig_rl__short-seed2` |" in pooled1
    assert f"| {T.SEED_AWARE} | {N} | -11.7 [" in pooled1 and pooled1.endswith("| n/a | n/a |  |")
    pooled2 = next(x for x in lines if x.startswith("| `env2/pc_dqn__short`, `env2/pc_dqn__short-seed1` |"))
    assert f"| {T.SEED_AWARE} | {N} | +13.1 [" in pooled2 and pooled2.endswith("| † |")
    single = next(x for x in lines if x.startswith("| `env2/pc_dqn__short` |"))
    assert f"| `env2/cig_rl__short` | {T.MCNEMAR} | {N} | +1.2 [" in single
    assert single.endswith("| 5 / 0 | 0.062 |  |")
    readme = T.build(root, T.load_paper(PAPER))["README.md"]
    assert "seed-aware paired test" in readme and "exact McNemar test" in readme


def test_paired_pooled_comparison_aligns_scenario_ids():
    ids = np.arange(10)
    a = [np.r_[np.ones(5, bool), np.zeros(5, bool)]]
    b = [np.zeros(10, bool), np.zeros(10, bool)]
    shuffled = np.random.default_rng(0).permutation(10)
    c = M.paired_pooled_comparison([ids[shuffled]], [a[0][shuffled]], [ids, ids[:8]], [b[0], b[1][:8]], n_boot=200)
    assert c.n_shared == 8 and c.sr_a == pytest.approx(5 / 8) and c.sr_b == 0.0  # ids 0-7, in any order
    assert c.sr_diff.value == pytest.approx(5 / 8) and c.excludes_zero
    with pytest.raises(ValueError, match="duplicate scenario ids"):
        M.paired_pooled_comparison([np.zeros(3)], [np.ones(3, bool)], [ids], [b[0]])
    none = M.paired_pooled_comparison([ids], [a[0]], [ids + 100], [b[0]])
    assert none.n_shared == 0 and not none.excludes_zero
