"""Table III's rows of the former default rewards (``tables.FORMER_DEFAULTS``): folders trained as the
variant that was the default before issue 22 (``pc_dqn mi_x1``) are pooled into their own labelled row,
never into the default's main row, and a suite without such folders shows neither the rows nor their
note."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ste_bench.report import tables as T
from ste_bench.runner.rows import HEADER_LINE, format_row

N = 200
PAPER = Path(__file__).resolve().parent.parent / "paper_tables" / "paper_numbers.toml"


def _folder(root: Path, env: str, planner: str, variant: str, seed: int, sr: float) -> None:
    """A learned planner's results folder as ``ste-bench run --checkpoint`` names it, SR exactly ``sr``."""
    label = ("short" if variant == "default" else f"{variant}-short") + (f"-seed{seed}" if seed else "")
    d = root / env / f"{planner}__{label}"
    d.mkdir(parents=True)
    success = np.zeros(N, dtype=bool)
    success[: round(sr * N)] = True
    rows = [HEADER_LINE]
    for sid, ok in enumerate(np.random.default_rng(seed).permutation(success)):
        steps = 50 if ok else 300
        rows.append(format_row({
            "planner": planner, "env": env, "env_version": 1, "variant": label, "scenario_id": sid,
            "episode_seed": 1000 + sid, "success": bool(ok), "converged": bool(ok), "error_m": 0.5 if ok else 5.0,
            "est_x": 10.0, "est_y": 20.0, "steps": steps, "distance_m": 2.0 * steps,
            "reason": "converged" if ok else "max_steps", "final_stat": 0.05 if ok else 3.0, "n_resamples": 0,
            "n_decisions": steps, "decision_time_mean_s": 1e-3, "decision_time_p95_s": 2e-3,
            "decision_time_max_s": 3e-3, "wall_time_s": 0.1,
        }))
    (d / "episodes.csv").write_text("".join(rows), encoding="utf-8")
    manifest = {
        "config": {
            "env": {"spec": {"name": env, "convergence_metric": "position_std_m", "convergence_threshold": 0.1}},
            "planner": {"name": planner, "class": f"fixture:{planner}",
                        "config": {"agent_config": {}, "variant": variant,
                                   "checkpoint": {"env": env, "profile": "short", "seed": seed}}},
            "variant": label, "scenarios": {"kind": "frozen"}, "schema": 1,
        },
        "runs": [{"status": "complete", "git_commit": "0" * 40, "n_requested": N, "n_new": N}],
    }
    (d / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n", encoding="utf-8")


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
