"""The imitation arm of CIG-RL's study (``cig_rl/imitation.py``, variant ``imitate<w>``): off by
default (a default model saves and trains as before); on, every stored transition carries the
Infotaxis heading of its state, the warm-up acts with it, and the actor's loss pulls toward it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv

from ste_bench.agents.cig_rl import CIGRL, CIGRLConfig
from ste_bench.agents.cig_rl.imitation import expert_heading, heading_to_action, imitation_loss
from ste_bench.agents.cig_rl.imitation_sac import ImitationSAC
from ste_bench.agents.cig_rl.sac import CuriositySAC
from ste_bench.agents.common.profiles import get_profile
from ste_bench.baselines.infotaxis import Infotaxis
from ste_bench.envs import load_env

from .test_sac_learner import BATCH, _Box, build

SPEC = load_env("env1").replace(n_particles=150, max_steps=12)


def test_heading_to_action_inverts_the_continuous_heading():
    for heading, a in ((0.0, 0.0), (math.pi / 2, 0.5), (math.pi, 1.0), (-math.pi, 1.0), (3 * math.pi / 2, -0.5),
                       (-math.pi / 2, -0.5), (2 * math.pi, 0.0)):
        assert heading_to_action(heading) == pytest.approx(a, abs=1e-12)
        assert -1.0 <= heading_to_action(heading) <= 1.0


def test_imitation_loss_is_zero_on_the_expert_heading_and_ignores_unlabelled_rows():
    actions = th.tensor([[0.5], [-1.0], [1.0], [0.0]], requires_grad=True)
    headings = th.tensor([math.pi / 2, math.pi, math.pi, float("nan")])
    assert float(imitation_loss(actions, headings).detach()) == pytest.approx(0.0, abs=1e-6)  # -1 and +1: one heading
    opposite = imitation_loss(th.tensor([[0.0]]), th.tensor([math.pi]))
    assert float(opposite) == pytest.approx(2.0)
    none = imitation_loss(actions, th.full((4,), float("nan")))
    assert float(none.detach()) == 0.0
    none.backward()  # no label: a zero gradient, not an error
    assert float(actions.grad.abs().sum()) == 0.0


def test_off_by_default_a_model_saves_no_imitation_state():
    model = build(n=10)
    assert CIGRL().model_class is CuriositySAC and CIGRL(variant="imitate1").model_class is ImitationSAC
    assert not hasattr(model, "imitation_weight") and not hasattr(model.replay_buffer, "expert_headings")
    assert CIGRL().config_dict().get("imitation_weight") is None
    assert CIGRL.variant_config("imitate0.5") == CIGRLConfig(imitation_weight=0.5)
    with pytest.raises(ValueError, match="imitation_weight"):
        CIGRLConfig(imitation_weight=-1.0)


def test_the_imitation_loss_pulls_the_actor_to_the_expert_heading():
    """A buffer whose every transition is labelled +y (pi/2): with a large weight the actor's mean
    action goes to 0.5; without the loss (plain ``CuriositySAC``, the same seeds) it does not."""

    def mean_action(weight):
        model = build(n=300, cls=ImitationSAC, imitation_weight=weight) if weight > 0 else build(n=300)
        buf = model.replay_buffer
        if weight > 0:
            buf.expert_headings[:] = math.pi / 2
        th.manual_seed(0)
        np.random.seed(0)
        model.train(150, BATCH)
        obs = th.as_tensor(buf.observations[:300, 0])
        with th.no_grad():
            return float(model.actor(obs, deterministic=True).mean())

    assert mean_action(20.0) == pytest.approx(0.5, abs=0.1)
    assert abs(mean_action(0.0) - 0.5) > 0.2


def test_a_training_labels_every_transition_with_infotaxis_and_warms_up_with_it():
    planner = CIGRL(variant="imitate1")
    env = DummyVecEnv([lambda: planner.make_env(SPEC, 0)])
    profile = get_profile("smoke")
    model = planner.build_model(env, profile, 0)
    assert model.imitation_weight == 1.0
    model.learn(total_timesteps=profile.learning_starts + 20)
    buf = model.replay_buffer
    n = buf.pos
    labels = buf.expert_headings[:n]
    assert n == profile.learning_starts + 20 and np.isfinite(labels).all()
    # Infotaxis's 4 headings (or the heading to the centre when every move leaves the area).
    assert np.isin(np.round(labels / (math.pi / 2)) * (math.pi / 2), labels).mean() > 0.9
    warm = buf.actions[:profile.learning_starts, 0, 0].astype(np.float64) * math.pi  # the headings acted on
    expert = labels[:profile.learning_starts].astype(np.float64)  # float32: pi may come back as -pi
    np.testing.assert_allclose(np.cos(warm), np.cos(expert), atol=1e-6)
    np.testing.assert_allclose(np.sin(warm), np.sin(expert), atol=1e-6)
    assert "train/imitation_loss" in model.logger.name_to_value


def test_expert_heading_is_infotaxis_on_the_training_env():
    env = CIGRL().make_env(SPEC, seed=2)
    env.reset()
    rng_a, rng_b = np.random.default_rng(4), np.random.default_rng(4)
    planner = Infotaxis()
    planner.reset(env.task, rng_b)
    assert expert_heading(env, Infotaxis(), rng_a) == planner.act(env.planner_observation())


def test_imitation_needs_one_training_env():
    with pytest.raises(ValueError, match="one training env"):
        ImitationSAC("MlpPolicy", DummyVecEnv([_Box, _Box]), imitation_weight=1.0, learning_starts=0,
                     buffer_size=50, device="cpu").set_logger(configure(None, [""]))


def test_an_interrupted_imitation_training_resumes_with_its_labels(tmp_path):
    """The expert headings are saved with the replay buffer: after a resume every stored transition,
    those of before the interruption included, still has its label, and the actor keeps learning."""
    import dataclasses
    import pickle

    from ste_bench.agents.common import checkpoint as ckpt
    from ste_bench.agents.common.training import train

    from .helpers import Interrupted, interrupt_after

    profile = dataclasses.replace(get_profile("smoke"), total_steps=300, checkpoint_every=100, learning_starts=50)
    planner = CIGRL(variant="imitate1")
    interrupt_after(planner, 250)
    with pytest.raises(Interrupted, match="stand-in kill at training env step 251"):
        train(planner, SPEC, profile, seed=3, out_root=tmp_path, progress=False)
    directory = next((tmp_path / "train").rglob(ckpt.MANIFEST_NAME)).parent
    with open(directory / ckpt.BUFFER_NAME, "rb") as f:
        saved = pickle.load(f)
    assert saved.pos >= 150 and np.isfinite(saved.expert_headings[:saved.pos]).all()
    train(CIGRL(variant="imitate1"), SPEC, profile, seed=3, out_root=tmp_path, progress=False)
    m = ckpt.read_manifest(directory)
    assert m["status"] == "complete" and m["resumes"] == 1 and m["agent_config"]["imitation_weight"] == 1.0
