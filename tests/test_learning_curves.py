"""The learning-curve figure's data: which curve.csv files it reads and how seeds are pooled."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ste_bench.report.learning_curves import find_curves, plot_learning_curves, seed_band


def _curve(root: Path, env: str, leaf: str, folder: str, srs: list[float], steps=(50_000, 100_000, 150_000)) -> None:
    d = root / "train" / env / leaf / folder
    d.mkdir(parents=True)
    pd.DataFrame({"env_steps": list(steps), "sr": srs}).to_csv(d / "curve.csv", index=False)


def test_finds_default_and_info_obs_curves_only(tmp_path):
    _curve(tmp_path, "env1", "pc_dqn", "short-seed0", [0.1, 0.2, 0.3])
    _curve(tmp_path, "env1", "pc_dqn__info_obs", "short-seed1", [0.5, 0.8, 0.9])
    _curve(tmp_path, "env1", "pc_dqn__mi_x1", "short-seed0", [0.1, 0.1, 0.1])   # another variant: not drawn
    _curve(tmp_path, "env1", "infotaxis", "short-seed0", [0.1, 0.1, 0.1])       # not a learned agent
    found = {(c.env, c.agent, c.state, c.profile, c.seed) for c in find_curves(tmp_path)}
    assert found == {("env1", "pc_dqn", "default", "short", 0), ("env1", "pc_dqn", "info_obs", "short", 1)}


def test_seed_band_is_mean_and_range_per_point(tmp_path):
    _curve(tmp_path, "env2", "agdc", "short-seed0", [0.1, 0.2, 0.3])
    _curve(tmp_path, "env2", "agdc", "short-seed1", [0.3, 0.4, 0.5])
    _curve(tmp_path, "env2", "agdc", "long-seed2", [0.2, 0.6], steps=(50_000, 1_000_000))
    band = seed_band(find_curves(tmp_path))
    first = band[band["env_steps"] == 50_000].iloc[0]
    assert abs(first["mean"] - 0.2) < 1e-12 and first["lo"] == 0.1 and first["hi"] == 0.3 and first["n"] == 3
    last = band[band["env_steps"] == 1_000_000].iloc[0]
    assert last["n"] == 1 and last["mean"] == 0.6


def test_the_figure_is_written_and_says_what_it_drew(tmp_path):
    _curve(tmp_path, "env1", "cig_rl__info_obs", "short-seed0", [0.2, 0.5, 0.7])
    paths, text = plot_learning_curves(tmp_path, tmp_path / "out" / "lc", {"env1": {"cig_rl": {"sr": 98.3}}})
    assert {p.suffix for p in paths} == {".png", ".pdf"} and all(p.stat().st_size > 0 for p in paths)
    assert "env1 cig_rl info_obs (seeds 0; to 150,000 env steps)" in text
    _, empty = plot_learning_curves(tmp_path / "none", tmp_path / "out" / "lc2")
    assert "No validation curve yet" in empty
