"""Table III's rows of the former default rewards (``tables.FORMER_DEFAULTS``): folders trained as the
variant that was the default before the training protocol (``pc_dqn mi_x1``) are pooled into their own labelled row,
never into the default's main row, and a suite without such folders shows neither the rows nor their
note."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ste_bench.report import tables as T

from .synthetic_results import learned_folder

N = 200
PAPER = Path(__file__).resolve().parent.parent / "paper_tables" / "paper_numbers.toml"


def _folder(root: Path, env: str, planner: str, variant: str, seed: int, sr: float) -> None:
    """A learned planner's results folder with SR exactly ``sr`` over ``N`` scenarios."""
    success = np.zeros(N, dtype=bool)
    success[: round(sr * N)] = True
    learned_folder(root, env, planner, seed, np.random.default_rng(seed).permutation(success), variant=variant)


def _row(md: str, label: str) -> str:
    return next(x for x in md.splitlines() if x.startswith(f"| {label} |"))


@pytest.fixture(scope="module")
def table3(tmp_path_factory) -> str:
    root = tmp_path_factory.mktemp("former") / "results"
    for env in ("env1", "env2"):
        for seed in (0, 1):
            _folder(root, env, "pc_dqn", "default", seed, 0.60)
            _folder(root, env, "pc_dqn", "mi_x1", seed, 0.10)
    return T.build(root, T.load_paper(PAPER))["table3.md"]


def test_the_former_default_is_its_own_pooled_row(table3):
    main = _row(table3, "PC-DQN")
    former = _row(table3, "PC-DQN, I weighted 1 (`pc_dqn__mi_x1`)")
    assert "| 60.0 [" in main and "short, seeds 0-1" in main      # the default's seeds only
    assert "| 10.0 [" in former and "short, seeds 0-1" in former  # the former default's seeds, pooled
    assert T.FORMER_DEFAULTS_TITLE in table3
    assert "* `pc_dqn__mi_x1`: PC-DQN with CIG-RL's Eq. 19 as written" in table3
    # the other agents' former defaults have no folders here: neither rows nor notes
    assert "aid_rl__mi_x1" not in table3 and "gmm_ig_rl__ig_x1" not in table3


def test_a_suite_without_former_defaults_has_no_such_section(tmp_path):
    root = tmp_path / "results"
    _folder(root, "env1", "pc_dqn", "default", 0, 0.5)
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    assert T.FORMER_DEFAULTS_TITLE not in md and "mi_x1" not in md
