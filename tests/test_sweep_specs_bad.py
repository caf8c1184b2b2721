"""Sweep specs on bad input: every field checked before anything runs, one line naming the field and
the cell; a registered planner whose extra is missing is still "not available here"; an unknown profile
is refused before anything runs.

Every case runs the CLI in-process in ``tmp_path``.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from ste_bench.cli import main

from .cli_harness import snapshot

HERE = Path(__file__).resolve().parent


def _error(capsys) -> str:
    """The one stderr line of a failed command (asserted: exactly one, the error prefix, no traceback)."""
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: ") and "Traceback" not in err, err
    return lines[0]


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


def test_an_unknown_sweep_profile_is_refused_before_anything_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text("[defaults]\nenvs = ['env1']\n[[cells]]\nplanner = 'cig_rl'\n")
    before = snapshot(tmp_path)
    assert main(["sweep", "--spec", "s.toml", "--profile", "shrt"]) == 2
    assert "--profile: unknown training profile 'shrt'" in _error(capsys)
    assert snapshot(tmp_path) == before
