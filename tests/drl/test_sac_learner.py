"""CuriositySAC's learner (SB3's ``SAC.train`` or its lean twin, ``lean_sac.py``): the one-pass
curiosity hook gives it the same numbers as the two-pass hook it replaced (same losses, parameters and
optimiser states after N gradient steps on the same replay contents and random draws); a checkpoint
loads without its class paths; its rollout action is SB3's ``_sample_action``'s, bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv

from ste_bench.agents.cig_rl.curiosity_config import CuriosityConfig
from ste_bench.agents.cig_rl.sac import CuriosityReplayBuffer, CuriositySAC

OBS, BELIEF, BATCH, N_STEPS = 26, 24, 256, 5
LOSSES = ("train/actor_loss", "train/critic_loss", "train/ent_coef_loss", "train/ent_coef")


class _Box(gym.Env):
    observation_space = gym.spaces.Box(0.0, 1.0, (OBS,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, seed=None, options=None):
        return np.zeros(OBS, np.float32), {}

    def step(self, action):
        return np.zeros(OBS, np.float32), 0.0, False, False, {}


def _two_pass_on_sample(model):
    """The hook as it was: r_a by a no-grad forward, then the update's own forward."""

    def on_sample(samples):
        obs, act, nxt = samples.observations, samples.actions, samples.next_observations
        r_a = model.curiosity.intrinsic_reward(obs, act, nxt)
        fwd, inv = model._curiosity_trainer.update(obs, act, nxt)
        s = model.curiosity_stats
        s["r_a"] += float(r_a.mean())
        s["fwd"] += fwd
        s["inv"] += inv
        s["batches"] += 1
        return samples._replace(rewards=samples.rewards + model.curiosity_cfg.eta * r_a)

    return on_sample


def build(seed=0, n=600, reference=False, cls=CuriositySAC, **kwargs):
    """CIG-RL's sizes (256 -> 64, batch 256, curiosity on, decoupled), a buffer of n random transitions;
    ``cls`` (a subclass of ``CuriositySAC``) with ``kwargs``, its own arguments."""
    model = cls("MlpPolicy", DummyVecEnv([_Box]), curiosity=CuriosityConfig(), belief_dim=BELIEF,
                learning_rate=3e-4, buffer_size=n, batch_size=BATCH, learning_starts=0,
                ent_coef="auto", policy_kwargs={"net_arch": [256, 64]}, seed=seed, device="cpu",
                verbose=0, **kwargs)
    model.set_logger(configure(None, [""]))
    rng = np.random.default_rng(1)
    for _ in range(n):
        model.replay_buffer.add(rng.random((1, OBS), dtype=np.float32), rng.random((1, OBS), dtype=np.float32),
                                rng.uniform(-1, 1, (1, 1)).astype(np.float32),
                                rng.normal(size=1).astype(np.float32), np.array([rng.random() < 0.05]), [{}])
    if reference:
        model.replay_buffer.on_sample = _two_pass_on_sample(model)
    return model


def _steps(model, n=N_STEPS):
    th.manual_seed(123)
    np.random.seed(5)  # ReplayBuffer.sample draws its indices from np.random
    out = []
    for _ in range(n):
        model.train(1, BATCH)
        out.append([model.logger.name_to_value[k] for k in LOSSES])
    return np.array(out)


def _state(model):
    tensors = {f"policy.{k}": v for k, v in model.policy.state_dict().items()}
    tensors |= {f"curiosity.{k}": v for k, v in model.curiosity.state_dict().items()}
    tensors["log_ent_coef"] = model.log_ent_coef.detach()
    for name, opt in (("actor", model.actor.optimizer), ("critic", model.critic.optimizer),
                      ("ent", model.ent_coef_optimizer), ("cur", model.curiosity_optimizer)):
        if opt is None:  # alpha not tuned: no optimiser of it
            continue
        for i, st in opt.state_dict()["state"].items():
            for k, v in st.items():
                tensors[f"{name}.{i}.{k}"] = v
    return tensors


def _max_rel(a, b):
    return max(float(((a[k] - b[k]).abs() / (b[k].abs() + 1e-6)).max()) for k in b)


def test_with_the_lean_step_off_the_learner_is_sb3s_sac_train(monkeypatch):
    """``lean_update = False`` hands every gradient step to SB3's own ``SAC.train`` (the lean step's
    reference; its equality with SB3's losses is tests/drl/test_lean_sac.py's)."""
    calls = []
    monkeypatch.setattr(SAC, "train", lambda self, g, b=64: calls.append((g, b)))
    model = build(n=300)
    model.lean_update = False
    model.train(2, BATCH)
    assert calls == [(2, BATCH)]


def test_the_one_pass_curiosity_hook_gives_sb3s_train_the_two_pass_numbers():
    th.set_num_threads(1)
    ref, ours = build(reference=True), build()
    losses_ref, losses_ours = _steps(ref), _steps(ours)
    loss_diff = float(np.max(np.abs(losses_ref - losses_ours) / (np.abs(losses_ref) + 1e-6)))
    sr, so = _state(ref), _state(ours)
    assert sr.keys() == so.keys()
    param_diff = _max_rel(so, sr)
    print(f"max relative difference after {N_STEPS} steps: losses {loss_diff:.3g}, parameters {param_diff:.3g}")
    assert loss_diff <= 1e-6 and param_diff <= 1e-6
    assert ref.curiosity_stats == ours.curiosity_stats
    # the parameters moved: the comparison is not between two untouched models
    assert any(float((so[k] - _state(build())[k]).abs().max()) > 0 for k in so if k.startswith("policy."))


def test_a_checkpoint_loads_without_unpickling_its_class_paths(tmp_path):
    """The file names CuriosityReplayBuffer by module path; loading takes the class from
    ``checkpoint_classes`` instead, so a file whose path no longer imports (a moved module) still loads."""
    import json
    import zipfile

    th.set_num_threads(1)
    model = build()
    _steps(model, 2)
    model.save(tmp_path / "cig.zip")
    with zipfile.ZipFile(tmp_path / "cig.zip") as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    data["replay_buffer_class"][":serialized:"] = "bm90IGEgcGlja2xl"  # base64 of "not a pickle"
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(tmp_path / "moved.zip", "w") as z:
        for name, raw in members.items():
            z.writestr(name, raw)
    loaded = CuriositySAC.load(tmp_path / "moved.zip", device="cpu", custom_objects=CuriositySAC.checkpoint_classes)
    assert loaded.replay_buffer_class is CuriosityReplayBuffer
    obs = np.random.default_rng(0).random((4, OBS), dtype=np.float32)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])


def test_rollout_actions_equal_sb3s_sample_action_bit_for_bit():
    th.set_num_threads(1)
    model = build(n=300)
    model.num_timesteps = 1_000  # past learning_starts: the policy acts
    for k in range(5):
        model._last_obs = np.random.default_rng(k).random((1, OBS), dtype=np.float32)
        th.manual_seed(k)
        ours = model._sample_action(learning_starts=100)
        th.manual_seed(k)
        theirs = SAC._sample_action(model, learning_starts=100)
        for a, b in zip(ours, theirs, strict=True):
            np.testing.assert_array_equal(a, b)
    assert model._lean_rollout
