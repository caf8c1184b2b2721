"""GMM IG-RL (ste_bench.agents.gmm_ig_rl): its reward in the training env (the realised GMM information
gain minus the unweighted distance), the (x, y) GMM encoder, and a smoke training that is saved,
loaded through ``checkpoint=``, acts, passes the planner contract and runs from the CLI with the
decision times in its rows; an unknown variant, another agent's or env's checkpoint and a corrupt one
are refused in one line, with nothing written or overwritten."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.encoders import GMMBeliefEncoder, MeanStdEncoder, fit_belief_gmm
from ste_bench.agents.common.env import STEEnv
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.rewards import RewardConfig, distance_term, gmm_information_gain
from ste_bench.agents.gmm_ig_rl import GMMIGRL, GMMIGRLConfig
from ste_bench.agents.pc_dqn import PCDQN
from ste_bench.belief.view import BeliefView
from ste_bench.cli import main
from ste_bench.envs import load_env
from ste_bench.runner import records
from ste_bench.runner.episode import make_task
from ste_bench.sim.scenario import frozen_eval_scenarios

from .helpers import assert_contract_and_round_trip
from .smoke import smoke_checkpoint

ENV = load_env("env1")
SMALL = ENV.replace(n_particles=300, max_steps=30)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    return smoke_checkpoint(tmp_path_factory, "gmm_ig_rl")  # shared with test_planner_contract


@pytest.mark.parametrize("variant, weight", [("default", 10.0), ("ig_x1", 1.0)])
def test_the_step_reward_is_the_encoders_gmm_gain_weighted_minus_the_unweighted_distance(variant, weight):
    planner = GMMIGRL(variant=variant)
    env = planner.make_env(SMALL, seed=0)
    assert env.reward_cfg == RewardConfig(information_kind="gmm_ig", variance_adaptive=False,
                                          information_weight=weight)
    assert env.observation_space.shape == (26,) and env.action_space.n == 8
    env.reset()
    for k in range(6):
        before = env.encoder.last_fit
        _, reward, terminated, truncated, info = env.step(np.int64(k % 8))
        assert not (terminated or truncated or info["refused_move"])
        ig = gmm_information_gain(before, env.encoder.last_fit)
        d = distance_term((env.x, env.y), env.belief.estimate, env.task)
        assert info["mi"] == ig and info["distance"] == d
        # the distance at weight 1: no 1 / sqrt(tr Cov) (CIG-RL Sec. IV-C: "Unlike [16]"); the gain at 10
        # by default (the audit's aligned reading), at 1 in the former default ig_x1
        assert reward == weight * ig - d
    # The variance-adaptive weight is an option; a gmm_ig reward on a non-GMM encoder is refused.
    assert GMMIGRL(variant="variance_adaptive").reward_config().variance_adaptive is True
    with pytest.raises(ValueError, match="needs the 'gmm' encoder"):
        STEEnv(SMALL, MeanStdEncoder(), RewardConfig(information_kind="gmm_ig"))


def _belief(rng, n=600) -> BeliefView:
    xy = np.vstack([np.array([15.0, 40.0]) + 2.0 * rng.standard_normal((n // 2, 2)),
                    np.array([45.0, 20.0]) + 4.0 * rng.standard_normal((n // 2, 2))])
    q = rng.uniform(0.0, 5000.0, n)
    w = rng.uniform(0.5, 1.5, n)
    return BeliefView(xy[:, 0], xy[:, 1], q, w / w.sum(), np.array([60.0, 60.0, 5000.0]))


def test_the_xy_gmm_leaves_q_out_and_feeds_five_values_per_component():
    rng = np.random.default_rng(0)
    b = _belief(rng)
    enc = GMMBeliefEncoder(dims="xy")
    enc.reset(make_task(ENV, frozen_eval_scenarios(ENV)[0]))
    obs = enc.encode(b, (30.0, 6.0))
    assert enc.belief_dim == 17 and obs.shape == (19,)
    fit = enc.last_fit
    assert (fit.means[:, 2] == 0).all() and (fit.covs[:, 2, 2] == 1e-6).all() and (fit.covs[:, 2, :2] == 0).all()
    # The (x, y) block is the fit of the same particles with q made constant (q carries no information).
    flat = BeliefView(b.x, b.y, np.full(b.x.shape, 2500.0), b.weights, np.array([60.0, 60.0, 5000.0]))
    ref = fit_belief_gmm(flat, 3, enc._scales, enc._offsets, "xyq")
    np.testing.assert_allclose(fit.means[:, :2], ref.means[:, :2], atol=1e-9)
    np.testing.assert_allclose(fit.covs[:, :2, :2], ref.covs[:, :2, :2], atol=1e-9)
    heavy = obs[:5]  # mean x, mean y, std x, std y, weight of the heaviest component
    np.testing.assert_allclose(heavy[[0, 1, 4]], [fit.means[0, 0], fit.means[0, 1], fit.weights[0]], rtol=1e-6)
    np.testing.assert_allclose(heavy[2:4], np.sqrt(np.diag(fit.covs[0])[:2]), rtol=1e-6)
    np.testing.assert_allclose(obs[15:17], [b.mean[0] / 60, b.mean[1] / 60], rtol=1e-6)
    assert GMMIGRL(variant="gmm_xy").make_encoder().dim == 19
    with pytest.raises(ValueError, match="dims='xz'"):
        GMMBeliefEncoder(dims="xz")


def test_variants_are_data():
    assert GMMIGRL.variant_config("default") == GMMIGRLConfig()
    assert GMMIGRL.variant_config("mi").reward == RewardConfig(variance_adaptive=False)  # Eq. 16's MI
    assert GMMIGRL.variant_config("info_only").reward.distance is False
    cfg = GMMIGRL.variant_config("headings_16+components_2+ig_x2+variance_adaptive")
    assert (cfg.n_headings, cfg.gmm_components, cfg.reward.information_weight) == (16, 2, 2.0)
    assert cfg.reward.variance_adaptive is True and cfg.reward.information_kind == "gmm_ig"
    with pytest.raises(ValueError, match="needs encoder='gmm'"):
        GMMIGRLConfig(encoder="mean_std")
    assert GMMIGRLConfig(encoder="mean_std", reward=RewardConfig()).encoder == "mean_std"


def test_gmm_ig_rl_trains_saves_loads_acts_and_passes_the_contract(trained, tmp_path, capsys):
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    assert m["agent"] == "gmm_ig_rl" and m["status"] == "complete"
    assert m["env_steps"] == get_profile("smoke").total_steps
    r = m["agent_config"]["reward"]
    assert (r["information_kind"], r["variance_adaptive"], m["agent_config"]["n_headings"]) == ("gmm_ig", False, 8)
    planner = GMMIGRL(checkpoint=trained)
    from stable_baselines3 import DQN

    from ste_bench.agents.common.masking import masked_dqn_class

    assert planner.model_class is masked_dqn_class() and issubclass(planner.model_class, DQN)
    assert planner.policy.observation_space.shape == (26,)
    headings = assert_contract_and_round_trip(planner, trained, tmp_path)
    assert headings and all(math.isclose((h / (2 * math.pi / 8)) % 1, 0, abs_tol=1e-12) for h in headings)
    # `ste-bench run --checkpoint`: the rows carry the runner's decision times.
    out = tmp_path / "res"
    assert main(["run", "--agent", "gmm_ig_rl", "--env", "1", "--episodes", "1", "--checkpoint", str(trained),
                 "--out", str(out), "--no-progress", "--env-set", "max_steps=3"]) == 0
    rows = records.load_results(out / "env1" / "gmm_ig_rl__smoke")
    assert len(rows) == 1 and (rows["n_decisions"] > 0).all()
    for column in ("decision_time_mean_s", "decision_time_p95_s", "decision_time_max_s"):
        assert (rows[column] > 0).all() and np.isfinite(rows[column]).all()
    capsys.readouterr()


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


def test_bad_variants_and_checkpoints_are_one_line_and_nothing_is_written(trained, tmp_path, capsys):
    # An unknown variant (or a bad number): one line, no training folder.
    assert main(["train", "--agent", "gmm_ig_rl", "--env", "1", "--profile", "smoke", "--variant", "wide",
                 "--out", str(tmp_path / "t"), "--no-progress"]) == 2
    assert "unknown gmm_ig_rl variant 'wide'" in _one_line_error(capsys) and not (tmp_path / "t").exists()
    for variant, needle in [("headings_1", "n_headings=1"), ("ig_xabc", "needs a number"),
                            ("components_0", "gmm_components=0")]:
        with pytest.raises(ValueError, match=needle) as info:
            GMMIGRL(variant=variant)
        assert "\n" not in str(info.value) and "choose one of default, mi, variance_adaptive" in str(info.value)
    # Another agent's checkpoint, both ways.
    with pytest.raises(ckpt.CheckpointError, match="trained for agent 'gmm_ig_rl', not 'pc_dqn'") as info:
        PCDQN(checkpoint=trained)
    assert "\n" not in str(info.value)
    # A checkpoint of another env: `run --env 2` refuses it and writes no results.
    before = {p.name: p.read_bytes() for p in trained.iterdir() if p.is_file()}
    res = tmp_path / "res"
    assert main(["run", "--agent", "gmm_ig_rl", "--env", "2", "--episodes", "1", "--checkpoint", str(trained),
                 "--out", str(res), "--no-progress"]) == 2
    assert "trained on env1, not env2" in _one_line_error(capsys) and not (res / "env2").exists()
    # A corrupt checkpoint (model.zip no longer the one its manifest records): one line, no results.
    bad = tmp_path / "bad"
    bad.mkdir()
    for name, data in before.items():
        (bad / name).write_bytes(data)
    (bad / ckpt.MODEL_NAME).write_bytes(before[ckpt.MODEL_NAME][:-100])
    with pytest.raises(ckpt.CheckpointError, match="does not match its manifest") as info:
        GMMIGRL(checkpoint=bad)
    assert "\n" not in str(info.value)
    assert main(["run", "--agent", "gmm_ig_rl", "--env", "1", "--episodes", "1", "--checkpoint", str(bad),
                 "--out", str(res), "--no-progress"]) == 2
    assert "corrupt" in _one_line_error(capsys) and not (res / "env1").exists()
    # Nothing was overwritten: the checkpoints are byte for byte what they were.
    assert {p.name: p.read_bytes() for p in trained.iterdir() if p.is_file()} == before
    assert (bad / ckpt.MODEL_NAME).read_bytes() == before[ckpt.MODEL_NAME][:-100]
