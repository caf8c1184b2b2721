"""A real CIG-RL training loop (env1, the full 2,000-particle filter, batch 256, curiosity on): env steps
per second of SB3's code path against ours IN THE SAME RUN.

Group "CIG-RL training, 100 env steps" (conftest.py convention; the reference is "[numpy]" there):

* "[numpy]" -- the default configuration on SB3's code: ``SAC.train`` and ``SAC._sample_action``, one
  gradient step per env step (``train_freq = 1``);
* "[numba-sb3step1]" -- CuriositySAC's rollout action (no eval-mode switch; the same actions:
  tests/drl/test_sac_learner.py) with SB3's ``SAC.train`` (``lean_update = False``): the default
  before the lean step;
* "[numba-lean1]" -- the default now: the lean gradient step (``cig_rl/lean_sac.py``; SB3's losses to
  1e-5, tests/drl/test_lean_sac.py) and the lean rollout action, one gradient step per env step;
* "[numba-lean2]" -- the same with one gradient step per two env steps (the ``grad_every2`` variant,
  an arm of the CIG-RL study: docs/cig_rl_study.md);
* "[numba-imitate1]" / "[numba-imitate2]" -- the study's labelled variant ``imitate1+prev_move`` (an
  Infotaxis label per env step, the imitation loss) with one gradient step per env step, and the same
  with ``grad_every2``.

Each round is ``model.learn(100 env steps)`` past the warm-up (``learning_starts`` = 300, so every
round takes gradient steps).  Target ratio: 2x env steps per second.  Single thread.

Run: ``NUMBA_NUM_THREADS=1 .venv/bin/pytest -n 0 benchmarks/test_bench_training.py --benchmark-only``.
"""

import functools

import pytest

th = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from stable_baselines3 import SAC  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from ste_bench.agents.cig_rl import CIGRL  # noqa: E402
from ste_bench.agents.common.profiles import get_profile  # noqa: E402
from ste_bench.envs import load_env  # noqa: E402

STEPS = 100
#: id -> (variant, our rollout action, the lean gradient step)
IMPLS = {"numpy": ("default", False, False), "numba-sb3step1": ("default", True, False),
         "numba-lean1": ("default", True, True), "numba-lean2": ("grad_every2", True, True),
         "numba-imitate1": ("imitate1+prev_move", True, True),
         "numba-imitate2": ("imitate1+prev_move+grad_every2", True, True)}


def _model(variant: str, fast_rollout: bool, lean_step: bool):
    planner = CIGRL(variant=variant)
    vec = DummyVecEnv([lambda: planner.make_env(load_env("env1"), seed=124)])
    model = planner.build_model(vec, get_profile("short"), seed=0)
    if not fast_rollout:  # SB3's own rollout action (policy.predict with its mode switches)
        model._sample_action = functools.partial(SAC._sample_action, model)
    model.lean_update = lean_step
    model.learning_starts = 300
    model.learn(total_timesteps=600)  # random warm-up, then 300 steps with gradient steps (compiles, warms up)
    return model


@pytest.mark.parametrize("impl", list(IMPLS))
def test_training_env_steps(benchmark, impl):
    th.set_num_threads(1)
    benchmark.group = f"CIG-RL training, {STEPS} env steps"
    benchmark.extra_info.update(target_ratio=2.0)
    model = _model(*IMPLS[impl])
    benchmark.pedantic(model.learn, args=(STEPS,), kwargs={"reset_num_timesteps": False}, rounds=8, iterations=1,
                       warmup_rounds=1)
