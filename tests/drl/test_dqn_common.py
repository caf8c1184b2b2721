"""The shared DQN learner (ste_bench.agents.common.dqn): the four DQN planners' configs keep their
manifest keys in order, ``check_dqn_config`` refuses bad settings in one line, and ``build_dqn`` hands
the settings and the profile to the model class."""

from __future__ import annotations

import dataclasses

import pytest

from ste_bench.agents.agdc import AGDC
from ste_bench.agents.aid_rl import AIDRL
from ste_bench.agents.common.actions import DiscreteHeadings
from ste_bench.agents.common.dqn import DQNPlanner, DQNSettings, build_dqn
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.gmm_ig_rl import GMMIGRL
from ste_bench.agents.pc_dqn import PCDQN
from ste_bench.config_records import when_absent_values

# Every DQN setting is recorded: the training protocol's fields (env_rules, exploration_steps,
# mask_infeasible) too, so a manifest without them is one from before (their when_absent, config_records).
# info_obs is recorded only when set (omit_at_default): the default folders keep their keys.
DQN_KEYS = [f.name for f in dataclasses.fields(DQNSettings) if f.name != "info_obs"]
# The manifest keys of each default config, in order: new training folders are bound to them.
MANIFEST_KEYS = {
    PCDQN: [*DQN_KEYS, "encoder", "dbscan_clusters", "dbscan_eps", "dbscan_min_samples", "reward"],
    GMMIGRL: [*DQN_KEYS, "encoder", "gmm_components", "gmm_iters", "gmm_dims", "gmm_features", "reward"],
    AGDC: ["zeta", "shi_reward", "step_reward", "goal_reward", *DQN_KEYS, "encoder", "reward"],
    AIDRL: ["explore", "drive", *DQN_KEYS, "encoder", "gmm_components", "gmm_iters", "reward"],
}


class Recorder:
    """A stand-in model class: keeps what it was built with."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


@pytest.mark.parametrize("agent", list(MANIFEST_KEYS), ids=lambda a: a.name)
def test_every_dqn_planner_keeps_its_manifest_keys_in_order_and_the_shared_settings(agent):
    assert issubclass(agent, DQNPlanner) and issubclass(agent.config_class, DQNSettings)
    planner = agent()
    assert list(planner.config_dict()) == MANIFEST_KEYS[agent]
    assert {k: getattr(planner.cfg, k) for k in DQN_KEYS} == {k: getattr(DQNSettings(), k) for k in DQN_KEYS}
    assert planner.actions() == DiscreteHeadings(8)
    assert agent(variant="headings_4").actions() == DiscreteHeadings(4)


@pytest.mark.parametrize("change, needle", [
    ({"n_headings": 1}, "n_headings=1 must be an integer >= 2"),
    ({"n_headings": True}, "n_headings=True"),
    ({"net_arch": ()}, "net_arch=()"),
    ({"learning_rate": 0.0}, "learning_rate=0.0"),
    ({"train_freq": 0}, "train_freq=0"),
    ({"target_update_interval": 0}, "target_update_interval=0"),
    ({"exploration_fraction": 0.0}, "exploration_fraction=0.0"),
    ({"exploration_initial_eps": 0.01}, "exploration eps must satisfy"),
])
@pytest.mark.parametrize("agent", list(MANIFEST_KEYS), ids=lambda a: a.name)
def test_bad_dqn_settings_are_refused_in_one_line_by_every_dqn_config(agent, change, needle):
    with pytest.raises(ValueError, match=needle.replace("(", r"\(").replace(")", r"\)")) as info:
        agent.config_class(**change)
    assert "\n" not in str(info.value)


def _expected(profile, **changes) -> dict:
    return {
        "learning_rate": 1e-4, "buffer_size": profile.buffer_size, "learning_starts": profile.learning_starts,
        "batch_size": profile.batch_size, "gamma": 0.99, "train_freq": 4, "gradient_steps": 1,
        "target_update_interval": 1000, "exploration_fraction": min(1.0, 50_000 / profile.total_steps),
        "exploration_initial_eps": 1.0, "exploration_final_eps": 0.05, "policy_kwargs": {"net_arch": [256, 64]},
        "seed": 7, "device": "cpu", "verbose": 0, "mask_infeasible": True, **changes,
    }


def test_build_dqn_passes_the_settings_the_profile_and_the_extras():
    cfg = dataclasses.replace(PCDQN().cfg, net_arch=(32, 16), target_update_interval=500)
    profile = get_profile("smoke")
    model = build_dqn(Recorder, cfg, "VEC", profile, 7, explore="uniform")
    assert model.args == ("MlpPolicy", "VEC")
    assert model.kwargs == _expected(profile, policy_kwargs={"net_arch": [32, 16]}, target_update_interval=500,
                                     explore="uniform")


@pytest.mark.parametrize("agent, extra", [(PCDQN, {}), (GMMIGRL, {}), (AGDC, {}), (AIDRL, {"explore": "uniform"})],
                         ids=lambda a: getattr(a, "name", ""))
def test_each_planner_builds_its_model_class_with_the_shared_settings(agent, extra):
    recorded = type("Recorded", (agent,), {"model_class": Recorder})  # the class attribute shadows the property
    profile = get_profile("short")
    model = recorded(variant="uniform_explore" if extra else "default").build_model("VEC", profile, 7)
    assert model.args == ("MlpPolicy", "VEC") and model.kwargs == _expected(profile, **extra)


@pytest.mark.parametrize("agent", list(MANIFEST_KEYS), ids=lambda a: a.name)
def test_a_manifest_from_before_the_protocol_rebuilds_the_config_it_was_trained_with(agent):
    """The committed checkpoints' configs have none of the protocol's keys: they rebuild the suite's
    boundary rule, epsilon over a share of the run and no mask, not today's defaults."""
    from ste_bench.agents.common.configs import config_from_dict
    from ste_bench.agents.common.env_rules import EnvRules

    old = {k: v for k, v in agent().config_dict().items() if k not in when_absent_values(DQNSettings)}
    cfg = config_from_dict(agent.config_class, old)
    assert (cfg.env_rules, cfg.exploration_steps, cfg.mask_infeasible) == (EnvRules(), 0, False)
    new = agent().cfg
    assert (new.env_rules.boundary, new.exploration_steps, new.mask_infeasible) == ("clip", 50_000, True)


def test_epsilon_decays_over_the_same_env_steps_at_every_profile():
    from ste_bench.agents.common.dqn import exploration_fraction

    cfg = PCDQN().cfg
    for name in ("short", "screen", "paper"):
        profile = get_profile(name)
        assert exploration_fraction(cfg, profile) * profile.total_steps == pytest.approx(50_000)
    legacy = dataclasses.replace(cfg, exploration_steps=0)
    assert exploration_fraction(legacy, get_profile("short")) == 0.1
    assert exploration_fraction(cfg, get_profile("smoke")) == 1.0  # 400 steps: all of it explores
