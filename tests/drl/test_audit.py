"""``ste-bench audit`` (``ste_bench/audit.py``): reference behaviours driven through a learned planner's
own training env.  Checked on AGDC's reward, whose value is known by construction (Shi's -1 per step,
+100 instead on the step that reaches the goal), so every return, discounted or not, and the ranking
of two behaviours on a scenario follow from (reached the goal, steps) alone."""

from __future__ import annotations

import math

import pytest

from ste_bench.agents.common.actions import ContinuousHeading, DiscreteHeadings
from ste_bench.audit import action_for, audit, to_markdown
from ste_bench.cli import main
from ste_bench.envs import load_env

SPEC = load_env("env1")


@pytest.mark.parametrize("heading", [0.0, 0.3, math.pi / 2, math.pi, -math.pi, -2.0, 7.0])
def test_a_heading_becomes_the_action_of_that_heading(heading):
    cont = ContinuousHeading()
    got = cont.heading(action_for(cont, heading))
    assert math.isclose(math.remainder(got - heading, 2 * math.pi), 0.0, abs_tol=1e-6)
    eight = DiscreteHeadings(8)
    k = action_for(eight, heading)
    off = math.remainder(eight.heading(k) - heading, 2 * math.pi)
    assert abs(off) <= math.pi / 8 + 1e-12  # the nearest of the 8 headings


def test_the_audit_of_a_reward_known_by_construction():
    result = audit("agdc", SPEC, profile="smoke", seed=3, episodes=6,
                   behaviours=(("infotaxis", "infotaxis", {}), ("random_heading", "random_heading", {})))
    gamma = result.gamma
    assert gamma == pytest.approx(0.99)
    for b in result.behaviours:
        for e in b.episodes:
            goal = e.reason in ("converged", "stopped") and e.success
            rewards = [-1.0] * e.steps
            if e.reason in ("converged", "stopped"):
                rewards[-1] = 100.0
            assert e.undiscounted == pytest.approx(sum(rewards))
            assert e.discounted == pytest.approx(sum(gamma**t * r for t, r in enumerate(rewards)))
            assert sum(e.terms.values()) == pytest.approx(e.undiscounted)
            assert e.terms.get("goal", 0.0) == (100.0 if e.reason in ("converged", "stopped") else 0.0)
            assert goal == e.success or e.reason not in ("converged", "stopped")
    # The ranking on each scenario follows from the construction: the goal beats no goal, then fewer steps.
    info, rand = result.by_label()["infotaxis"], result.by_label()["random_heading"]
    for a, b in zip(info.episodes, rand.episodes, strict=True):
        assert a.scenario_id == b.scenario_id
        key_a = (a.reason in ("converged", "stopped"), -a.steps)
        key_b = (b.reason in ("converged", "stopped"), -b.steps)
        if key_a != key_b:
            assert (a.discounted > b.discounted) == (key_a > key_b)
    text = to_markdown(result)
    assert "| `infotaxis` |" in text and "discounted `infotaxis`" not in text  # no head_to_estimate: no pair
    assert "curiosity (r_a) is the learner's" in text


def test_the_reward_terms_add_up_to_the_reward_in_each_agents_env():
    from ste_bench.registry import planner_class

    spec = SPEC.replace(n_particles=200, max_steps=6)
    for agent in ("cig_rl", "pc_dqn", "agdc", "aid_rl", "gmm_ig_rl", "mvg_rddpg"):
        env = planner_class(agent)().make_env(spec, 1)
        env.reset()
        env.action_space.seed(0)
        done = False
        while not done:
            _, reward, term, trunc, info = env.step(env.action_space.sample())
            assert sum(info["reward_terms"].values()) == pytest.approx(reward, abs=1e-9), (agent, info)
            done = term or trunc


def test_the_audit_refuses_bad_input_in_one_line(capsys):
    assert main(["audit", "--agent", "infotaxis", "--env", "1", "--episodes", "2"]) == 2
    assert "not a learned planner" in capsys.readouterr().err
    assert main(["audit", "--agent", "cig_rl", "--env", "1", "--episodes", "0"]) == 2
    assert "--episodes 0 must be an integer from 1 to 1,000,000" in capsys.readouterr().err
    assert main(["audit", "--agent", "cig_rl", "--env", "1", "--profile", "huge"]) == 2
    assert "huge" in capsys.readouterr().err


def test_a_reading_of_the_reward_is_audited_through_set(capsys):
    spec = SPEC
    base = audit("cig_rl", spec, profile="smoke", seed=3, episodes=2, behaviours=(("infotaxis", "infotaxis", {}),))
    scaled = audit("cig_rl", spec, profile="smoke", seed=3, episodes=2, behaviours=(("infotaxis", "infotaxis", {}),),
                   overrides={"reward.scale": 2.0})
    assert scaled.variant == "default reward.scale=2.0"
    for a, b in zip(base.behaviours[0].episodes, scaled.behaviours[0].episodes, strict=True):
        assert b.undiscounted == pytest.approx(2.0 * a.undiscounted)  # the same episode, every reward doubled
    assert main(["audit", "--agent", "cig_rl", "--env", "1", "--profile", "smoke", "--episodes", "1",
                 "--no-progress", "--set", "reward.scale=2.0"]) == 0
    assert "variant `default reward.scale=2.0`" in capsys.readouterr().out
    assert main(["audit", "--agent", "cig_rl", "--env", "1", "--set", "reward.no_such=1"]) == 2
    assert "no_such" in capsys.readouterr().err
    assert main(["audit", "--agent", "cig_rl", "--env", "1", "--set", "reward..x=1"]) == 2
    assert "must look like KEY=VALUE" in capsys.readouterr().err


@pytest.mark.parametrize("item, needle", [
    ("reward.trace_floor=abc", "reward.trace_floor='abc' must be a finite number"),
    ("reward.trace_floor=[1]", "reward.trace_floor=[1] must be a finite number"),
    ("reward.trace_floor.x=1", "reward.trace_floor is a value, not a group of settings"),
    ("reward.distance=2", "reward.distance=2 must be true or false"),
])
def test_a_set_value_of_the_wrong_type_is_one_line_naming_the_field(item, needle, capsys):
    assert main(["audit", "--agent", "pc_dqn", "--env", "1", "--episodes", "1", "--no-progress", "--set", item]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "internal error" not in err[0], err


def test_audit_outputs_are_checked_before_the_audit_and_written_whole(tmp_path, capsys):
    ok = tmp_path / "ok.md"
    ok.write_text("the previous audit\n")
    for extra, needle in ((["--json", str(tmp_path / "nodir" / "x.json")], "does not exist"),
                          (["--json", str(ok)], "given for two outputs"), (["--json", str(tmp_path)], "is a folder")):
        assert main(["audit", "--agent", "pc_dqn", "--env", "1", "--episodes", "1", "--no-progress",
                     "--markdown", str(ok), *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err
        assert ok.read_text() == "the previous audit\n"  # nothing written


def test_an_interrupted_audit_says_to_start_over_not_to_resume(monkeypatch, capsys):
    import ste_bench.audit as audit_module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(audit_module, "audit", interrupted)
    assert main(["audit", "--agent", "pc_dqn", "--env", "1", "--episodes", "1", "--no-progress"]) != 0
    err = capsys.readouterr().err
    assert "keeps nothing to resume from: rerun it to start over" in err and "rerun the same command" not in err
