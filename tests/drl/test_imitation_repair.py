"""The imitation arm repaired and controlled (``cig_rl/imitation_sac.py``): a cap on SAC's alpha
(``ent_coef_max``, variant ``alpha_max<x>``), the DAgger control (``behaviour_cloning``, variant ``dagger``:
the same labels, behaviour cloning, no critic), and the critics' value range in every SAC training log."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch as th

from ste_bench.agents.cig_rl import CIGRL, CIGRLConfig
from ste_bench.agents.cig_rl.imitation_sac import BehaviourCloningSAC, ImitationSAC
from ste_bench.agents.cig_rl.sac import CuriositySAC
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.training import LOG_COLUMNS, PREVIOUS_LOG_COLUMNS, _cut_log, train
from ste_bench.envs import load_env

from .test_sac_learner import BATCH, build

SPEC = load_env("env1").replace(n_particles=150, max_steps=12)


def _alpha(model) -> float:
    return float(model.log_ent_coef.detach().exp())


def _grow_alpha(cap: float) -> list[float]:
    """alpha over 60 updates whose target entropy (10) the policy never reaches, so tuning raises it."""
    model = build(n=300)
    model.target_entropy = 10.0
    model.ent_coef_max = cap
    th.manual_seed(0)
    np.random.seed(0)
    out = []
    for _ in range(60):
        model.train(1, BATCH)
        out.append(_alpha(model))
    return out


def test_the_cap_holds_alpha_at_or_below_it_and_without_it_alpha_grows_past():
    free, capped = _grow_alpha(0.0), _grow_alpha(1.005)
    assert free[-1] > 1.01 and free == sorted(free)
    assert max(capped) <= 1.005 * (1 + 1e-6) and capped[-1] == pytest.approx(1.005, rel=1e-6)


def test_the_dagger_control_trains_the_actor_on_the_labels_alone():
    model = build(n=300, cls=BehaviourCloningSAC, imitation_weight=1.0)
    model.replay_buffer.expert_headings[:] = math.pi / 2
    frozen = {name: [p.detach().clone() for p in module.parameters()]
              for name, module in (("critic", model.critic), ("critic_target", model.critic_target),
                                   ("curiosity", model.curiosity))}
    alpha, updates = _alpha(model), model._n_updates
    th.manual_seed(0)
    np.random.seed(0)
    model.train(150, BATCH)
    for name, module in (("critic", model.critic), ("critic_target", model.critic_target),
                         ("curiosity", model.curiosity)):
        for before, after in zip(frozen[name], module.parameters(), strict=True):
            assert th.equal(before, after), f"the DAgger control changed the {name}"
    assert _alpha(model) == alpha and model._n_updates == updates + 150
    assert model.curiosity_stats["batches"] == 0, "no curiosity update in the control"
    obs = th.as_tensor(model.replay_buffer.observations[:300, 0])
    with th.no_grad():
        assert float(model.actor(obs, deterministic=True).mean()) == pytest.approx(0.5, abs=0.1)
    assert all(math.isnan(v) for v in model.q_range()), "the control has no trained critic to report"


def test_q_range_is_the_twin_critics_lower_value_on_the_last_batch():
    model = build(n=300)
    assert all(math.isnan(v) for v in model.q_range())
    model.train(1, BATCH)
    lo, hi = model.q_range()
    samples = model.replay_buffer.last_samples
    with th.no_grad():
        q1, q2 = model.critic(samples.observations, samples.actions)
    q = th.minimum(q1, q2)
    assert (lo, hi) == (float(q.min()), float(q.max())) and lo <= hi


def test_the_variants_and_their_refusals():
    assert CIGRL().config_dict().keys().isdisjoint({"ent_coef_max", "behaviour_cloning"})
    assert CIGRL.variant_config("imitate1+prev_move+alpha_max1").ent_coef_max == 1.0
    dagger = CIGRL.variant_config("dagger+prev_move")
    assert (dagger.behaviour_cloning, dagger.imitation_weight, dagger.curiosity.enabled) == (True, 1.0, False)
    assert dagger.gmm_features.prev_move
    for bad, needle in (({"behaviour_cloning": True}, "needs the Infotaxis labels"),
                        ({"ent_coef_max": -1.0}, "ent_coef_max=-1.0"),
                        ({"ent_coef_max": float("inf")}, "ent_coef_max=inf"),
                        ({"behaviour_cloning": 1, "imitation_weight": 1.0}, "true or false")):
        with pytest.raises(ValueError, match=needle) as info:
            CIGRLConfig(**bad)
        assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="needs the Infotaxis labels"):
        BehaviourCloningSAC("MlpPolicy", None)
    with pytest.raises(ValueError, match="needs the Infotaxis labels"):
        ImitationSAC("MlpPolicy", None)
    assert CIGRL(variant="alpha_max1").model_class is CuriositySAC  # the cap is SAC's, imitation or not
    assert CIGRL(variant="dagger").model_class is BehaviourCloningSAC and CIGRL().model_class is CuriositySAC
    assert CIGRL(variant="imitate1+alpha_max1").model_class is ImitationSAC


def test_a_capped_training_logs_alpha_and_q_and_keeps_its_cap_through_a_resume(tmp_path):
    from .helpers import Interrupted, interrupt_after

    profile = dataclasses.replace(get_profile("smoke"), total_steps=300, checkpoint_every=100, learning_starts=50)
    planner = CIGRL(variant="imitate1+alpha_max0.5")
    interrupt_after(planner, 250)
    with pytest.raises(Interrupted, match="stand-in kill at training env step"):
        train(planner, SPEC, profile, seed=3, out_root=tmp_path, progress=False)
    directory = train(CIGRL(variant="imitate1+alpha_max0.5"), SPEC, profile, seed=3, out_root=tmp_path,
                      progress=False)
    m = ckpt.read_manifest(directory)
    assert m["status"] == "complete" and m["resumes"] == 1 and m["agent_config"]["ent_coef_max"] == 0.5
    lines = (directory / "train_log.csv").read_text().splitlines()
    assert lines[0] == ",".join(LOG_COLUMNS)
    rows = [dict(zip(LOG_COLUMNS, line.split(","), strict=True)) for line in lines[1:]]
    assert all(float(r["ent_coef"]) <= 0.5 * (1 + 1e-6) for r in rows)
    trained = [r for r in rows if int(r["grad_steps"]) > 0]
    assert trained and all(float(r["q_min"]) <= float(r["q_max"]) for r in trained)


def test_a_dagger_checkpoint_loads_and_acts(tmp_path):
    profile = dataclasses.replace(get_profile("smoke"), total_steps=200, checkpoint_every=100, learning_starts=50)
    directory = train(CIGRL(variant="dagger"), SPEC, profile, seed=1, out_root=tmp_path, progress=False)
    planner = CIGRL(checkpoint=str(directory))
    assert planner.model_class is BehaviourCloningSAC and planner.policy is not None
    assert planner.cfg.behaviour_cloning and ckpt.read_manifest(directory)["agent_config"]["behaviour_cloning"]


def test_a_log_of_the_previous_layout_gains_the_new_columns_when_resumed(tmp_path):
    path = tmp_path / "train_log.csv"
    old_rows = [",".join(str(i) for i in range(len(PREVIOUS_LOG_COLUMNS))) for _ in range(3)]
    path.write_text(",".join(PREVIOUS_LOG_COLUMNS) + "\n" + "\n".join(old_rows) + "\n")
    _cut_log(path, 2)
    lines = path.read_text().splitlines()
    assert lines == [",".join(LOG_COLUMNS), old_rows[0] + ",nan,nan", old_rows[1] + ",nan,nan"]
