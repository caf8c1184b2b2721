"""Measure the two rates that set a DRL training budget on this machine, one thread each:

* env steps/s of the training environment alone (CIG-RL's: filter update, GMM state, MI reward),
  random actions, the full 2,000-particle filter;
* SAC gradient steps/s alone (CIG-RL's learner: SAC + the curiosity update on each batch, batch 256,
  nets 256-64), on a buffer filled by those steps.

Usage: python scripts/training_rates.py [env] [n_env_steps] [n_grad_steps]
The combined rate of a real training (env step + gradient step per step) is in every training
manifest (``env_steps_per_s``).
"""

from __future__ import annotations

import sys
import time

import numpy as np
import torch
from stable_baselines3.common.vec_env import DummyVecEnv

from ste_bench.agents.cig_rl import CIGRL
from ste_bench.agents.common.profiles import get_profile
from ste_bench.envs import load_env


def main(env_name: str = "env1", n_env: int = 3000, n_grad: int = 1000) -> None:
    torch.set_num_threads(1)
    planner = CIGRL()
    env = planner.make_env(load_env(env_name), seed=123)
    rng = np.random.default_rng(0)
    env.reset()
    t0 = time.perf_counter()
    for _ in range(n_env):
        *_, term, trunc, _ = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        if term or trunc:
            env.reset()
    env_rate = n_env / (time.perf_counter() - t0)
    model = planner.build_model(DummyVecEnv([lambda: planner.make_env(load_env(env_name), seed=124)]),
                                get_profile("short"), seed=0)
    model.learn(total_timesteps=2 * 256)  # fills the buffer past one batch (random phase: no gradient steps)
    model.train(gradient_steps=20, batch_size=256)  # warm-up
    t0 = time.perf_counter()
    model.train(gradient_steps=n_grad, batch_size=256)
    grad_rate = n_grad / (time.perf_counter() - t0)
    print(f"{env_name}: env steps/s {env_rate:.0f} ({1e3 / env_rate:.2f} ms/step); "
          f"gradient steps/s {grad_rate:.0f} ({1e3 / grad_rate:.2f} ms/step, SAC + curiosity, batch 256); "
          f"torch threads {torch.get_num_threads()}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[0] if args else "env1", *(int(a) for a in args[1:3]))
