"""The paper's figures (report/figures.py), the training-curve seed spread and `ste-bench plot-episode`."""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ste_bench.cli import main
from ste_bench.report import figures as F
from ste_bench.report import training_curves as tc
from tests.cli_harness import TINY_TOML, run_cli

COLS = ("episode,env_steps,grad_steps,wall_s,scenario_id,return_e,length,success,reason,error_m,r_a_mean,"
        "fwd_loss,inv_loss,ent_coef")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: A training-free planner for Fig. 1b's first panel, so the tests need no Infotaxis JIT compile.
#: The middle one is a fictitious name, never registered: its panel says "not implemented".
FAST_FIG1B = (("Head-to-estimate", "head_to_estimate"), ("Not-a-planner", "not_a_planner_yet"), ("CIG-RL", "cig_rl"))


def _train_folder(root: Path, env: str, agent: str, name: str, n: int = 40, offset: float = 0.0,
                  sigma: float = 0.4, beta: float = 0.25) -> Path:
    d = root / "train" / env / agent / name
    d.mkdir(parents=True)
    rng = np.random.default_rng(len(str(d)))
    lines = [COLS]
    for i in range(n):
        r_a = "nan" if i < 5 or "wo_curiosity" in agent else f"{0.5 / (i + 1) + offset:.6g}"
        lines.append(f"{i + 1},{300 * (i + 1)},{300 * i},1.0,{i},-10,300,{int(rng.random() < i / n)},max_steps,3.0,"
                     f"{r_a},{r_a},0.3,1")
    (d / "train_log.csv").write_text("\n".join(lines) + "\n")
    (d / "manifest.json").write_text(json.dumps({"env": {"name": env, "spec": {"sigma_env": sigma, "beta": beta}}}))
    return d


@pytest.fixture()
def tiny_results(tmp_path):
    """results/train with two cig_rl seeds on env1, one on env2, and an ablation without curiosity."""
    root = tmp_path / "results"
    _train_folder(root, "env1", "cig_rl", "short-seed0")
    _train_folder(root, "env1", "cig_rl", "short-seed1", n=50, offset=0.01)
    _train_folder(root, "env1", "cig_rl__wo_curiosity", "short-seed0")
    _train_folder(root, "env2", "cig_rl", "short-seed0", sigma=0.5, beta=0.4)
    (root / "train" / "env2" / "cig_rl" / "not-a-run").mkdir()  # skipped: not <profile>-seed<S>
    return root


def _is_png(p: Path) -> bool:
    return p.is_file() and p.read_bytes()[:8] == PNG_MAGIC and p.stat().st_size > 5_000


def _is_pdf(p: Path) -> bool:
    return p.is_file() and p.read_bytes()[:5] == b"%PDF-"


# ----------------------------------------------------------------------------- training curves


def test_find_training_runs_and_seed_band(tiny_results):
    runs = tc.find_training_runs(tiny_results / "train")
    assert [(r.env, r.agent, r.profile, r.seed) for r in runs] == [
        ("env1", "cig_rl", "short", 0), ("env1", "cig_rl", "short", 1), ("env1", "cig_rl__wo_curiosity", "short", 0),
        ("env2", "cig_rl", "short", 0)]
    assert runs[2].base_agent == "cig_rl" and runs[3].sigma_env == 0.5 and runs[3].beta == 0.4
    band = tc.seed_band([runs[0].log, runs[1].log], "success_rate", window=5, n_points=50)
    assert band["env_steps"].iloc[0] == 300 and band["env_steps"].iloc[-1] == 40 * 300  # the shared range
    assert (band["lo"] <= band["mean"] + 1e-12).all() and (band["mean"] <= band["hi"] + 1e-12).all()
    one = tc.seed_band([runs[0].log], "r_a", window=1)
    assert one["env_steps"].iloc[0] == 6 * 300  # r_a is NaN before learning starts
    np.testing.assert_array_equal(one["lo"], one["hi"])


def test_seed_band_of_identical_seeds_has_no_spread():
    log = pd.DataFrame({"episode": [1, 2, 3], "env_steps": [10, 20, 30], "success": [0, 1, 1],
                        "return_e": [0.0, 1.0, 2.0], "r_a_mean": [0.3, 0.2, 0.1], "length": [10, 10, 10]})
    band = tc.seed_band([log, log.copy()], "success_rate", window=2, n_points=3)
    np.testing.assert_allclose(band["mean"], [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(band["lo"], band["hi"])
    assert tc.seed_band([], "r_a").empty


# ----------------------------------------------------------------------------- the figures


def test_training_figures_on_a_tiny_fixture(tiny_results, tmp_path):
    out = tmp_path / "figs"
    lines = F.make_figures(tiny_results, out, only=["fig5", "fig7"])
    assert len(lines) == 2
    for stem in ("fig5_training_success", "fig7_auxiliary_reward"):
        assert _is_png(out / f"{stem}.png") and _is_pdf(out / f"{stem}.pdf")
    assert "seeds 0, 1" in lines[0] and "cig_rl__wo_curiosity" in lines[0]
    assert "cig_rl__wo_curiosity" not in lines[1]  # no auxiliary reward without curiosity
    assert not (out / F.INDEX_NAME).exists()  # the index is written only with every figure


def test_training_figures_leave_out_the_study_screens(tiny_results, tmp_path):
    _train_folder(tiny_results, "env1", "cig_rl__imitate1", "screen-seed0")
    lines = F.make_figures(tiny_results, tmp_path / "figs", only=["fig5", "fig7"])
    assert all("cig_rl__imitate1" not in line and "cig_rl_study_training_sr" in line for line in lines)
    assert "cig_rl__wo_curiosity" in lines[0]


@pytest.mark.slow
def test_figures_are_byte_identical_when_regenerated(tiny_results, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    F.make_figures(tiny_results, a, only=["fig5"])
    F.make_figures(tiny_results, b, only=["fig5"])
    for name in ("fig5_training_success.png", "fig5_training_success.pdf"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    assert b"CreationDate" not in (a / "fig5_training_success.pdf").read_bytes()


def test_reading_map_is_the_plume_plus_the_sensor_noise():
    xe, ye, z = F.reading_map(0.4, 0.25, cell=2.0)
    assert xe.shape == (31,) and ye.shape == (31,) and z.shape == (30, 30)
    xe2, ye2, z_quiet = F.reading_map(1e-9, 0.0, cell=2.0)  # noise-free: the plume itself
    j, i = np.unravel_index(np.argmax(z_quiet), z_quiet.shape)
    assert abs((xe[i] + xe[i + 1]) / 2 - F.FIG4_SOURCE[0]) <= 1 and abs((ye[j] + ye[j + 1]) / 2 - F.FIG4_SOURCE[1]) <= 1
    assert z_quiet.min() >= 0 and np.std(z - z_quiet) > 0.3  # environmental noise of sigma 0.4 (+ beta C)
    np.testing.assert_array_equal(F.reading_map(0.4, 0.25, cell=2.0)[2], z)  # fixed seed


@pytest.mark.slow
def test_every_figure_and_the_index(tiny_results, tmp_path, monkeypatch):
    """All six figures from a results folder with no checkpoint: the episode figures say what is missing."""
    monkeypatch.setattr(F, "FIG1B_PLANNERS", FAST_FIG1B)
    out = tmp_path / "figs"
    lines = F.make_figures(tiny_results, out)
    names = sorted(p.name for p in out.iterdir())
    for stem in ("fig1b_real_a_trajectories", "fig4_reading_maps", "fig5_training_success",
                 "fig6_cig_rl_episode_env2", "fig7_auxiliary_reward", "robustness_sr", "learning_curves"):
        assert f"{stem}.png" in names and f"{stem}.pdf" in names and _is_png(out / f"{stem}.png")
        assert (out / f"{stem}.png").stat().st_size < 400_000
    index = " ".join((out / F.INDEX_NAME).read_text().split())
    assert "Not-a-planner: not implemented" in index
    assert "CIG-RL: no checkpoint at results/train/real_a/cig_rl/" in index
    assert "MISSING: no checkpoint" in index  # fig6 without the env2 checkpoint
    assert "Head-to-estimate:" in index and len(lines) == 7
    assert "No validation curve yet" in index  # the learning curves of a results root without curve.csv
    assert "No results under a mismatch level yet" in index


@pytest.mark.slow
def test_fig1b_draws_a_learned_planner_once_its_checkpoint_exists(tiny_results, tmp_path, tmp_path_factory,
                                                                  monkeypatch):
    from tests.drl.smoke import smoke_checkpoint

    ckpt = smoke_checkpoint(tmp_path_factory, "cig_rl")
    dest = tiny_results / "train" / "real_a" / "cig_rl" / "smoke-seed0"
    shutil.copytree(ckpt, dest)
    assert F.find_checkpoint(tiny_results, "real_a", "cig_rl") == dest
    monkeypatch.setattr(F, "FIG1B_PLANNERS", FAST_FIG1B)
    fig = F.fig1b_real_a_trajectories(tiny_results, tmp_path / "figs")
    assert "CIG-RL (" in fig.caption and "smoke-seed0" in fig.caption and "CIG-RL: no checkpoint" not in fig.caption
    assert _is_png(fig.paths[0])


def test_find_checkpoint_prefers_the_most_trained_profile(tmp_path):
    base = tmp_path / "train" / "real_a" / "cig_rl"
    for name in ("smoke-seed0", "short-seed0", "paper-seed1"):
        (base / name).mkdir(parents=True)
        (base / name / "model.zip").write_bytes(b"x")
    assert F.find_checkpoint(tmp_path, "real_a", "cig_rl") == base / "short-seed0"
    (base / "paper-seed0").mkdir()  # no model.zip: not a checkpoint
    assert F.find_checkpoint(tmp_path, "real_a", "cig_rl") == base / "short-seed0"
    assert F.find_checkpoint(tmp_path, "real_a", "not_a_planner_yet") is None


def test_make_figures_refuses_bad_input(tmp_path):
    with pytest.raises(ValueError, match="unknown figure 'fig9'"):
        F.make_figures(tmp_path, tmp_path / "o", only=["fig9"])
    with pytest.raises(ValueError, match="does not exist"):
        F.make_figures(tmp_path / "none", tmp_path / "o")


# ----------------------------------------------------------------------------- plot-episode


def test_plot_episode_through_the_cli_on_a_tiny_env(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY_TOML)
    r = run_cli(["plot-episode", "--agent", "head_to_estimate", "--env", "tiny.toml", "--seed", "3",
                 "--scenario", "2"], cwd=tmp_path)
    assert r.rc == 0, r.err
    out = tmp_path / "episode_head_to_estimate_tiny_2.png"
    assert _is_png(out) and str(out.name) in r.out and "scenario 2" in r.out


def test_plot_episode_in_process_pdf_frozen_set_and_a_module_path(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["plot-episode", "--agent", "tests.planners_for_tests:Circler", "--env", "env1", "--scenario", "5",
                 "--env-set", "n_particles=150", "--env-set", "max_steps=12", "--snapshots", "3",
                 "--out", "sub/ep.pdf"]) == 0
    assert _is_pdf(tmp_path / "sub" / "ep.pdf")
    assert "circler on env1, scenario 5" in capsys.readouterr().out


@pytest.mark.parametrize("args, needle", [
    (["--agent", "random_heading", "--env", "env1", "--scenario", "1000"], "valid ids are 0..999"),
    (["--agent", "random_heading", "--env", "env1", "--scenario", "-1"], "valid ids are 0..999"),
    (["--agent", "random_heading", "--env", "env1", "--scenario", "0", "--out", "x.txt"], "must end in .png or .pdf"),
    (["--agent", "random_heading", "--env", "env1", "--scenario", "0", "--snapshots", "0"], "--snapshots 0"),
    (["--agent", "random_heading", "--env", "tiny.toml", "--scenario", "0"], "no frozen eval set"),
    (["--agent", "random_heading", "--env", "tiny.toml", "--seed", "1", "--scenario", "-2"], "must be >= 0"),
    (["--agent", "cig_rl", "--env", "env1", "--scenario", "0"], "learned planner: pass --checkpoint"),
    (["--agent", "nope", "--env", "env1", "--scenario", "0"], "unknown planner 'nope'"),
    (["--agent", "random_heading", "--env", "env1", "--scenario", "0", "--checkpoint", "missing"], "does not exist"),
    (["--agent", "random_heading", "--env", "env1", "--scenario", "0", "--allow-other-env"], "only applies"),
    (["--agent", "random_heading", "--env", "env1", "--scenario", "x"], "invalid int value"),
])
def test_plot_episode_bad_input_is_one_line(tmp_path, capsys, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY_TOML)
    assert main(["plot-episode", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ste-bench: error: ") and needle in err[0], err
    assert not list(tmp_path.glob("*.png"))


def test_figures_command_bad_input_is_one_line(tmp_path, capsys):
    assert main(["figures", "--results", str(tmp_path), "--only", "fig9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown figure 'fig9'" in err[0]


def test_the_robustness_figure_draws_each_folder_with_mismatch_rows(tmp_path):
    """On the tables' fixture: a line for each folder with results at a mismatch level, named in the caption."""
    fixture = Path(__file__).resolve().parent / "fixtures" / "tables_results"
    fig = F.fig_robustness(fixture, tmp_path)
    assert _is_png(tmp_path / "robustness_sr.png") and (tmp_path / "robustness_sr.pdf").is_file()
    assert "Drawn: infotaxis, random_heading." in fig.caption  # entrotaxis's folder is another level's


def test_a_figure_that_fails_to_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    from ste_bench.report import _mpl

    out = tmp_path / "fig.png"
    out.write_bytes(b"the old figure")
    plt = _mpl.pyplot()
    fig = plt.figure()

    def full_disk(path, **kwargs):
        open(path, "wb").write(b"half a fig")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(fig, "savefig", full_disk)
    with pytest.raises(OSError, match="No space left on device"):
        _mpl.save(fig, out)
    assert out.read_bytes() == b"the old figure" and [p.name for p in tmp_path.iterdir()] == ["fig.png"]


# ----------------------------------------------------------------------------- committed figures

COMMITTED_FIGURES = Path(__file__).resolve().parents[1] / "paper_tables" / "figures"
#: Figures drawn from episodes run when the figure is made (a learned model's trajectory): bit-identical
#: on one kind of CPU only, like every committed row (``provenance.cpu_kind``).
RUN_NOW = ("fig1b_real_a_trajectories", "fig6_cig_rl_episode_env2")


def test_every_committed_figure_has_its_data_beside_it():
    stems = {p.name.removesuffix(".png") for p in COMMITTED_FIGURES.glob("*.png")}
    assert len(stems) >= 7
    assert stems == {p.name.removesuffix(".data.json") for p in COMMITTED_FIGURES.glob("*.data.json")}


@pytest.mark.slow
def test_each_committed_figure_draws_the_committed_results(tmp_path):
    """`make figures` on the committed results gives each committed figure's data (not its bytes, which
    follow matplotlib's version): a figure that lags its rows fails here."""
    from ste_bench.provenance import cpu_kind

    root = Path(__file__).resolve().parents[1]
    F.make_figures(root / "results", tmp_path)
    made_on = json.loads((root / "results" / "env2" / "cig_rl__short" / "manifest.json").read_text())["runs"][-1]
    same_cpu = made_on["versions"].get("cpu") == cpu_kind()
    checked = []
    for committed in sorted(COMMITTED_FIGURES.glob("*.data.json")):
        stem = committed.name.removesuffix(".data.json")
        if stem in RUN_NOW and not same_cpu:
            continue
        fresh = json.loads((tmp_path / committed.name).read_text())
        assert fresh == json.loads(committed.read_text()), f"{stem} lags the committed results: run make figures"
        checked.append(stem)
    assert len(checked) >= 5, checked
