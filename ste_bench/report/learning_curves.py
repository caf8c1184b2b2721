"""The learning-curve figure: validation SR against env steps, per learned agent, state and env.

Reads every ``curve.csv`` that ``ste-bench curve`` wrote beside a training log
(``results/train/<env>/<agent>[__<variant>]/<profile>-seed<S>/curve.csv``), of the default state and of
the information state (``info_obs``); other variants are the study scripts' business.  Per (env, agent,
state) the line is the mean over training seeds at each env-step count and the band their min-max.
Horizontal lines: random_heading, head_to_estimate and Infotaxis on the same validation scenarios
(``results/validation/<env>/<planner>``, the first ``VALIDATION_EPISODES`` of the eval branch's seed
``VALIDATION_SEED``), when those folders exist.  The paper's Table III SR is a mark at its budget, 80,000
episodes, drawn at ``PAPER_STEPS`` env steps (the paper gives episodes, not steps; 100 steps per episode
is the length of a solved episode here).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ._mpl import pyplot, save_both

AGENTS = (("pc_dqn", "PC-DQN"), ("aid_rl", "AID-RL"), ("gmm_ig_rl", "GMM IG-RL"), ("agdc", "AGDC"),
          ("mvg_rddpg", "MVG-RDDPG"), ("cig_rl", "CIG-RL"))
STATES = (("default", "the method's state", "-"), ("info_obs", "information state (info_obs)", "--"))
REFERENCES = (("random_heading", "random heading", ":"), ("head_to_estimate", "head to the estimate", "-."),
              ("infotaxis", "Infotaxis (4 headings)", "-"))
ENVS = ("env1", "env2")
PAPER_STEPS = 80_000 * 100
#: The validation curve's files and scenarios (written by ``ste_bench.curve``, read here): per training
#: folder, ``CURVE_DIR/`` (a results folder per point) and ``CURVE_CSV`` (one row per point).
VALIDATION_SEED = 7
VALIDATION_EPISODES = 100
CURVE_DIR = "curve"
CURVE_CSV = "curve.csv"
CURVE_COLUMNS = ["env_steps", "final", "episodes", "successes", "sr", "sr_lo", "sr_hi", "mtd_m", "best", "model"]
_FOLDER = re.compile(r"(?P<profile>[a-z0-9_]+)-seed(?P<seed>[0-9]+)")


@dataclass(frozen=True)
class Curve:
    """The validation curve of one training folder."""

    env: str
    agent: str
    state: str
    profile: str
    seed: int
    points: pd.DataFrame  # curve.csv: env_steps, sr, ...


def find_curves(results: Path) -> list[Curve]:
    """Every curve.csv of a default or ``info_obs`` training under ``results/train``."""
    out = []
    states = {s for s, _, _ in STATES}
    agents = {a for a, _ in AGENTS}
    for path in sorted((Path(results) / "train").glob(f"*/*/*/{CURVE_CSV}")):
        folder, leaf, env = path.parent.name, path.parent.parent.name, path.parent.parent.parent.name
        agent, _, variant = leaf.partition("__")
        m = _FOLDER.fullmatch(folder)
        if m is None or agent not in agents or (variant or "default") not in states:
            continue
        points = pd.read_csv(path)
        if points.empty or not {"env_steps", "sr"} <= set(points.columns):
            continue
        out.append(Curve(env, agent, variant or "default", m["profile"], int(m["seed"]), points))
    return out


def seed_band(curves: list[Curve]) -> pd.DataFrame:
    """Per env-step count: mean, min and max SR over the seeds that have that point (columns
    env_steps, mean, lo, hi, n)."""
    frame = pd.concat([c.points[["env_steps", "sr"]] for c in curves])
    g = frame.groupby("env_steps")["sr"]
    return pd.DataFrame({"mean": g.mean(), "lo": g.min(), "hi": g.max(), "n": g.size()}).reset_index()


def _reference_sr(results: Path, env: str, planner: str) -> float | None:
    folder = Path(results) / "validation" / env / planner
    try:
        manifest = pd.read_json(folder / "manifest.json", typ="series")
        df = pd.read_csv(folder / "episodes.csv")
    except (OSError, ValueError):
        return None
    if manifest["config"].get("scenarios") != {"kind": "seed", "seed": VALIDATION_SEED}:
        return None
    df = df[df["scenario_id"] < VALIDATION_EPISODES]
    return float(df["success"].mean()) if len(df) == VALIDATION_EPISODES else None


def plot_learning_curves(results: Path, out_stem: Path, paper: dict | None = None) -> tuple[list[Path], str]:
    """Draw the figure (module docstring) to ``out_stem``.png/.pdf; returns the paths and a sentence on
    what it drew."""
    curves = find_curves(results)
    plt = pyplot()
    fig, axes = plt.subplots(len(ENVS), len(AGENTS), figsize=(3.0 * len(AGENTS), 2.8 * len(ENVS)), sharex=True,
                             sharey=True, squeeze=False)
    drawn = []
    for i, env in enumerate(ENVS):
        refs = {p: _reference_sr(results, env, p) for p, _, _ in REFERENCES}
        for j, (agent, name) in enumerate(AGENTS):
            ax = axes[i][j]
            for (planner, label, style), colour in zip(REFERENCES, ("0.6", "0.35", "0.1"), strict=True):
                if refs[planner] is not None:
                    ax.axhline(100 * refs[planner], ls=style, lw=0.9, color=colour, label=label)
            for (state, label, style), colour in zip(STATES, ("tab:blue", "tab:orange"), strict=True):
                mine = [c for c in curves if c.env == env and c.agent == agent and c.state == state]
                if not mine:
                    continue
                band = seed_band(mine)
                seeds = sorted({c.seed for c in mine})
                ax.plot(band["env_steps"], 100 * band["mean"], ls=style, marker="o", ms=2.5, color=colour,
                        label=f"{label}, {len(seeds)} seed{'s' if len(seeds) > 1 else ''}")
                ax.fill_between(band["env_steps"], 100 * band["lo"], 100 * band["hi"], color=colour, alpha=0.2, lw=0)
                drawn.append(f"{env} {agent} {state} (seeds {', '.join(map(str, seeds))}; "
                             f"to {int(band['env_steps'].max()):,} env steps)")
            p = ((paper or {}).get(env) or {}).get(agent) or {}
            if "sr" in p:
                ax.plot([PAPER_STEPS], [p["sr"]], marker="*", ms=9, color="crimson", ls="none",
                        label="the paper's SR (80,000 episodes)")
            ax.set_xscale("log")
            ax.set_ylim(-2, 102)
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(name)
            if j == 0:
                ax.set_ylabel(f"{env}: validation SR (%)")
            if i == len(ENVS) - 1:
                ax.set_xlabel("env steps")
    handles, labels = {}, {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            key = re.sub(r", \d+ seeds?$", "", lab)
            handles.setdefault(key, h)
            labels.setdefault(key, key)
    if handles:
        fig.legend(list(handles.values()), list(labels.values()), loc="lower center", ncol=6, frameon=False,
                   fontsize=8)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    text = ("Drawn: " + "; ".join(drawn) + ".") if drawn else \
        "No validation curve yet (`ste-bench curve results/train/<env>/<agent>/<profile>-seed<S>`)."
    return save_both(fig, out_stem), text


__all__ = ["CURVE_COLUMNS", "CURVE_CSV", "CURVE_DIR", "Curve", "VALIDATION_EPISODES", "VALIDATION_SEED", "find_curves",
           "plot_learning_curves", "seed_band"]
