"""Training env steps per second of every learned planner's default, on one core, measured in one run,
and what the trainings of Tables III-V cost at ``short`` and at ``paper`` (docs/performance.md).

For each agent: its own training env (env1 unless ``--env``; the ``short`` profile's full 2,000-particle
filter and 300-step limit), its model as ``ste-bench train`` builds it, a warm-up past a
``learning_starts`` of 300 steps (so every timed step takes its gradient steps as the training would),
then ``--rounds`` timed rounds of ``model.learn(--steps)``; the rate is steps / median round.  The
agents are timed in turn, round by round (agent A round 1, agent B round 1, ...), so a load change
on the machine stretches every agent alike.  ``cig_rl [SB3 step]`` is CIG-RL's default with SB3's own
``SAC.train`` and rollout action (the reference of the training benchmark's ratio).

The costs: one training = the profile's env steps / the agent's rate (``short``: 150,000 steps;
``paper``: 80,000 episodes x the mean episode length of the committed ``short`` trainings of that agent
and env, the length its training episodes actually had).  Every learned training cell of Tables III,
IV and V in ``paper_tables/specs/paper.toml`` (each env and seed a training) is summed per table; a
CIG-RL variant is charged CIG-RL's rate (the ablations without curiosity train a little faster).

Writes ``results/training_rates.tsv`` (agent, env steps/s, ms/step, rounds) and prints the tables.

    NUMBA_NUM_THREADS=1 .venv/bin/python scripts/training_rates.py [--rounds 5] [--steps 200]

Run it on a quiet machine: a second job on the cores stretches every figure.
"""

from __future__ import annotations

import argparse
import functools
import json
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

AGENTS = ("pc_dqn", "mvg_rddpg", "agdc", "aid_rl", "gmm_ig_rl", "cig_rl")
SB3_REFERENCE = "cig_rl [SB3 step]"
WARMUP_STARTS = 300


def build(agent: str, env_name: str, sb3_step: bool = False):
    """The agent's default model on its training env, warmed up past its first gradient steps."""
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ste_bench.agents.common.binding import training_env
    from ste_bench.agents.common.profiles import get_profile
    from ste_bench.envs import load_env
    from ste_bench.registry import planner_class

    profile = get_profile("short")
    trainer = planner_class(agent)()
    env = training_env(trainer, load_env(env_name), profile)
    gym_env = trainer.make_env(env, 124)
    model = trainer.build_model(DummyVecEnv([lambda: gym_env]), profile, seed=0)
    if sb3_step:  # SB3's own gradient step and rollout action
        model.lean_update = False
        model._sample_action = functools.partial(SAC._sample_action, model)
    model.learning_starts = WARMUP_STARTS
    model.learn(total_timesteps=2 * WARMUP_STARTS)
    return model


def env_alone_rate(agent: str, env_name: str, steps: int) -> float:
    """Env steps/s of the agent's training env alone (random actions of its action space, no learner):
    the part of a training step that several env workers could share out (Amdahl's bound below)."""
    from ste_bench.agents.common.binding import training_env
    from ste_bench.agents.common.profiles import get_profile
    from ste_bench.envs import load_env
    from ste_bench.registry import planner_class

    trainer = planner_class(agent)()
    env = trainer.make_env(training_env(trainer, load_env(env_name), get_profile("short")), 125)
    env.action_space.seed(0)
    env.reset()
    t0 = time.perf_counter()
    for _ in range(steps):
        *_, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def measure(env_name: str, rounds: int, steps: int) -> dict[str, list[float]]:
    import torch

    torch.set_num_threads(1)
    models = {a: build(a, env_name) for a in AGENTS}
    models[SB3_REFERENCE] = build("cig_rl", env_name, sb3_step=True)
    times: dict[str, list[float]] = defaultdict(list)
    for r in range(rounds):
        for name, model in models.items():
            t0 = time.perf_counter()
            model.learn(total_timesteps=steps, reset_num_timesteps=False)
            times[name].append(time.perf_counter() - t0)
        print(f"round {r + 1}/{rounds} done", file=sys.stderr)
    return times


def episode_lengths() -> dict[tuple[str, str], float]:
    """Mean env steps per episode of the committed ``short`` default trainings, per (agent, env)."""
    out: dict[tuple[str, str], list[float]] = defaultdict(list)
    for path in sorted((ROOT / "results" / "train").glob("*/*/short-seed*/manifest.json")):
        m = json.loads(path.read_text())
        if m.get("variant", "default") == "default" and m.get("episodes"):
            out[(m["agent"], m["env"]["name"])].append(m["env_steps"] / m["episodes"])
    return {k: statistics.mean(v) for k, v in out.items()}


def costs(rates: dict[str, float], lengths: dict[tuple[str, str], float]) -> list[tuple[str, int, float, float]]:
    """(table, trainings, core-hours at short, core-hours at paper) for Tables III, IV, V of paper.toml;
    ``lengths``: ``episode_lengths()``."""
    from ste_bench.agents.common.profiles import get_profile
    from ste_bench.registry import planner_class
    from ste_bench.sweep.spec import load_spec

    spec = load_spec(ROOT / "paper_tables" / "specs" / "paper.toml")
    short, paper = get_profile("short"), get_profile("paper")
    per_table: dict[str, list] = defaultdict(lambda: [0, 0.0, 0.0])
    for cell in spec.cells:
        table = cell.table.split()[0]
        if table not in ("III", "IV", "V") or not planner_class(cell.planner).needs_training:
            continue
        if cell.out != "results":  # the stop-1 m and robustness rows re-score Table III's checkpoints
            continue
        rate = rates[cell.planner]
        length = lengths.get((cell.planner, cell.env), float(paper.max_steps))
        for _seed in cell.seeds:
            row = per_table[table]
            row[0] += 1
            row[1] += short.total_steps / rate / 3600
            row[2] += paper.max_episodes * length / rate / 3600
    return [(t, n, s, p) for t, (n, s, p) in sorted(per_table.items())]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", default="env1")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200, help="env steps per timed round")
    ap.add_argument("--out", default=str(ROOT / "results" / "training_rates.tsv"))
    args = ap.parse_args()
    times = measure(args.env, args.rounds, args.steps)
    rates = {name: args.steps / statistics.median(ts) for name, ts in times.items()}
    env_rates = {a: env_alone_rate(a, args.env, 5 * args.steps) for a in AGENTS}
    lines = ["agent\tenv\tenv_steps_per_s\tms_per_step\tmin_s\tmax_s\trounds\tsteps_per_round\tenv_alone_steps_per_s"
             "\tgit_commit"]
    from ste_bench import provenance

    commit = provenance.git_commit() or ""
    for name, ts in times.items():
        lines.append(f"{name}\t{args.env}\t{rates[name]:.1f}\t{1e3 / rates[name]:.2f}\t{min(ts):.3f}\t{max(ts):.3f}"
                     f"\t{len(ts)}\t{args.steps}\t{env_rates.get(name, float('nan')):.1f}\t{commit}")
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("| agent | env steps/s (one core) | ms per env step | of which the env alone, ms | "
          "bound with 16 env workers |\n|---|---|---|---|---|")
    for name in times:
        step_ms = 1e3 / rates[name]
        if name in env_rates:
            env_ms = min(1e3 / env_rates[name], step_ms)
            bound = step_ms / (step_ms - env_ms + env_ms / 16)  # Amdahl: the learner stays sequential
            extra = f"{env_ms:.1f} | {bound:.2f}x"
        else:
            extra = "- | -"
        print(f"| {name} | {rates[name]:.0f} | {step_ms:.1f} | {extra} |")
    print(f"\nCIG-RL lean step against SB3's step: {rates['cig_rl'] / rates[SB3_REFERENCE]:.2f}x env steps/s")
    lengths = episode_lengths()
    print("\n| agent | one `short` training, core-h | mean steps per episode (env1 / env2) | one `paper` training, "
          "core-h (env1 / env2) |\n|---|---|---|---|")
    from ste_bench.agents.common.profiles import get_profile

    paper = get_profile("paper")
    for a in AGENTS:
        ls = [lengths.get((a, e), float(paper.max_steps)) for e in ("env1", "env2")]
        hours = [paper.max_episodes * n / rates[a] / 3600 for n in ls]
        print(f"| {a} | {150_000 / rates[a] / 3600:.2f} | {ls[0]:.0f} / {ls[1]:.0f} | "
              f"{hours[0]:.0f} / {hours[1]:.0f} |")
    print("\n| table | trainings | core-h at `short` | core-h at `paper` |\n|---|---|---|---|")
    for table, n, s, p in costs(rates, lengths):
        print(f"| {table} | {n} | {s:.1f} | {p:,.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
