"""Table III's learned sections: the information state (``tables.INFO_STATE``: its rows, seeds pooled,
and their paired comparisons against the default row, head_to_estimate and Infotaxis at 8 headings; none
where no such folder exists), and the `short` rows of a planner whose main row is `long`."""

from __future__ import annotations

from ste_bench.report import tables as T

from .synthetic_results import PAPER_NUMBERS, first_successes, free_folder, learned_folder

PAPER = PAPER_NUMBERS
_success = first_successes


def test_rows_pool_seeds_and_pair_against_default_floor_and_infotaxis(tmp_path):
    root = tmp_path / "results"
    for env in ("env1", "env2"):
        free_folder(root, env, "infotaxis", _success(0.95), {"n_headings": 8}, variant="h8", steps_ok=80)
        free_folder(root, env, "head_to_estimate", _success(0.6), {})
        for seed in (0, 1, 2):
            learned_folder(root, env, "pc_dqn", seed, _success(0.3))
            learned_folder(root, env, "pc_dqn", seed, _success(0.9), variant="info_obs")
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    assert T.INFO_STATE_TITLE in md
    row = next(x for x in md.splitlines() if x.startswith("| PC-DQN, information state (`pc_dqn__info_obs`)"))
    assert "| 90.0 [" in row and "short, seeds 0-2" in row
    assert "`<agent>__info_obs`: the agent's own state" in md
    pairs = md.split("## Learned planners with the information state, paired")[1].splitlines()
    line = next(x for x in pairs if x.startswith("| PC-DQN (`pc_dqn__info_obs`) | Env 1 |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[3] == "90.0" and cells[4].startswith("+60.0 [") and cells[5].startswith("+30.0 [")
    assert cells[6].startswith("-5.0 [")
    assert cells[7].startswith("seed 0: -60.0 [-60.0, -60.0]; seed 1:")  # 50 against 80 steps of 2 m
    # The info_obs folders are rows of their section, never "other trained folders" nor a main row.
    assert "| `pc_dqn__info_obs-short` |" not in md
    main = next(x for x in md.splitlines() if x.startswith("| PC-DQN |"))
    assert "| 30.0 [" in main


def test_a_suite_without_them_has_no_such_section(tmp_path):
    root = tmp_path / "results"
    learned_folder(root, "env1", "pc_dqn", 0, _success(0.3))
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    assert T.INFO_STATE_TITLE not in md and "information state" not in md


def test_a_long_main_row_keeps_the_short_rows_as_a_section_of_their_own(tmp_path):
    root = tmp_path / "results"
    for env in ("env1", "env2"):
        for seed in (0, 1, 2):
            learned_folder(root, env, "gmm_ig_rl", seed, _success(0.4))
        learned_folder(root, env, "gmm_ig_rl", 0, _success(0.6), profile="long")
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    main = next(x for x in md.splitlines() if x.startswith("| GMM IG-RL |"))
    assert "| 60.0 [" in main and "long, seed 0" in main
    short = next(x for x in md.splitlines() if x.startswith("| GMM IG-RL, `short` |"))
    assert "| 40.0 [" in short and "short, seeds 0-2" in short
    assert "the `short` rows (150,000 env steps)" in md


def test_a_snapshot_row_says_it_is_the_best_on_validation(tmp_path):
    import json

    root = tmp_path / "results"
    d = learned_folder(root, "env1", "pc_dqn", 0, _success(0.95), variant="info_obs")
    snap = d.with_name("pc_dqn__info_obs-short-step50000")
    d.rename(snap)
    learned_folder(root, "env1", "pc_dqn", 0, _success(0.9), variant="info_obs")  # the final model's row
    m = json.loads((snap / "manifest.json").read_text())
    m["config"]["variant"] = "info_obs-short-step50000"
    m["config"]["planner"]["config"]["checkpoint"].update(env_steps=50_000, snapshot=True)
    (snap / "manifest.json").write_text(json.dumps(m))
    rows = (snap / "episodes.csv").read_text().replace(",info_obs-short,", ",info_obs-short-step50000,")
    (snap / "episodes.csv").write_text(rows)
    md = T.build(root, T.load_paper(PAPER))["table3.md"]
    assert "the snapshot at 50,000 env steps (best on validation" in md
