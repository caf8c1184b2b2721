"""A learned planner's own episode rules (``agents.common.env_rules``): the "clip" boundary rule in the
training env, ``EnvRules`` in the configs ("clip" by default, always recorded; absent: the suite's
rule), the training env spec of ``park_env`` / ``shi_env``, and a checkpoint scored under the rule it
was trained with."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ste_bench.agents.common.binding import CheckpointBinding, training_env
from ste_bench.agents.common.checkpoint import CheckpointError
from ste_bench.agents.common.env import STEEnv
from ste_bench.agents.common.env_rules import EnvRules, trained_boundary
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.rewards import RewardConfig
from ste_bench.config_records import when_absent_values
from ste_bench.envs import load_env
from ste_bench.registry import planner_class

ROOT = Path(__file__).resolve().parents[2]
SMALL = load_env("env1").replace(n_particles=300, max_steps=30)
LEARNED = ("cig_rl", "pc_dqn", "agdc", "aid_rl", "gmm_ig_rl", "mvg_rddpg")


def _env_at(x, y, reward=None, **changes):
    env = STEEnv(SMALL.replace(start=(x, y), **changes), reward=reward, seed=0)
    env.reset()
    return env


def test_under_clip_a_move_out_counts_ends_on_the_edge_and_pays_its_step_plus_the_penalty():
    clip, suite = _env_at(1.0, 30.0, boundary="clip"), _env_at(1.0, 30.0)
    obs, r, term, trunc, info = clip.step(np.array([1.0], dtype=np.float32))  # heading pi: toward -x
    assert (clip.x, clip.y, clip.steps) == (0.0, 30.0, 1)
    assert info["clipped_move"] and not info["refused_move"] and (term, trunc) == (False, False)
    terms = info["reward_terms"]
    assert terms["boundary"] == -5.0 and r == pytest.approx(sum(terms.values()))
    assert set(terms) - {"boundary"}, "the clipped move is paid as a move too"
    np.testing.assert_allclose(obs[-2:], [0.0, 0.5], atol=1e-7)
    *_, info_suite = suite.step(np.array([1.0], dtype=np.float32))
    assert info_suite["refused_move"] and not info_suite["clipped_move"] and (suite.x, suite.y) == (1.0, 30.0)


def test_a_zero_penalty_clip_pays_the_move_alone():
    env = _env_at(1.0, 30.0, reward=RewardConfig(out_of_area_penalty=0.0), boundary="clip")
    _, r, *_, info = env.step(np.array([1.0], dtype=np.float32))
    assert info["reward_terms"]["boundary"] == 0.0 and r == pytest.approx(sum(info["reward_terms"].values()))


@pytest.mark.parametrize("field, bad, needle", [
    ("boundary", "wrap", "choose one of suite, clip"),
    ("convergence_metric", "trace", "choose one of"),
    ("convergence_threshold", -1.0, "finite number >= 0"),
    ("train_success_radius", float("nan"), "finite number >= 0"),
    ("train_success_radius", True, "finite number >= 0"),
])
def test_bad_rules_are_refused_in_one_line(field, bad, needle):
    with pytest.raises(ValueError, match=needle) as info:
        EnvRules(**{field: bad})
    assert "\n" not in str(info.value) and f"env_rules.{field}" in str(info.value)


def test_empty_rules_keep_the_env_and_set_rules_replace_only_their_fields():
    assert EnvRules().training_env_spec(SMALL) is SMALL
    rules = EnvRules(boundary="clip", convergence_metric="normalised_std", convergence_threshold=0.05,
                     train_success_radius=8.0)
    train = rules.training_env_spec(SMALL)
    assert (train.boundary, train.convergence_metric, train.convergence_threshold, train.train_success_radius) == (
        "clip", "normalised_std", 0.05, 8.0)
    assert train.replace(boundary="suite", convergence_metric=SMALL.convergence_metric,
                         convergence_threshold=SMALL.convergence_threshold,
                         train_success_radius=SMALL.train_success_radius) == SMALL


@pytest.mark.parametrize("name", LEARNED)
def test_default_configs_train_under_the_clip_rule_and_record_it(name):
    """The training protocol's one boundary rule: every learned default trains (and is scored) under "clip"."""
    planner = planner_class(name)()
    assert planner.config_dict()["env_rules"]["boundary"] == "clip"
    profile = get_profile("short")
    assert training_env(planner, SMALL, profile) == SMALL.replace(n_particles=profile.n_particles,
                                                                   max_steps=profile.max_steps, boundary="clip")


@pytest.mark.parametrize("name", LEARNED)
def test_a_manifest_without_env_rules_rebuilds_the_suite_rule_and_binds_as_it_was(name):
    """A committed default checkpoint (no env_rules key) was trained under the suite's rule: its config
    rebuilds that, and it is not bound to today's default (the sweep plans it as stale)."""
    from ste_bench.agents.common.binding import training_binding
    from ste_bench.agents.common.configs import config_from_dict
    from ste_bench.runner.records import first_difference

    trainer = planner_class(name)()
    legacy = {k: v for k, v in trainer.config_dict().items() if k not in when_absent_values(trainer.config_class)}
    assert config_from_dict(trainer.config_class, legacy).env_rules == EnvRules()
    binding = training_binding(trainer, SMALL, get_profile("smoke"), 0)
    assert first_difference(binding, binding) is None
    assert "agent_config.env_rules" in first_difference({**binding, "agent_config": legacy}, binding)


def test_park_env_trains_under_parks_rules_and_records_them():
    planner = planner_class("mvg_rddpg")(variant="park_env")
    cfg = planner.config_dict()
    assert cfg["env_rules"] == {"boundary": "clip", "convergence_metric": "normalised_std",
                                "convergence_threshold": 0.05, "train_success_radius": 8.0}
    assert cfg["reward"]["out_of_area_penalty"] == 0.0
    profile = get_profile("smoke")
    spec = training_env(planner, load_env("env2"), profile)
    assert (spec.boundary, spec.convergence_metric, spec.convergence_threshold, spec.train_success_radius) == (
        "clip", "normalised_std", 0.05, 8.0)
    assert training_env(planner, spec, profile) == spec, "idempotent"


def test_shi_env_sets_the_clip_rule_only():
    planner = planner_class("agdc")(variant="shi_env")
    assert planner.config_dict()["env_rules"] == {"boundary": "clip", "convergence_metric": "",
                                                   "convergence_threshold": 0.0, "train_success_radius": 0.0}
    default = planner_class("agdc")().config_dict()
    shi = planner.config_dict()
    # Shi's agent is not masked and its epsilon is as before: those two keys hold their legacy values,
    # which manifests leave out (the fields' when_absent, config_records), so committed shi_env folders stay bound.
    assert set(default) - set(shi) == {"mask_infeasible", "exploration_steps"}
    assert {k: v for k, v in default.items() if k in shi} == shi
    spec = training_env(planner, SMALL, get_profile("smoke"))
    assert spec.boundary == "clip" and spec.convergence_metric == SMALL.convergence_metric


def _binding(boundary: str | None, **rules) -> CheckpointBinding:
    spec = SMALL.to_dict() if boundary is None else SMALL.replace(boundary=boundary, **rules).to_dict()
    return CheckpointBinding(Path("/nowhere/train/env1/x/short-seed0"), {"env": {"spec": spec}}, "short")


def test_a_checkpoint_is_scored_under_the_rule_it_was_trained_with():
    committed = json.loads((ROOT / "results/pre_protocol/train/env1/mvg_rddpg/short-seed0/manifest.json").read_text())
    assert trained_boundary(committed) == "suite", "folders made before the rule existed trained under suite"
    assert _binding(None).evaluation_env(SMALL) is SMALL
    clip = _binding("clip")
    assert clip.boundary == "clip" and clip.evaluation_env(SMALL) == SMALL.replace(boundary="clip")
    park = _binding("clip", convergence_metric="normalised_std", convergence_threshold=0.05, train_success_radius=8.0)
    assert park.evaluation_env(SMALL) == SMALL.replace(boundary="clip"), "evaluation takes the boundary rule only"
    with pytest.raises(CheckpointError, match="trained under the 'suite' boundary rule") as info:
        _binding(None).evaluation_env(SMALL.replace(boundary="clip"))
    assert "\n" not in str(info.value)
    # The suite's rule asked for explicitly (--env-set boundary=suite) on a clip-trained model: refused too.
    with pytest.raises(CheckpointError, match="scoring it under 'suite' is refused"):
        clip.evaluation_env(SMALL, explicit=True)
    assert clip.evaluation_env(SMALL.replace(boundary="clip"), explicit=True) == SMALL.replace(boundary="clip")
