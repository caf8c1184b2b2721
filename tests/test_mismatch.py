"""Model mismatch (ste_bench/sim/mismatch.py): the filter's plume against the truth, and a meandering wind."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from ste_bench.envs import MODEL_FIELDS, env_from_toml_text, load_env
from ste_bench.envs.overrides import apply_env_overrides
from ste_bench.registry import make_planner
from ste_bench.runner.episode import TIMING_COLUMNS, make_task, run_episode
from ste_bench.sim import mismatch as M
from ste_bench.sim.plume import PlumeParams
from ste_bench.sim.scenario import frozen_eval_scenarios, sample_scenarios

ROOT = Path(__file__).resolve().parents[1]
ENV1 = load_env("env1")
SCENARIOS = sample_scenarios(ENV1, 40, seed=3)


def _rows_equal(a: dict, b: dict) -> bool:
    return all(a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
               for k in a if k not in TIMING_COLUMNS)


def test_defaults_leave_the_env_and_its_fingerprint_as_they_were():
    d = ENV1.to_dict()
    assert not set(MODEL_FIELDS) & set(d)
    assert not ENV1.has_mismatch
    # The committed Infotaxis folder was made before the mismatch fields existed: the same fingerprint.
    manifest = json.loads((ROOT / "results" / "env1" / "infotaxis" / "manifest.json").read_text())
    assert manifest["config"]["env"]["fingerprint"] == ENV1.fingerprint()
    explicit = ENV1.replace(mismatch_D=0.0, meander_std_deg=0.0)
    assert explicit.fingerprint() == ENV1.fingerprint()
    s = SCENARIOS[0]
    assert M.assumed_plume(ENV1, s) == s.plume
    assert np.array_equal(M.TruePlume(s, ENV1).constants(7), s.plume.constants())


def test_fixed_errors_scale_the_assumed_plume_and_leave_the_truth():
    env = ENV1.replace(mismatch_D=0.5, mismatch_tau=-0.25, mismatch_V=0.1, mismatch_chi_deg=-20.0)
    s = SCENARIOS[1]
    p = M.assumed_plume(env, s)
    assert p == PlumeParams(D=s.D * 1.5, tau=s.tau * 0.75, V=s.V * 1.1, chi=s.chi - math.radians(20.0))
    assert make_task(env, s).plume == p
    assert np.array_equal(M.TruePlume(s, env).constants(3), s.plume.constants())
    assert "D +50 %" in M.describe(env) and "chi -20 deg" in M.describe(env)


def test_drawn_errors_are_the_scenarios_own_within_their_bounds():
    env = ENV1.replace(**M.LEVELS["strong"])
    errs = np.array([M.model_errors(env, s) for s in SCENARIOS])
    again = np.array([M.model_errors(env, s) for s in SCENARIOS])
    assert np.array_equal(errs, again)
    bounds = np.array([0.5, 0.5, 0.5, math.radians(30.0)])
    assert (np.abs(errs) <= bounds).all()
    assert len({tuple(e) for e in errs}) == len(SCENARIOS)  # every scenario its own draw
    # Both signs occur for each parameter over 40 scenarios (a draw, not a fixed bias).
    assert ((errs > 0).any(axis=0) & (errs < 0).any(axis=0)).all()


def test_meander_offsets_follow_their_ar1_process():
    env = ENV1.replace(meander_std_deg=20.0, meander_corr_steps=10.0)
    s = SCENARIOS[2]
    x = M.meander_offsets(env, s, 400)
    # The recursion, written out as a NumPy reference from the same normal draws.
    eps = np.random.default_rng(np.random.SeedSequence(s.episode_seed, spawn_key=(M.MEANDER_BRANCH,))
                                ).standard_normal(400)
    a, sd = math.exp(-0.1), math.radians(20.0)
    ref = np.empty(400)
    ref[0] = sd * eps[0]
    for t in range(1, 400):
        ref[t] = a * ref[t - 1] + sd * math.sqrt(1 - a * a) * eps[t]
    assert np.allclose(x, ref, rtol=0, atol=1e-15)
    # Over many scenarios: stationary std s and lag-1 correlation a (loose, seeded: deterministic).
    pooled = np.array([M.meander_offsets(env, sc, 60) for sc in sample_scenarios(ENV1, 400, seed=5)])
    assert abs(pooled[:, 0].std() / sd - 1) < 0.1 and abs(pooled[:, -1].std() / sd - 1) < 0.1
    assert abs(np.corrcoef(pooled[:, 30], pooled[:, 31])[0, 1] - a) < 0.05
    truth = M.TruePlume(s, env)
    for t in (0, 5, env.max_steps, env.max_steps + 3):
        want = dataclasses.replace(s.plume, chi=s.chi + x[min(t, env.max_steps)]).constants()
        assert np.array_equal(truth.constants(t), want)


def test_default_rows_are_unchanged_and_mismatch_rows_differ():
    planner = make_planner("infotaxis")
    s = frozen_eval_scenarios(ENV1)[3]
    base = run_episode(planner, ENV1, s)
    assert _rows_equal(base, run_episode(planner, ENV1.replace(mismatch_D=0.0), s))
    for level in ("strong", "meander"):
        row = run_episode(planner, ENV1.replace(**M.LEVELS[level]), s)
        assert not _rows_equal(base, row), level
        assert _rows_equal(row, run_episode(planner, ENV1.replace(**M.LEVELS[level]), s))  # repeatable


def test_the_toml_tables_and_env_set_take_the_model_fields():
    text = (ROOT / "ste_bench" / "envs" / "env1.toml").read_text()
    env = env_from_toml_text(text + '\n[mismatch]\nD = 0.2\ndraw = "uniform"\n[meander]\nstd_deg = 15.0\n', "t")
    assert (env.mismatch_D, env.mismatch_draw, env.meander_std_deg, env.meander_corr_steps) == \
        (0.2, "uniform", 15.0, 20.0)
    with pytest.raises(ValueError, match=r"unknown key\(s\) 'wind' in \[mismatch\]"):
        env_from_toml_text(text + "\n[mismatch]\nwind = 0.2\n", "t")
    with pytest.raises(ValueError, match=r"\[meander\] corr_steps = -1.0 must be a correlation time in steps"):
        env_from_toml_text(text + "\n[meander]\ncorr_steps = -1.0\n", "t")
    # --env-set works with the frozen set (the scenarios are the same; only the model changes).
    got = apply_env_overrides(ENV1, ["mismatch_D=0.3", "mismatch_draw=uniform"], frozen=True)
    assert (got.mismatch_D, got.mismatch_draw) == (0.3, "uniform")


@pytest.mark.parametrize("item, message", [
    ("mismatch_D=-1", r"mismatch_D=-1: must be a relative error, a finite number in \(-1, 100\]"),
    ("mismatch_D=1e308", r"mismatch_D=1e\+?308: must be a relative error, a finite number in \(-1, 100\]"),
    ("mismatch_V=1e300", r"mismatch_V=1e\+?300: must be a relative error, a finite number in \[-1, 100\]"),
    ("mismatch_tau=nan", r"mismatch_tau=nan: must be a relative error"),
    ("mismatch_chi_deg=270", r"mismatch_chi_deg=270: must be an angle error in degrees, a finite number in "
                             r"\[-180, 180\]"),
    ("mismatch_draw=gauss", r"mismatch_draw=gauss: must be one of fixed, uniform"),
    ("meander_std_deg=-5", r"meander_std_deg=-5: must be a standard deviation in degrees"),
    ("meander_corr_steps=0", r"meander_corr_steps=0: must be a correlation time in steps"),
])
def test_a_bad_model_value_is_one_line(item, message):
    with pytest.raises(ValueError, match=message):
        apply_env_overrides(ENV1, [item], frozen=True)


def test_a_uniform_draw_refuses_an_error_of_100_percent():
    with pytest.raises(ValueError, match=r"mismatch_D=1.0: must be a relative error, a finite number in \(-1, 1\) "
                                         r"\(with mismatch_draw = uniform"):
        apply_env_overrides(ENV1, ["mismatch_draw=uniform", "mismatch_D=1.0"], frozen=True)


def test_the_robustness_spec_uses_the_levels():
    spec = tomllib.loads((ROOT / "paper_tables" / "specs" / "robustness.toml").read_text())
    seen = set()
    for cell in spec["cells"]:
        level = cell["out"].rsplit("/", 1)[-1]
        assert cell["out"] == f"results/robustness/{level}"
        assert cell["env_set"] == M.LEVELS[level], cell
        seen.add(level)
    assert seen == set(M.LEVELS) - {"none"}
    assert spec["defaults"]["episodes"] >= 500


def test_level_of_reads_a_manifest_spec():
    for level, fields in M.LEVELS.items():
        assert M.level_of(ENV1.replace(**fields).to_dict()) == level
    assert M.level_of(ENV1.replace(mismatch_D=0.1).to_dict()) is None


def test_mismatch_rows_do_not_depend_on_the_worker_count(tmp_path):
    from tests.cli_harness import TINY_TOML, rows_without_timings, run_cli

    (tmp_path / "tiny.toml").write_text(TINY_TOML)
    folders = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        r = run_cli(["run", "--agent", "infotaxis", "--env", str(tmp_path / "tiny.toml"), "--seed", "4",
                     "--episodes", "6", "--workers", str(workers), "--out", str(out), "--no-progress",
                     *[f"--env-set={k}={v}" for k, v in M.LEVELS["strong"].items()],
                     "--env-set=meander_std_deg=25"], cwd=tmp_path)
        assert r.rc == 0, r.err
        assert "model mismatch: assumed plume off by D ±50 %" in r.out
        folders.append(out / "tiny" / "infotaxis")
    assert rows_without_timings(folders[0]).equals(rows_without_timings(folders[1]))
    spec = json.loads((folders[0] / "manifest.json").read_text())["config"]["env"]["spec"]
    assert spec["mismatch_D"] == 0.5 and spec["meander_std_deg"] == 25.0  # recorded in the manifest


def test_the_real_twins_carry_the_calibrated_scale():
    """real_a / real_b hold REAL_PATTERN at the scale whose committed validation SR (Infotaxis, real_a,
    seed 7) is nearest the paper's 70 % (docs/model_mismatch.md, section 3)."""
    import pandas as pd

    root = ROOT / "results" / "calibration" / "real_mismatch" / "real_a"
    folders = sorted(root.glob("infotaxis__scale_*"))
    assert len(folders) >= 5
    sr = {float(f.name.split("_")[-1]): pd.read_csv(f / "episodes.csv")["success"].mean() for f in folders}
    best = min(sr, key=lambda s: abs(sr[s] - 0.70))
    for name in ("real_a", "real_b"):
        env = load_env(name)
        assert env.version == 2
        assert env == env.replace(**M.scaled_pattern(best)), name
    with pytest.raises(ValueError, match=r"scale 2.0 must lie in \[0, 2\)"):
        M.scaled_pattern(2.0)


def test_summary_and_compare_say_a_folder_has_a_model_mismatch(capsys):
    from pathlib import Path

    from ste_bench.cli import main

    root = Path(__file__).resolve().parent.parent / "results" / "robustness" / "strong" / "env1"
    assert (root / "infotaxis").is_dir(), "the committed robustness folder"
    assert main(["summary", str(root / "infotaxis")]) == 0
    assert "model mismatch (the level 'strong'): mismatch_D = 0.5" in capsys.readouterr().out
    assert main(["compare", str(root / "infotaxis"), str(root / "infotaxis")]) == 0
    out = capsys.readouterr().out
    assert out.count("model mismatch (the level 'strong')") == 2
