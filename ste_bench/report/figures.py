"""The paper's figures from ``results/`` (``ste-bench figures``, ``make figures``), as PNG and PDF.

=========  =====================================================================================
fig4       gas reading maps at sigma_env = 0.2, 0.4, 0.5 (the paper's Fig. 4): Eq. 1 plus the noise
           of Eq. 2, one reading per 1 m cell of the 60 m x 60 m area, for the fixed plume ``FIG4_*``
fig5       training success rate per DRL agent and env, mean and range over training seeds (Fig. 5)
fig6       one CIG-RL episode on env2 from the committed checkpoint (Fig. 6): frozen scenario
           ``FIG6_SCENARIO``, readings as circles sized by concentration, the final belief
fig7       CIG-RL's auxiliary reward during training, env1 and env2 (Fig. 7)
fig1b      trajectories of Infotaxis, MVG-RDDPG and CIG-RL on real_a (Fig. 1b): frozen scenario
           ``FIG1B_SCENARIO``; a learned planner is drawn when a checkpoint exists at
           ``results/train/real_a/<agent>/<profile>-seed0``, else its panel says what is missing
robustness SR against the model-mismatch level, one line per planner, a panel per env (not in the
           paper): the cells of the robustness table (``robustness_table``), read from ``results/``
=========  =====================================================================================

Every figure is deterministic: the maps use a fixed noise seed, the episodes are frozen-set scenarios
(their noise, filter and planner streams come from the scenario's ``episode_seed``), and the PDFs carry
no creation date, so regenerating from the same results gives the same files.  Nothing here trains;
an episode is simulated through ``runner.trace.trace_episode``, the runner's own loop.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..envs import load_env
from ..sim.plume import PlumeParams, concentration_at
from ..sim.sensor import SensorModel
from . import training_curves as tc
from ._mpl import pyplot, save_both
from .episode_plot import (
    draw_episode,
    legend_handles,
    outcome_text,
    reading_scale,
    set_area,
    zoom_inset,
    zoom_width,
)

# ----------------------------------------------------------------------------- the documented choices

#: Fig. 4's plume: the midpoint of every Table I range (q, D, tau, V), the wind toward -y (chi = 0),
#: the source 10 m below the top edge so the plume crosses the area.
FIG4_SOURCE = (30.0, 50.0)
FIG4_Q = 1750.0
FIG4_PLUME = PlumeParams(D=8.0, tau=800.0, V=2.5, chi=0.0)
#: Fig. 4's panels: (sigma_env, the preset whose beta is used); None = that preset's own sigma_env.
#: 0.2 is the level of MVG-RDDPG and AGDC (Sec. V-A), shown with env1's beta; 0.4 and 0.5 are env1 and
#: env2 (Table I).
FIG4_LEVELS = ((0.2, "env1"), (None, "env1"), (None, "env2"))
#: Fig. 4's grid: one reading at the centre of every 1 m x 1 m cell.
FIG4_CELL = 1.0
#: Seed of Fig. 4's noise; every panel uses the same draws, so the panels differ only in noise level.
FIG4_SEED = 4
#: Fig. 4's colour range, mg/m^3: readings beyond it are drawn at its ends (near the source they reach
#: ~170), so the plume's tail and the noise around it stay visible.
FIG4_RANGE = (-1.5, 3.0)

#: Fig. 6: frozen env2 scenario 18, one the committed short-profile seed-0 model solves in a typical
#: number of steps (95; it solves 191 of the 1,000 frozen env2 scenarios).
FIG6_SCENARIO = 18
FIG6_CHECKPOINT = ("train", "env2", "cig_rl", "short-seed0")

#: Fig. 1b: frozen real_a scenario 0 (start (0, 0), source (4, 8), its plume drawn from real_a's ranges).
FIG1B_SCENARIO = 0
#: Fig. 1b's planners: (label, registered name); learned ones are looked up under results/train/real_a.
FIG1B_PLANNERS = (("Infotaxis", "infotaxis"), ("MVG-RDDPG", "mvg_rddpg"), ("CIG-RL", "cig_rl"))
#: Profiles tried for a checkpoint ``<profile>-seed0``, most trained first; then any other profile.
PROFILE_ORDER = ("paper", "short")
#: Training profiles of the CIG-RL study's screens, left out of Figs. 5 and 7 (drawn by scripts/study_curves.py).
STUDY_PROFILES = ("screen",)

#: Rolling window (training episodes) of the training curves.
TRAIN_WINDOW = 100


@dataclass(frozen=True)
class Figure:
    """One written figure: its name, files and a caption saying what it shows and what is missing."""

    name: str
    paths: tuple[Path, ...]
    caption: str


# ----------------------------------------------------------------------------- Fig. 4


def reading_map(sigma_env: float, beta: float, seed: int = FIG4_SEED, cell: float = FIG4_CELL,
                area=(0.0, 60.0, 0.0, 60.0)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Simulated readings (Eq. 1 + Eq. 2) of Fig. 4's plume at the centre of every ``cell`` m cell of
    ``area``: returns the cell edges in x and y (m) and the readings (ny, nx), row j = y cell j."""
    x0, x1, y0, y1 = area
    xe, ye = np.arange(x0, x1 + cell / 2, cell), np.arange(y0, y1 + cell / 2, cell)
    xc, yc = (xe[:-1] + xe[1:]) / 2, (ye[:-1] + ye[1:]) / 2
    k = FIG4_PLUME.constants()
    sensor = SensorModel(sigma_env=sigma_env, beta=beta)
    rng = np.random.default_rng(seed)
    z = np.empty((yc.size, xc.size))
    for j, y in enumerate(yc):
        for i, x in enumerate(xc):
            c = float(concentration_at(float(x), float(y), FIG4_SOURCE[0], FIG4_SOURCE[1], FIG4_Q, k))
            z[j, i] = sensor.sample(c, rng)
    return xe, ye, z


def fig4_reading_maps(results: Path, out_dir: Path) -> Figure:
    plt = pyplot()
    env1, env2 = load_env("env1"), load_env("env2")
    envs = {"env1": env1, "env2": env2}
    fig, axes = plt.subplots(1, 3, figsize=(10.2, 3.55), constrained_layout=True)
    mesh = None
    for ax, (level, preset), letter in zip(axes, FIG4_LEVELS, "abc", strict=True):
        sigma = envs[preset].sigma_env if level is None else float(level)
        beta = envs[preset].beta
        xe, ye, z = reading_map(sigma, beta, area=env1.area)
        mesh = ax.pcolormesh(xe, ye, z, cmap="viridis", vmin=FIG4_RANGE[0], vmax=FIG4_RANGE[1], rasterized=True)
        ax.plot([FIG4_SOURCE[0]], [FIG4_SOURCE[1]], marker="*", ms=10, color="gold", mec="k", mew=0.6, ls="none")
        ax.set_title(f"({letter}) \u03c3$_{{env}}$ = {sigma:g}, \u03b2 = {beta:g}")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
    axes[0].set_ylabel("y (m)")
    fig.colorbar(mesh, ax=axes, shrink=0.85, extend="both", label="reading z (mg/m\u00b3)")
    p = FIG4_PLUME
    caption = (f"Gas reading maps under environmental noise sigma_env = 0.2, {env1.sigma_env:g} (env1) and "
               f"{env2.sigma_env:g} (env2), the paper's Fig. 4: one simulated reading (Eq. 1 + Eq. 2) at the "
               f"centre of every {FIG4_CELL:g} m cell of the 60 m x 60 m area.  Plume: source (star) at "
               f"({FIG4_SOURCE[0]:g}, {FIG4_SOURCE[1]:g}) m, q = {FIG4_Q:g} mg/s, D = {p.D:g} m^2/s, "
               f"tau = {p.tau:g} s, V = {p.V:g} m/s toward -y (the midpoints of Table I's ranges); beta = "
               f"{env1.beta:g} (env1's) in (a) and (b), {env2.beta:g} (env2's) in (c); the same noise draws "
               f"(seed {FIG4_SEED}) in every panel.  Colours clipped to [{FIG4_RANGE[0]:g}, {FIG4_RANGE[1]:g}] "
               "mg/m^3 (readings near the source reach ~170).")
    return Figure("fig4", tuple(save_both(fig, out_dir / "fig4_reading_maps")), caption)


# ----------------------------------------------------------------------------- Figs. 5 and 7


#: The paper's DRL planners (Table III) by registry name, as the captions name them.
_PAPER_DRL = {"pc_dqn": "PC-DQN", "mvg_rddpg": "MVG-RDDPG", "agdc": "AGDC", "aid_rl": "AID-RL",
              "gmm_ig_rl": "GMM IG-RL", "cig_rl": "CIG-RL"}


def _missing_drl_note(runs) -> str:
    """Which of the paper's DRL planners have no training curve here, and why (not registered yet, or
    registered but not trained under ``results/train``)."""
    from ..registry import registered

    known = registered()
    trained = {r.base_agent for r in runs}
    missing = [k for k in _PAPER_DRL if k not in trained]
    if not missing:
        return ""
    absent = [_PAPER_DRL[k] for k in missing if k not in known]
    untrained = [_PAPER_DRL[k] for k in missing if k in known]
    parts = []
    if absent:
        parts.append(f"not implemented yet: {', '.join(absent)}")
    if untrained:
        parts.append(f"implemented, no training folder yet: {', '.join(untrained)}")
    return "  The paper's other DRL planners: " + "; ".join(parts) + "; each appears when its training folder exists."


def _paper_runs(results: Path) -> list[tc.TrainingRun]:
    """The training runs Figs. 5 and 7 draw: every one but those of the CIG-RL study's screening
    profile (``STUDY_PROFILES``), whose many arms have their own figure (scripts/study_curves.py,
    docs/cig_rl_study.md)."""
    return [r for r in tc.find_training_runs(results / "train") if r.profile not in STUDY_PROFILES]


def _study_note() -> str:
    return (f"  Runs of the CIG-RL study's {', '.join(STUDY_PROFILES)} profile are left out: their curves are in "
            "docs/figures/cig_rl_study_training_sr.png (scripts/study_curves.py).")


def fig5_training_success(results: Path, out_dir: Path) -> Figure:
    runs = _paper_runs(results)
    paths = tc.plot_seed_curves(runs, "success_rate", f"training SR (%), rolling {TRAIN_WINDOW} episodes",
                                out_dir / "fig5_training_success", window=TRAIN_WINDOW, scale=100.0,
                                note="SR in training: converged with the estimate within 3 m (the training "
                                     "radius); line: mean over seeds, band: min-max over seeds")
    caption = ("Success rate during training per DRL agent and env, the paper's Fig. 5: rolling mean over "
               f"{TRAIN_WINDOW} training episodes of the training criterion (converged within 3 m), against "
               "env steps; the line is the mean over training seeds and the band their min-max range.  "
               + _runs_summary(runs)
               + ("  The short profile is ~1 % of the paper's 80,000 training episodes." if any(
                   r.profile == "short" for r in runs) else "")
               + _missing_drl_note(runs) + _study_note())
    return Figure("fig5", tuple(paths), caption)


def fig7_auxiliary_reward(results: Path, out_dir: Path) -> Figure:
    runs = [r for r in _paper_runs(results)
            if r.base_agent == "cig_rl" and np.isfinite(r.log["r_a_mean"].to_numpy(dtype=float)).any()]
    paths = tc.plot_seed_curves(runs, "r_a", "auxiliary reward r$_a$ (log scale)",
                                out_dir / "fig7_auxiliary_reward", window=TRAIN_WINDOW, log_y=True,
                                note=f"r_a = the curiosity module's forward loss, mean over each episode's batches, "
                                     f"rolling {TRAIN_WINDOW} episodes; band: min-max over seeds")
    caption = ("CIG-RL's auxiliary (curiosity) reward during training, the paper's Fig. 7: the r_a_mean column "
               f"of the training logs (the forward-model loss), rolling mean over {TRAIN_WINDOW} episodes, log "
               "scale, from the start of learning.  " + _runs_summary(runs)
               + "  Variants without curiosity have no auxiliary reward and are left out." + _study_note())
    return Figure("fig7", tuple(paths), caption)


def fig_robustness(results: Path, out_dir: Path) -> Figure:
    from ..sim.mismatch import LEVELS
    from .results_catalog import scan
    from .robustness_table import level_folders, robustness_leaves
    from .row_stats import RowStats

    envs = ("env1", "env2")
    cat = scan(results, envs)
    order = ["infotaxis", "entrotaxis", "pc_dqn", "mvg_rddpg", "agdc", "aid_rl", "gmm_ig_rl", "cig_rl",
             "random_heading", "head_to_estimate"]
    leaves = robustness_leaves(cat, envs, order)
    levels = list(LEVELS)
    plt = pyplot()
    fig, axes = plt.subplots(1, len(envs), figsize=(10.0, 4.2), sharey=True, squeeze=False)
    cmap = plt.get_cmap("tab20")
    for ax, env in zip(axes[0], envs, strict=True):
        for i, leaf in enumerate(leaves):
            found, _ = level_folders(cat, env, leaf)
            xs = [j for j, lv in enumerate(levels) if lv in found]
            if not xs:
                continue
            # none -> mild -> strong are ordered (a line); the meander is another kind of error (a point).
            for part, style in (([j for j in xs if levels[j] != "meander"], "-"),
                                ([j for j in xs if levels[j] == "meander"], "none")):
                if not part:
                    continue
                est = [RowStats((found[levels[j]],)).sr for j in part]
                y = [100 * e.value for e in est]
                err = [[100 * (e.value - e.lo) for e in est], [100 * (e.hi - e.value) for e in est]]
                ax.errorbar(part, y, yerr=err, marker="o", ms=4, capsize=2, lw=1.2, ls=style, color=cmap(i % 20),
                            label=leaf if style == "-" else None)
        ax.set_xticks(range(len(levels)), levels)
        ax.set_title(env)
        ax.set_xlabel("model mismatch level")
        ax.set_ylim(-2, 102)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("SR (%), 95 % Wilson interval")
    handles, labels = axes[0][0].get_legend_handles_labels()
    if not handles:
        handles, labels = axes[0][-1].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="center right", frameon=False, fontsize=7.5)
    fig.tight_layout(rect=(0, 0, 0.8, 1))
    caption = ("Success rate against the model-mismatch level (none, mild, strong, meander; "
               "`ste_bench/sim/mismatch.py`), one line per results folder, on the frozen scenarios of the "
               "robustness table (`paper_tables/robustness.md`, which states each level's errors); not in the "
               "paper.  " + (f"Drawn: {', '.join(leaves)}." if leaves else
                             "No results under a mismatch level yet (`ste-bench sweep --spec "
                             "paper_tables/specs/robustness.toml`)."))
    return Figure("robustness", tuple(save_both(fig, out_dir / "robustness_sr")), caption)


def _runs_summary(runs: list[tc.TrainingRun]) -> str:
    if not runs:
        return "No training logs were found (train with `ste-bench train`)."
    parts = []
    for env, lines in sorted(tc.group_runs(runs).items()):
        for (agent, profile), seeds in sorted(lines.items()):
            which = ", ".join(str(r.seed) for r in seeds)
            parts.append(f"{agent} on {env} ({profile} profile, seed{'s' if len(seeds) > 1 else ''} {which})")
    return "Drawn: " + "; ".join(parts) + "."


# ----------------------------------------------------------------------------- Figs. 6 and 1b (episodes)


def find_checkpoint(results: Path, env: str, agent: str, seed: int = 0) -> Path | None:
    """The conventional training folder ``results/train/<env>/<agent>/<profile>-seed<seed>`` holding a
    model.zip, trying ``PROFILE_ORDER`` first and then any other profile (sorted); None when none."""
    base = results / "train" / env / agent
    candidates = [base / f"{p}-seed{seed}" for p in PROFILE_ORDER]
    if base.is_dir():
        candidates += sorted(d for d in base.glob(f"*-seed{seed}") if d not in candidates)
    return next((d for d in candidates if (d / "model.zip").is_file()), None)


def _trace(agent: str, env_name: str, scenario_id: int, checkpoint: Path | None, snapshots: Sequence[int] | int):
    from ..registry import make_planner
    from ..runner.trace import trace_episode
    from ..sim.scenario import frozen_eval_scenarios

    env = load_env(env_name)
    config = {} if checkpoint is None else {"checkpoint": str(checkpoint)}
    return trace_episode(make_planner(agent, **config), env, frozen_eval_scenarios(env)[scenario_id],
                         snapshot_steps=snapshots)


def fig6_cig_rl_episode(results: Path, out_dir: Path) -> Figure:
    plt = pyplot()
    ckpt = results.joinpath(*FIG6_CHECKPOINT)
    fig, ax = plt.subplots(figsize=(6.6, 4.6))
    if (ckpt / "model.zip").is_file():
        t = _trace("cig_rl", "env2", FIG6_SCENARIO, ckpt, 1)
        scale = reading_scale(t.readings)
        draw_episode(ax, t, scale=scale, legend=False,
                     title=f"CIG-RL ({FIG6_CHECKPOINT[-1]}) on env2, scenario {FIG6_SCENARIO}:\n{outcome_text(t)}")
        half = zoom_width(t, t.steps)
        if half is not None:
            zoom_inset(ax, t, t.steps, half)
        handles, labels = legend_handles(ax, scale, " mg/m\u00b3")
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.03, 1.0), borderaxespad=0, frameon=False,
                  labelspacing=1.0)
        what = f"{outcome_text(t)}."
    else:
        _missing(ax, load_env("env2").area, f"no checkpoint at {ckpt}")
        what = f"MISSING: no checkpoint at {ckpt}."
    fig.tight_layout()
    caption = (f"An illustrative CIG-RL run on env2 (sigma_env = 0.5, beta = 0.4), the paper's Fig. 6: the "
               f"committed checkpoint {ckpt} on frozen env2 scenario {FIG6_SCENARIO}; "
               f"{what}  Red circles: readings, area growing with the reading (larger = higher "
               "concentration); blue dots: the particles at the end; the estimate (weighted particle mean), the "
               "true source with the 1 m success radius (dashed), the start and the downwind direction.  The "
               "inset zooms on the final belief.  The checkpoint is trained with ~1 % of the paper's budget.")
    return Figure("fig6", tuple(save_both(fig, out_dir / "fig6_cig_rl_episode_env2")), caption)


def fig1b_real_a_trajectories(results: Path, out_dir: Path) -> Figure:
    from ..registry import planner_class, registered

    plt = pyplot()
    env = load_env("real_a")
    fig, axes = plt.subplots(1, len(FIG1B_PLANNERS), figsize=(3.3 * len(FIG1B_PLANNERS) + 1.2, 3.9), squeeze=False)
    drawn, missing, traces = [], [], []
    for (label, agent), ax in zip(FIG1B_PLANNERS, axes[0], strict=True):
        reason, ckpt = None, None
        if agent not in registered():
            reason = f"{label}: not implemented in ste-bench yet\n(no planner '{agent}' registered)"
        elif planner_class(agent).needs_training:
            ckpt = find_checkpoint(results, env.name, agent)
            if ckpt is None:
                reason = (f"{label}: no checkpoint at\nresults/train/real_a/{agent}/\n<profile>-seed0\n"
                          f"(ste-bench train --agent {agent}\n--env real_a)")
        if reason is not None:
            _missing(ax, env.area, reason)
            ax.set_title(label)
            missing.append(" ".join(reason.replace("/\n", "/").split()))
            continue
        t = _trace(agent, env.name, FIG1B_SCENARIO, ckpt, 1)
        traces.append((ax, label, ckpt, t))
    scale = max((reading_scale(t.readings) for *_, t in traces), default=1.0)
    for ax, label, ckpt, t in traces:
        draw_episode(ax, t, scale=scale, legend=False,
                     title=f"{label}{f' ({ckpt.name})' if ckpt else ''}\n{t.row['reason']}, {t.row['steps']} steps, "
                           f"error {t.row['error_m']:.2f} m")
        drawn.append(f"{label}{f' ({ckpt})' if ckpt else ''}: {outcome_text(t)}")
    for ax in axes[0][1:]:
        ax.set_ylabel("")
    if traces:
        handles, labels = legend_handles(traces[-1][0], scale, " ppm")
        fig.legend(handles, labels, loc="center right", frameon=False, labelspacing=1.0)
    fig.tight_layout(rect=(0, 0, 0.85, 1))
    caption = (f"Search trajectories on real_a, the simulated twin of the paper's real environment A (8 m x 8 m, "
               f"start (0, 0), source (4, 8) releasing toward -y), the paper's Fig. 1b: frozen real_a scenario "
               f"{FIG1B_SCENARIO}, the same scenario (plume, noise) for every planner.  Drawn: "
               + ("; ".join(drawn) or "none") + ".  Missing: " + ("; ".join(missing) or "none") + ".  Readings "
               "in ppm (circles), particles at the end.  Learned planners are drawn automatically once a "
               "checkpoint exists at results/train/real_a/<agent>/<profile>-seed0.")
    return Figure("fig1b", tuple(save_both(fig, out_dir / "fig1b_real_a_trajectories")), caption)


def _missing(ax, area, text: str) -> None:
    set_area(ax, area)
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=7.5, color="0.35")


# ----------------------------------------------------------------------------- all of them

#: name -> function(results, out_dir) -> Figure, in the paper's order.
def fig_learning_curves(results: Path, out_dir: Path) -> Figure:
    from .learning_curves import plot_learning_curves
    from .tables import load_paper

    numbers = Path(__file__).resolve().parents[2] / "paper_tables" / "paper_numbers.toml"  # the checkout's
    paper = load_paper(numbers).get("table3") if numbers.is_file() else None
    paths, drawn = plot_learning_curves(results, out_dir / "learning_curves", paper)
    caption = ("Validation SR against env steps (log axis), per learned agent (columns) and env (rows), not in the "
               "paper: each training's snapshots and final model scored greedily on 100 validation scenarios "
               "(eval branch, seed 7; `ste-bench curve`), the method's state and the information state "
               "(`info_obs`), line the mean over training seeds, band their min-max; horizontal lines: "
               "random_heading, head_to_estimate and Infotaxis on the same scenarios; star: the paper's "
               "Table III SR, drawn at 8M env steps for its 80,000 episodes.  " + drawn)
    return Figure("learning_curves", tuple(paths), caption)


FIGURES: dict[str, Callable[[Path, Path], Figure]] = {
    "fig1b": fig1b_real_a_trajectories,
    "fig4": fig4_reading_maps,
    "fig5": fig5_training_success,
    "fig6": fig6_cig_rl_episode,
    "fig7": fig7_auxiliary_reward,
    "robustness": fig_robustness,
    "learning_curves": fig_learning_curves,
}
INDEX_NAME = "README.md"


def make_figures(results: str | Path = "results", out: str | Path = "paper_tables/figures",
                 only: Sequence[str] | None = None) -> list[str]:
    """Write the figures (all, or those named in ``only``) into ``out``; with all of them, also the
    index ``out/README.md`` of their captions.  Returns one line per figure for the console.

    Raises:
        ValueError: an unknown figure name, or a ``results`` folder that does not exist.
    """
    results, out = Path(results), Path(out)
    names = list(FIGURES) if not only else list(dict.fromkeys(only))
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure {unknown[0]!r}: choose from {', '.join(FIGURES)}")
    if not results.is_dir():
        raise ValueError(f"results folder {results} does not exist; pass --results DIR (the root `ste-bench run` "
                         "and `ste-bench train` write into)")
    made = [FIGURES[name](results, out) for name in names]
    if not only:
        _write_index(out, made)
    return [f"{', '.join(str(p) for p in f.paths)}\n  {f.caption}" for f in made]


def _write_index(out: Path, figures: list[Figure]) -> None:
    lines = ["# Figures", "",
             "Generated by `make figures` (`ste-bench figures`) from `results/`; do not edit by hand.  Each figure "
             "is a PNG and a PDF; `ste_bench/report/figures.py` documents the fixed scenarios and choices.", ""]
    for f in sorted(figures, key=lambda f: list(FIGURES).index(f.name)):
        files = " · ".join(f"[{p.name}]({p.name})" for p in f.paths)
        lines += [f"## {f.name}: {files}", "", _wrap(f.caption), ""]
    (out / INDEX_NAME).write_text("\n".join(lines))


def _wrap(text: str, width: int = 110) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width=width, break_long_words=False, break_on_hyphens=False))
