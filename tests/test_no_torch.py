"""Importing ste_bench, running a training-free planner or building a learned planner's config (the
CLI's ``list`` and argument checks) must never import torch (or gymnasium)."""

import subprocess
import sys
import textwrap


def test_import_training_free_episodes_and_learned_configs_do_not_import_torch():
    code = textwrap.dedent(
        """
        import sys
        import ste_bench
        from ste_bench.envs import load_env
        from ste_bench.registry import make_planner, registered
        from ste_bench.runner.episode import run_episode
        from ste_bench.sim.scenario import frozen_eval_scenarios
        env = load_env("env1").replace(max_steps=5, n_particles=200)
        scenario = frozen_eval_scenarios(env)[0]
        free = ("random_heading", "head_to_estimate", "infotaxis", "entrotaxis", "space_aware_infotaxis", "dcee")
        names = [n for n in registered() if n in free]
        for name in names:
            run_episode(make_planner(name), env, scenario)
        from ste_bench.registry import planner_class
        planner_class("cig_rl")(variant="eta_2.5")  # the learned-planner base and its config checks
        bad = [m for m in ("torch", "gymnasium", "stable_baselines3") if m in sys.modules]
        print("LOADED:" + ",".join(bad))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "LOADED:\n" in out.stdout, out.stdout
