"""PC-DQN (ste_bench.agents.pc_dqn): its DBSCAN belief encoder, and a smoke training that is saved,
loaded through ``checkpoint=``, acts and passes the planner contract; bad variants and another agent's
checkpoint are refused in one line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ste_bench.agents.cig_rl import CIGRL
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.encoders import DBSCANEncoder, make_encoder
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.pc_dqn import PCDQN, PCDQNConfig
from ste_bench.belief.dbscan import dbscan
from ste_bench.belief.view import BeliefView
from ste_bench.envs import load_env
from ste_bench.runner.episode import make_task
from ste_bench.sim.scenario import frozen_eval_scenarios

from .helpers import assert_contract_and_round_trip
from .smoke import smoke_checkpoint

ENV = load_env("env1")  # a 60 m x 60 m area, q prior [0, 5000]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    return smoke_checkpoint(tmp_path_factory, "pc_dqn")  # shared with test_planner_contract


def _encoder(**kwargs) -> DBSCANEncoder:
    enc = DBSCANEncoder(**kwargs)
    enc.reset(make_task(ENV, frozen_eval_scenarios(ENV)[0]))
    return enc


def _belief(x, y, w=None) -> BeliefView:
    x, y = np.asarray(x, float), np.asarray(y, float)
    w = np.full(x.shape, 1.0 / x.size) if w is None else np.asarray(w, float) / np.sum(w)
    return BeliefView(x, y, np.full(x.shape, 1000.0), w, np.array([60.0, 60.0, 5000.0]))


def test_the_dbscan_encoder_layout_on_two_modes_and_a_flat_tail():
    rng = np.random.default_rng(0)
    a = np.array([15.0, 45.0]) + 0.6 * rng.standard_normal((1200, 2))   # heavy mode
    b = np.array([40.0, 20.0]) + 0.6 * rng.standard_normal((600, 2))    # light mode
    tail = rng.uniform(0.0, 60.0, (200, 2))
    xy = np.vstack([b, tail, a])  # the light mode first: features are ordered by weight, not by label
    enc = _encoder()
    assert enc.belief_dim == 14 and enc.dim == 16 and make_encoder("dbscan").dim == 16
    obs = enc.encode(_belief(xy[:, 0], xy[:, 1]), (30.0, 6.0))
    assert obs.dtype == np.float32 and obs.shape == (16,) and (obs >= 0).all() and (obs <= 1).all()
    res = enc.clusters(_belief(xy[:, 0], xy[:, 1]))
    assert res.n_clusters >= 2
    heavy, light, third = obs[0:4], obs[4:8], obs[8:12]
    np.testing.assert_allclose(heavy[:2], [15 / 60, 45 / 60], atol=0.01)
    np.testing.assert_allclose(light[:2], [40 / 60, 20 / 60], atol=0.01)
    assert heavy[3] > light[3] > third[3] and heavy[3] == pytest.approx(0.6, abs=0.02)
    spread = math.sqrt(2) * 0.6 / 60  # sqrt(var x + var y) of a mode, normalised
    assert heavy[2] == pytest.approx((math.log10(spread) + 3) / 3, abs=0.03)
    assert obs[12] == pytest.approx(res.n_clusters / 10, abs=1e-6)
    assert obs[13] == pytest.approx(float(np.mean(res.labels == -1)), abs=1e-6)  # equal weights
    np.testing.assert_allclose(obs[14:], [0.5, 0.1], atol=1e-6)  # the agent position, normalised


def test_a_flat_prior_is_noise_and_missing_clusters_are_zeros():
    rng = np.random.default_rng(1)
    xy = rng.uniform(0.0, 60.0, (2000, 2))
    obs = _encoder().encode(_belief(xy[:, 0], xy[:, 1]), (0.0, 0.0))
    assert obs[13] > 0.95  # noise share
    one = _encoder().encode(_belief(np.full(50, 30.0), np.full(50, 30.0)), (0.0, 0.0))
    np.testing.assert_allclose(one[:12], [0.5, 0.5, 0.0, 1.0] + [0.0] * 8, atol=1e-6)  # a point: spread 0
    np.testing.assert_allclose(one[12:14], [0.1, 0.0], atol=1e-6)


def test_weights_enter_as_posterior_mass():
    # The same particles: equal weights make two clusters; a down-weighted mode becomes noise.
    rng = np.random.default_rng(2)
    xy = np.vstack([np.array([15.0, 15.0]) + 0.5 * rng.standard_normal((100, 2)),
                    np.array([45.0, 45.0]) + 0.5 * rng.standard_normal((100, 2))])
    enc = _encoder(min_samples=30.0)
    assert enc.clusters(_belief(xy[:, 0], xy[:, 1])).n_clusters == 2
    w = np.r_[np.full(100, 1.0), np.full(100, 0.1)]
    res = enc.clusters(_belief(xy[:, 0], xy[:, 1], w))
    assert res.n_clusters == 1 and (res.labels[100:] == -1).all()
    ref = dbscan(np.column_stack([xy[:, 0] / 60, xy[:, 1] / 60]), 0.05, 30.0, 200 * w / w.sum())
    np.testing.assert_array_equal(res.labels, ref.labels)


def test_the_encoder_refuses_bad_settings():
    for kwargs, message in (({"n_clusters": 0}, "n_clusters=0 must be an integer >= 1"),
                            ({"eps": 0.0}, r"eps=0\.0 must be a finite number > 0"),
                            ({"eps": math.nan}, "eps=nan must be a finite number > 0"),
                            ({"min_samples": -1.0}, r"min_samples=-1\.0 must be a finite number > 0")):
        with pytest.raises(ValueError, match=message):
            DBSCANEncoder(**kwargs)


def test_pc_dqn_trains_saves_loads_acts_and_passes_the_contract(trained, tmp_path):
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    assert m["agent"] == "pc_dqn" and m["status"] == "complete" and m["env_steps"] == get_profile("smoke").total_steps
    assert m["agent_config"]["encoder"] == "dbscan" and m["agent_config"]["n_headings"] == 8
    planner = PCDQN(checkpoint=trained)
    from stable_baselines3 import DQN

    from ste_bench.agents.common.masking import masked_dqn_class

    assert planner.model_class is masked_dqn_class() and issubclass(planner.model_class, DQN)
    assert planner.policy.observation_space.shape == (16,)
    headings = assert_contract_and_round_trip(planner, trained, tmp_path)
    assert headings and all(math.isclose((h / (2 * math.pi / 8)) % 1, 0, abs_tol=1e-12) for h in headings)


def test_another_agents_checkpoint_and_bad_variants_are_refused_in_one_line(trained, tmp_path):
    with pytest.raises(ckpt.CheckpointError, match="pc_dqn") as info:
        CIGRL(checkpoint=trained)
    assert "\n" not in str(info.value)
    other = tmp_path / "other"
    other.mkdir()
    (other / ckpt.MODEL_NAME).write_bytes((trained / ckpt.MODEL_NAME).read_bytes())
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    (other / ckpt.MANIFEST_NAME).write_text(json.dumps({**m, "agent": "cig_rl"}))
    with pytest.raises(ckpt.CheckpointError, match="cig_rl") as info:
        PCDQN(checkpoint=other)
    assert "\n" not in str(info.value)
    for variant, needle in [("wide", "unknown pc_dqn variant"), ("headings_1", "n_headings=1"),
                            ("eps_abc", "needs a number"), ("eps_0", "dbscan_eps=0.0"),
                            ("min_samples_nan", "dbscan_min_samples=nan")]:
        with pytest.raises(ValueError, match=needle) as info:
            PCDQN(variant=variant)
        assert "\n" not in str(info.value) and "choose one of default, info_only, info_obs" in str(info.value)


def test_variants_are_data():
    assert PCDQN.variant_config("default") == PCDQNConfig()
    assert PCDQN.variant_config("info_only").reward.distance is False
    cfg = PCDQN.variant_config("headings_16+eps_0.08+min_samples_20")
    assert (cfg.n_headings, cfg.dbscan_eps, cfg.dbscan_min_samples) == (16, 0.08, 20.0)
    assert PCDQN(variant="headings_4").make_encoder().dim == 16
