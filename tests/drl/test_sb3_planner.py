"""The learned-planner base: variants as data, config checks before any folder, a discrete-action agent
(the agents README's TinyDQN) trained, loaded and checked through the base."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from ste_bench import check_planner
from ste_bench.agents.cig_rl import CIGRL, CIGRLConfig
from ste_bench.agents.cig_rl.curiosity_config import CuriosityConfig
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.actions import ContinuousHeading, DiscreteHeadings
from ste_bench.agents.common.configs import apply_overrides, check_config, config_from_dict
from ste_bench.agents.common.env_rules import EnvRules
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.training import train
from ste_bench.checker import run_probe_headings
from ste_bench.cli import main
from ste_bench.envs import load_env
from ste_bench.registry import planner_class

from .smoke import smoke_checkpoint
from .tiny_dqn import TinyDQN

README = Path(__file__).resolve().parents[2] / "ste_bench" / "agents" / "README.md"
TINY = "tests.drl.tiny_dqn:TinyDQN"
BAD_VARIANTS = ["eta_nan", "eta_inf", "eta_-1", "eta_abc", "eta_", "wo_everything"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return smoke_checkpoint(tmp_path_factory, TINY)


def test_the_readme_shows_the_tiny_dqn_agent_verbatim():
    code = (Path(__file__).parent / "tiny_dqn.py").read_text()
    body = code.split('"""', 2)[2].strip()  # the file without its module docstring
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert any(body in block for block in blocks), "update the example in ste_bench/agents/README.md"


def test_a_discrete_dqn_agent_trains_loads_and_passes_the_contract_through_the_base(tiny):
    m = json.loads((tiny / ckpt.MANIFEST_NAME).read_text())
    assert m["agent"] == "tiny_dqn" and m["status"] == "complete" and m["env_steps"] == get_profile("smoke").total_steps
    planner = TinyDQN(checkpoint=tiny)
    from stable_baselines3 import DQN

    assert planner.model_class is DQN and planner.config()["checkpoint"]["profile"] == "smoke"
    check_planner(planner)
    headings = run_probe_headings(planner, n_steps=5)
    assert headings and all(math.isclose((h / (2 * math.pi / 8)) % 1, 0, abs_tol=1e-12) for h in headings)
    assert TinyDQN.load(tiny).config() == planner.config()
    with pytest.raises(ckpt.CheckpointError, match="tiny_dqn"):
        CIGRL(checkpoint=tiny)


def test_a_checkpoint_with_other_actions_than_its_config_is_refused(tiny, tmp_path):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / ckpt.MODEL_NAME).write_bytes((tiny / ckpt.MODEL_NAME).read_bytes())
    m = json.loads((tiny / ckpt.MANIFEST_NAME).read_text())
    m["agent_config"]["n_headings"] = 4
    (bad / ckpt.MANIFEST_NAME).write_text(json.dumps(m))
    with pytest.raises(ckpt.CheckpointError, match="actions"):
        TinyDQN(checkpoint=bad)


def test_variants_are_data_and_parametric_variants_parse_to_the_field_type():
    assert TinyDQN.variant_config("headings_4").n_headings == 4
    assert TinyDQN.variant_config("info_only").reward.distance is False
    assert TinyDQN.variant_choices() == ["default", "info_only", "headings_<x>"]
    for variant, needle in [("headings_2.5", "needs a number"), ("headings_1", "n_headings=1"),
                            ("wide", "unknown tiny_dqn variant")]:
        with pytest.raises(ValueError, match=needle) as info:
            TinyDQN.variant_config(variant)
        assert "choose one of default, info_only, headings_<x>" in str(info.value)


@pytest.mark.parametrize("variant", BAD_VARIANTS)
def test_an_invalid_variant_is_refused_in_one_line_before_any_folder(variant, tmp_path, capsys):
    pattern = f"cig_rl variant {re.escape(repr(variant))}: .*choose one of default, "
    with pytest.raises(ValueError, match=pattern) as info:
        planner_class("cig_rl")(variant=variant)
    msg = str(info.value)
    assert repr(variant) in msg and "choose one of default, " in msg and "eta_<x>" in msg and "\n" not in msg
    assert main(["train", "--agent", "cig_rl", "--env", "1", "--profile", "smoke", "--variant", variant,
                 "--out", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert repr(variant) in err and len(err.splitlines()) == 1
    assert list(tmp_path.iterdir()) == [], "a refused training makes no folder"


def test_train_refuses_a_config_made_invalid_after_construction_before_any_folder(tmp_path):
    planner = CIGRL()
    bad = CuriosityConfig()
    object.__setattr__(bad, "eta", math.nan)  # what no variant can produce
    planner.cfg = dataclasses.replace(planner.cfg, curiosity=bad)
    with pytest.raises(ValueError, match=r"curiosity\.eta=nan"):
        train(planner, load_env("env1"), get_profile("smoke"), seed=0, out_root=tmp_path, progress=False)
    with pytest.raises(ValueError, match="seed"):
        train(CIGRL(), load_env("env1"), get_profile("smoke"), seed=-1, out_root=tmp_path, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_config_helpers_round_trip_and_name_the_bad_field():
    cfg = CIGRL.variant_config("wo_decoupled")
    as_json = json.loads(json.dumps(dataclasses.asdict(cfg)))
    assert config_from_dict(CIGRLConfig, as_json) == cfg
    # An empty dict is a manifest from before the training protocol: the suite's boundary rule.
    assert config_from_dict(CIGRLConfig, {}) == CIGRLConfig(env_rules=EnvRules())
    assert CIGRLConfig().env_rules == EnvRules(boundary="clip")
    with pytest.raises(TypeError, match="unexpected keyword argument 'from_the_future'"):
        config_from_dict(CIGRLConfig, {"from_the_future": 1})
    with pytest.raises(ValueError, match="no field 'etaa'"):
        apply_overrides(cfg, {"curiosity": {"etaa": 1.0}})
    reward = cfg.reward
    object.__setattr__(reward, "success_bonus", math.inf)
    with pytest.raises(ValueError, match=r"reward\.success_bonus=inf must be a finite number"):
        check_config(cfg)
    with pytest.raises(ValueError, match="net_arch"):
        CIGRLConfig(net_arch=(256, 0))
    with pytest.raises(ValueError, match="learning_rate"):
        CIGRLConfig(learning_rate=math.nan)


def test_action_sets_map_actions_to_headings():
    c = ContinuousHeading()
    assert c.heading(np.array([0.5], dtype=np.float32)) == 0.5 * math.pi
    assert c.heading(np.array([3.0])) == math.pi, "clipped to [-1, 1]"
    d = DiscreteHeadings(4)
    assert [d.heading(k) for k in range(4)] == [0.0, math.pi / 2, math.pi, 1.5 * math.pi]
    assert d.space().n == 4 and c.space().shape == (1,)
    with pytest.raises(ValueError, match="not one of the 4 headings"):
        d.heading(4)
    with pytest.raises(ValueError, match="n=1"):
        DiscreteHeadings(1)


# ---- what an agent declares to the base -------------------------------------------------------------

def test_an_agent_config_without_an_encoder_is_refused_where_the_agent_is_defined():
    @dataclasses.dataclass(frozen=True)
    class NoEncoderConfig:
        n_headings: int = 8

    with pytest.raises(TypeError, match="NoEncoderConfig has no field encoder") as info:
        class NoEncoder(TinyDQN):
            name = "no_encoder"
            config_class = NoEncoderConfig
    assert str(info.value) == (f"agent {__name__}:test_an_agent_config_without_an_encoder_is_refused_where_the_"
                               "agent_is_defined.<locals>.NoEncoder: config_class NoEncoderConfig has no field "
                               'encoder; add it (e.g. encoder: str = "mean_std", a name of '
                               "ste_bench.agents.common.encoders)")


def test_the_base_settings_a_config_lacks_take_the_declared_defaults():
    tiny = TinyDQN()  # its config has encoder and reward, none of the other base fields
    assert {name: tiny.base_setting(name) for name in ("env_rules", "info_obs", "train_freq", "gmm_iters")} == {
        "env_rules": None, "info_obs": False, "train_freq": None, "gmm_iters": None}
    assert tiny.base_setting("reward") is tiny.cfg.reward
    cig = CIGRL()
    assert cig.base_setting("info_obs") is False and cig.base_setting("gmm_features") == cig.cfg.gmm_features
    assert set(type(tiny).BASE_CONFIG_FIELDS) >= set(type(tiny).REQUIRED_CONFIG_FIELDS)


def test_model_declarations_come_from_the_learner_model_class_and_default_for_a_plain_sb3_class():
    from stable_baselines3 import DQN

    from ste_bench.agents.common.learner_model import (
        EpisodeLogValues,
        LearnerModel,
        declared_by,
        episode_log_values,
    )
    from ste_bench.agents.mvg_rddpg.recurrent import RecurrentDDPG, SequenceReplayBuffer

    assert declared_by(DQN) == ({}, ())
    classes, rebuilt = declared_by(RecurrentDDPG)
    assert classes["replay_buffer_class"] is SequenceReplayBuffer and rebuilt == ("_rng",)
    assert all(math.isnan(v) for v in dataclasses.astuple(episode_log_values(object())))
    for name in ("pc_dqn", "aid_rl", "gmm_ig_rl", "agdc", "mvg_rddpg", "cig_rl"):
        assert issubclass(planner_class(name)().model_class, LearnerModel), name
    assert EpisodeLogValues().ent_coef != EpisodeLogValues().ent_coef  # NaN: no such quantity
