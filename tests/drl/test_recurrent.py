"""The recurrent DDPG pieces (ste_bench.agents.mvg_rddpg.recurrent), each on its own: the sequence replay
buffer never crosses an episode boundary, the GRU actor's step-by-step use equals its sequence use, the
rollout resets the hidden state at each episode and stores the one it acted with, the learner moves the
networks on masked windows, and a model saves and loads with its optimisers and generator."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from ste_bench.agents.mvg_rddpg.recurrent import (
    GRUActor,
    GRUCritic,
    RecurrentDDPG,
    SequenceReplayBuffer,
    masked_mean,
    wrap_unit,
)

OBS = spaces.Box(0.0, 1.0, (3,), np.float32)
ACT = spaces.Box(-1.0, 1.0, (1,), np.float32)
TINY = {"net_arch": [8], "gru_hidden": 4}


def _close(a: th.Tensor, b: th.Tensor) -> None:
    np.testing.assert_allclose(a.detach().numpy(), b.detach().numpy(), rtol=1e-6, atol=1e-7)


def _fill(buf: SequenceReplayBuffer, lengths, timeout_last=()):
    """Episodes of the given lengths; obs = (global step, episode, step in episode) / 1000, h_in = step."""
    g = 0
    for e, n in enumerate(lengths):
        for k in range(n):
            done = k == n - 1
            obs = np.array([[g, e, k]], np.float32) / 1000
            buf.pending_hidden = (np.full((1, buf.hidden_size), g, np.float32),
                                  np.full((1, buf.hidden_size), g + 1, np.float32))
            info = {"TimeLimit.truncated": bool(done and e in timeout_last)}
            buf.add(obs, obs + 0.0005, np.array([[0.0]]), np.array([1.0]), np.array([done]), [info])
            g += 1
    return g


def test_windows_never_cross_an_episode_boundary_also_after_the_ring_wraps():
    buf = SequenceReplayBuffer(40, OBS, ACT, device="cpu", hidden_size=2)
    total = _fill(buf, [7, 3, 12, 1, 9, 15, 6], timeout_last={4})  # 53 steps: the ring has wrapped
    assert buf.full and total == 53
    b = buf.sample_sequences(400, 5, np.random.default_rng(0))
    obs, mask = b.observations.numpy() * 1000, b.mask.numpy()[..., 0]
    assert obs.shape == (400, 5, 3) and b.hidden_in.shape == (1, 400, 2)
    assert (mask[:, 0] == 1).all() and (np.diff(mask, axis=1) <= 0).all(), "the mask is a prefix of ones"
    n_cut = 0
    for w in range(400):
        kept = obs[w, mask[w] == 1]
        g, ep, k = kept[:, 0].round(), kept[:, 1].round(), kept[:, 2].round()
        assert (ep == ep[0]).all(), "one episode per window"
        assert (np.diff(g) == 1).all() and (np.diff(k) == 1).all(), "consecutive steps of that episode"
        assert g[-1] <= total - 1 and g[0] >= total - 40, "only steps still in the buffer"
        cut = int(mask[w].sum())
        if cut < 5:  # a cut window ends at its episode's last step, or at the newest step
            lengths = [7, 3, 12, 1, 9, 15, 6]
            assert k[-1] == lengths[int(ep[0])] - 1 or g[-1] == total - 1
            n_cut += 1
        assert b.hidden_in[0, w, 0] == g[0] and b.hidden_out[0, w, 0] == g[0] + 1, "the start's stored state"
    assert 0 < n_cut < 400, f"both cut and full windows are checked ({n_cut} of 400 cut)"
    # Terminal = done and not a timeout: episode 4 ended by its step limit, episode 2 terminated.
    term = b.terminals.numpy()[..., 0]
    timeout = (obs[..., 1].round() == 4) & (obs[..., 2].round() == 8) & (mask == 1)
    assert timeout.any() and (term[timeout] == 0).all()
    ended = (obs[..., 1].round() == 2) & (obs[..., 2].round() == 11) & (mask == 1)
    assert ended.any() and (term[ended] == 1).all() and term[mask == 1].sum() < (mask == 1).sum()


def test_a_restarted_rollout_starts_a_new_episode_in_the_buffer():
    buf = SequenceReplayBuffer(20, OBS, ACT, device="cpu", hidden_size=1)
    def add(g):
        buf.add(np.full((1, 3), g, np.float32), np.zeros((1, 3)), np.zeros((1, 1)), np.zeros(1), np.array([False]),
                [{}])

    for g in range(3):  # an episode interrupted after 3 steps (no done) ...
        add(g)
    buf.end_episodes()  # ... and the rollout restarted (a resume)
    for g in range(3, 6):
        add(g)
    b = buf.sample_sequences(200, 6, np.random.default_rng(1))
    obs, mask = b.observations.numpy()[..., 0], b.mask.numpy()[..., 0]
    for w in range(200):
        kept = obs[w, mask[w] == 1]
        assert (kept < 3).all() or (kept >= 3).all()
    with pytest.raises(ValueError, match="empty"):
        SequenceReplayBuffer(5, OBS, ACT, device="cpu").sample_sequences(2, 1, np.random.default_rng(0))


def test_the_actor_stepped_with_its_carried_state_equals_its_sequence_run():
    th.manual_seed(0)
    actor = GRUActor(3, 1, net_arch=(8,), gru_hidden=4, final_layer_init=0.5)
    seq = th.rand(2, 6, 3)
    whole, h_end = actor(seq)
    h, steps = None, []
    for t in range(6):
        a, h = actor.step(seq[:, t], h)
        steps.append(a)
    _close(th.stack(steps, 1), whole)
    _close(h, h_end)
    fresh, _ = actor.step(seq[:, 3], None)
    assert not th.allclose(fresh, whole[:, 3]), "the hidden state carries the past steps"
    assert (whole.abs() <= 1).all()
    q, hq = GRUCritic(3, 1, net_arch=(8,), gru_hidden=4)(seq, whole, h_end)
    assert q.shape == (2, 6, 1) and hq.shape == (1, 2, 4)
    flat = GRUActor(3, 1, net_arch=(8,), gru_hidden=4, recurrent=False, final_layer_init=0.5)
    a1, _ = flat.step(seq[:, 3], None)
    a2, _ = flat.step(seq[:, 3], th.ones(1, 2, 4))
    _close(a1, a2)  # without the GRU there is no memory


class _Walk(gym.Env):
    """Episodes of 5 steps (terminated), observation = (step / 5, action, 0.5)."""

    observation_space, action_space = OBS, ACT

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.k = 0
        return np.array([0.0, 0.5, 0.5], np.float32), {}

    def step(self, action):
        self.k += 1
        obs = np.array([self.k / 5, (float(action[0]) + 1) / 2, 0.5], np.float32)
        return obs, float(action[0]), self.k >= 5, False, {}


def _model(**kwargs) -> RecurrentDDPG:
    args = {"buffer_size": 200, "learning_starts": 10, "batch_size": 8, "policy_kwargs": TINY, "seed": 3,
            "learning_rate": 1e-2, "actor_learning_rate": 1e-2, "tau": 0.1, **kwargs}
    return RecurrentDDPG("GRUPolicy", DummyVecEnv([_Walk]), **args)


def test_the_rollout_resets_the_hidden_state_each_episode_and_stores_the_one_it_acted_with():
    model = _model(seq_len=3)
    before = [p.detach().clone() for p in model.actor.parameters()]
    model.learn(23)
    buf = model.replay_buffer
    n = buf.pos
    k = np.rint(buf.observations[:n, 0, 0] * 5).astype(int)  # step in episode of each stored step
    h_in, h_out = buf.hidden_in[:n, 0], buf.hidden_out[:n, 0]
    assert (h_in[k == 0] == 0).all(), "every episode starts from h = 0"
    assert (np.abs(h_in[k > 0]).sum(axis=1) > 0).all()
    within = k[1:] > 0
    np.testing.assert_array_equal(h_in[1:][within], h_out[:-1][within])  # h_in(t+1) = h_out(t)
    assert (buf.episode_ids[:n, 0] == np.repeat(np.arange(1, 6), 5)[:n]).all(), "one id per episode"
    assert model._n_updates == 23 - 10
    assert any(not th.equal(a, b) for a, b in zip(before, model.actor.parameters(), strict=True))
    assert np.isfinite(model.pop_loss_stats()["critic"])


def test_exploration_noise_decays_linearly_and_wraps_into_the_unit_interval():
    model = _model(exploration_fraction=0.5, exploration_initial_std=2.0)
    model._total_timesteps = 100
    for k, std in ((0, 2.0), (25, 1.0), (50, 0.0), (90, 0.0)):
        model.num_timesteps = k
        assert model.exploration_std() == pytest.approx(std)
    np.testing.assert_array_equal(wrap_unit(np.array([-1.0, 0.3, 1.0])), [-1.0, 0.3, 1.0])
    np.testing.assert_allclose(wrap_unit(np.array([1.5, -1.25, 3.2])), [-0.5, 0.75, -0.8])
    assert masked_mean(th.tensor([1.0, 5.0]), th.tensor([1.0, 0.0])) == 1.0


def test_a_model_saves_and_loads_with_its_networks_optimisers_buffer_and_generator(tmp_path):
    model = _model()
    model.learn(15)
    model.save(tmp_path / "m.zip")
    model.save_replay_buffer(tmp_path / "b.pkl")
    loaded = RecurrentDDPG.load(tmp_path / "m.zip", device="cpu")
    loaded.load_replay_buffer(tmp_path / "b.pkl")
    for a, b in zip(model.policy.state_dict().values(), loaded.policy.state_dict().values(), strict=True):
        assert th.equal(a, b)
    assert loaded.critic.optimizer.state_dict()["state"].keys() == model.critic.optimizer.state_dict()["state"].keys()
    assert loaded._rng.bit_generator.state == model._rng.bit_generator.state
    np.testing.assert_array_equal(loaded.replay_buffer.hidden_in, model.replay_buffer.hidden_in)
    assert loaded.seq_len == 1 and loaded.policy.actor.hidden_size == 4
    x = th.rand(1, 3)
    _close(loaded.actor.step(x)[0], model.actor.step(x)[0])
