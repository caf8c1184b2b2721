"""``ste-bench audit``: does a learned planner's reward rank the behaviours the method means it to?

Before a training, drive reference behaviours through the agent's own training env (its encoder-free
dynamics, its reward, its wrappers, its boundary rule, the training profile's filter and step limit)
on validation scenarios, and measure what the reward pays each of them.  A reward that pays
``head_to_estimate`` more than Infotaxis teaches a policy to head to the estimate, whatever the learner.

Behaviours (``REFERENCE_BEHAVIOURS``): Infotaxis with 4 and with 16 headings, Entrotaxis,
``head_to_estimate``, ``random_heading``, and any trained checkpoint.  Each chooses a heading from the
training env's planner view (``STEEnv.planner_observation``, what the runner shows a planner); the
heading becomes the agent's action (``action_for``: a * pi = heading for a continuous heading, the
nearest of the agent's headings for a discrete set), so a 16-heading Infotaxis acts through an 8- or
4-heading agent as closely as that set allows.

Per behaviour, over the same scenarios (paired): the training-env success rate (the env's own
``is_success``: convergence or a stop within the training radius) with its Wilson interval, the
discounted return at the agent's gamma and the undiscounted return with bootstrap intervals, and the
undiscounted return split by reward term (``info["reward_terms"]``: each piece of the agent's reward,
the boundary penalty, the goal bonus).  Curiosity (CIG-RL's intrinsic r_a) is computed by the learner
from its own networks, not by the env, and is left out.  The ranking check reports the paired
difference of discounted returns, Infotaxis - head_to_estimate and head_to_estimate - random_heading,
with bootstrap intervals: the method's intent is met when both are above zero, intervals apart.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np

from .envs import EnvSpec
from .planner import STOP
from .registry import make_planner, planner_class
from .report.metrics import bootstrap_mean, success_rate
from .sim.scenario import Scenario, check_episode_count, sample_scenarios

#: (label, registered planner, config) of the reference behaviours, in the order they are reported.
REFERENCE_BEHAVIOURS: tuple[tuple[str, str, dict], ...] = (
    ("infotaxis", "infotaxis", {}),
    ("infotaxis_h16", "infotaxis", {"n_headings": 16}),
    ("entrotaxis", "entrotaxis", {}),
    ("head_to_estimate", "head_to_estimate", {}),
    ("random_heading", "random_heading", {}),
)
#: The ranking the reward of a learned STE planner should produce (paired differences reported).
RANKING = (("infotaxis", "head_to_estimate"), ("head_to_estimate", "random_heading"))


def action_for(actions, heading: float):
    """The agent's action whose heading is ``heading`` (rad), or the nearest one its set allows.

    ``ContinuousHeading``: a = wrap(heading) / pi in (-1, 1] (a = +1 is pi).  ``DiscreteHeadings(n)``:
    the index of the nearest of the n headings (ties to the lower index).  Any other set must offer
    ``action_for(heading)`` itself."""
    from .agents.common.actions import ContinuousHeading, DiscreteHeadings

    if isinstance(actions, ContinuousHeading):
        wrapped = math.remainder(float(heading), 2.0 * math.pi)
        return np.array([math.pi if wrapped == -math.pi else wrapped], dtype=np.float32) / np.float32(math.pi)
    if isinstance(actions, DiscreteHeadings):
        step = 2.0 * math.pi / actions.n
        return int(round(float(heading) / step)) % actions.n
    if hasattr(actions, "action_for"):
        return actions.action_for(heading)
    raise ValueError(f"the audit cannot turn a heading into an action of {type(actions).__name__}")


@dataclass
class EpisodeAudit:
    """One behaviour on one scenario in the training env."""

    scenario_id: int
    success: bool
    reason: str
    steps: int
    discounted: float
    undiscounted: float
    terms: dict[str, float] = field(default_factory=dict)


@dataclass
class BehaviourAudit:
    """One behaviour over every scenario of the audit."""

    label: str
    episodes: list[EpisodeAudit]

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(e, name) for e in self.episodes], dtype=float)

    def term_means(self) -> dict[str, float]:
        names = sorted({k for e in self.episodes for k in e.terms})
        return {k: float(np.mean([e.terms.get(k, 0.0) for e in self.episodes])) for k in names}


@dataclass
class AuditResult:
    agent: str
    variant: str
    env: str
    profile: str
    gamma: float
    seed: int
    behaviours: list[BehaviourAudit]

    def by_label(self) -> dict[str, BehaviourAudit]:
        return {b.label: b for b in self.behaviours}

    def ranking(self, n_boot: int = 2000) -> list[tuple[str, str, float, float, float]]:
        """(a, b, mean paired difference of discounted returns a - b, low, high) for ``RANKING``."""
        found = self.by_label()
        out = []
        for a, b in RANKING:
            if a in found and b in found:
                diff = found[a].column("discounted") - found[b].column("discounted")
                est = bootstrap_mean(diff, n_boot=n_boot)
                out.append((a, b, est.value, est.lo, est.hi))
        return out


def run_behaviour(trainer, env_spec: EnvSpec, scenarios: list[Scenario], label: str, planner, gamma: float,
                  progress: bool = False) -> BehaviourAudit:
    """``planner`` through ``trainer``'s training env on each scenario (see the module docstring)."""
    env = trainer.make_env(env_spec, 0)
    base = env.unwrapped
    actions = base.actions
    episodes = []
    for k, scenario in enumerate(scenarios):
        env.reset(options={"scenario": scenario})
        planner.reset(base.task, scenario.episode_rngs()[2])
        discounted = undiscounted = 0.0
        terms: dict[str, float] = {}
        t, done, info = 0, False, {}
        while not done:
            heading = planner.act(base.planner_observation())
            if heading is STOP:
                raise ValueError(f"{label} returned STOP; the audit drives behaviours that move")
            _, reward, terminated, truncated, info = env.step(action_for(actions, heading))
            discounted += gamma**t * float(reward)
            undiscounted += float(reward)
            for name, value in info.get("reward_terms", {}).items():
                terms[name] = terms.get(name, 0.0) + float(value)
            t += 1
            done = terminated or truncated
        episodes.append(EpisodeAudit(scenario.scenario_id, bool(info.get("is_success", False)),
                                     str(info.get("reason", "")), t, discounted, undiscounted, terms))
        if progress:
            print(f"\r  {label}: {k + 1}/{len(scenarios)}", end="", file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)
    return BehaviourAudit(label, episodes)


def _nested(overrides: dict) -> dict:
    """``{"reward.trace_floor": 1.0}`` -> ``{"reward": {"trace_floor": 1.0}}``."""
    out: dict = {}
    for dotted, value in overrides.items():
        node = out
        *path, last = dotted.split(".")
        for key in path:
            node = node.setdefault(key, {})
        node[last] = value
    return out


def audit(agent: str, env_spec: EnvSpec, variant: str = "default", profile: str = "short", seed: int = 7,
          episodes: int = 60, checkpoint: str | None = None, behaviours=REFERENCE_BEHAVIOURS,
          progress: bool = False, overrides: dict | None = None) -> AuditResult:
    """Audit ``agent``'s training reward (variant ``variant``) on ``episodes`` validation scenarios of
    ``env_spec`` (the eval branch drawn with ``seed``, never the frozen set), in the training env of
    ``profile`` (its particle count and step limit).  ``checkpoint`` adds that trained model as a
    behaviour (label ``checkpoint``).  ``overrides`` (``{"reward.trace_floor": 1.0}``: dotted field
    paths of the agent's config) audit a reading of the reward that no variant names yet, the way to
    search what a paper leaves open before a variant is made of it.

    Raises:
        ValueError: an unknown agent, variant or profile, a planner that is not learned, or a
            checkpoint of another agent, of another env or of an unfinished training.
    """
    from .agents.common.binding import training_env
    from .agents.common.profiles import get_profile

    cls = planner_class(agent)
    if not cls.needs_training:
        raise ValueError(f"{agent} is not a learned planner: the audit measures a training reward; choose one "
                         "of the learned planners (`ste-bench list`)")
    check_episode_count(episodes)
    if seed < 0:
        raise ValueError(f"--seed {seed} must be >= 0")
    prof = get_profile(profile)
    trainer = cls(variant=variant)
    if overrides:
        from .agents.common.configs import apply_overrides, check_config

        trainer.cfg = apply_overrides(trainer.cfg, _nested(overrides))
        check_config(trainer.cfg)
    gamma = float(trainer.cfg.gamma)
    train_env = training_env(trainer, env_spec, prof)  # the profile's filter and steps, the agent's rules
    scenarios = sample_scenarios(train_env, episodes, seed=seed)
    todo = [(label, make_planner(name, **config)) for label, name, config in behaviours]
    if checkpoint is not None:  # bound like `run`'s: another env's model or an unfinished training is refused
        from .agents.common.binding import bind_checkpoint

        bound = bind_checkpoint(checkpoint, env_spec.name, eval_env=env_spec)
        todo.append(("checkpoint", make_planner(agent, **bound.planner_config({}))))
    result = [run_behaviour(trainer, train_env, scenarios, label, planner, gamma, progress) for label, planner in todo]
    label = trainer.variant + "".join(f" {k}={v}" for k, v in sorted((overrides or {}).items()))
    return AuditResult(trainer.name, label, env_spec.name, prof.name, gamma, seed, result)


def to_dict(result: AuditResult) -> dict:
    """The audit as plain data (``--json``): per behaviour its SR, returns and term means with their
    intervals, and the ranking check."""
    rows = {}
    for b in result.behaviours:
        sr, disc, undisc = (success_rate(b.column("success").astype(bool)), bootstrap_mean(b.column("discounted")),
                            bootstrap_mean(b.column("undiscounted")))
        rows[b.label] = {"sr": [sr.value, sr.lo, sr.hi], "discounted": [disc.value, disc.lo, disc.hi],
                         "undiscounted": [undisc.value, undisc.lo, undisc.hi], "terms": b.term_means(),
                         "episodes": len(b.episodes)}
    return {"agent": result.agent, "variant": result.variant, "env": result.env, "profile": result.profile,
            "gamma": result.gamma, "seed": result.seed, "behaviours": rows,
            "ranking": [{"a": a, "b": b, "diff": [v, lo, hi]} for a, b, v, lo, hi in result.ranking()]}


def _ci(est, digits: int = 1) -> str:
    return f"{est.value:.{digits}f} [{est.lo:.{digits}f}, {est.hi:.{digits}f}]"


def to_markdown(result: AuditResult) -> str:
    """The audit as Markdown: one row per behaviour, the term split, the ranking check."""
    names = sorted({k for b in result.behaviours for k in b.term_means()})
    head = ["behaviour", "training-env SR %", f"discounted return (gamma {result.gamma:g})", "undiscounted return",
            *[f"{n} (undisc.)" for n in names]]
    lines = [f"Reward audit: `{result.agent}` variant `{result.variant}` on {result.env}, training env of the "
             f"`{result.profile}` profile, {len(result.behaviours[0].episodes)} validation scenarios (eval branch, "
             f"seed {result.seed}); 95 % intervals (Wilson for SR, bootstrap otherwise); curiosity (r_a) is the "
             "learner's, not the env's, and is left out.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for b in result.behaviours:
        sr = success_rate(b.column("success").astype(bool))
        terms = b.term_means()
        row = [f"`{b.label}`", f"{100 * sr.value:.1f} [{100 * sr.lo:.1f}, {100 * sr.hi:.1f}]",
               _ci(bootstrap_mean(b.column("discounted"))), _ci(bootstrap_mean(b.column("undiscounted"))),
               *[f"{terms.get(n, 0.0):.1f}" for n in names]]
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    for a, b, value, low, high in result.ranking():
        verdict = "ranks as intended" if low > 0 else ("ranks the other way" if high < 0 else "not resolved")
        lines.append(f"- discounted `{a}` - `{b}`: {value:+.1f} [{low:+.1f}, {high:+.1f}]: {verdict}")
    return "\n".join(lines) + "\n"


__all__ = ["REFERENCE_BEHAVIOURS", "AuditResult", "BehaviourAudit", "EpisodeAudit", "action_for", "audit",
           "run_behaviour", "to_dict", "to_markdown"]
