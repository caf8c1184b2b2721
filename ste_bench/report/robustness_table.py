"""The robustness table of `make tables`: SR and MTD of each planner as the filter's plume model gets wrong.

Rows are the results folders found under ``results/robustness/<level>/<env>/`` (made by
``ste-bench sweep --spec paper_tables/specs/robustness.toml``) for the mismatch levels of
``sim.mismatch.LEVELS``, one row per folder name (``infotaxis``, ``infotaxis__h16``, ``cig_rl__short``,
...).  The level "none" is the planner's own folder under ``results/<env>/`` (the filter knows the
truth), restricted to the scenario ids its level folders hold, so every cell of a row is paired on the
same frozen scenarios.  A level cell is marked † when its SR differs from the same row's "none" at
p < 0.05 (two-sided exact McNemar test on the shared scenarios, ``metrics.paired_comparison``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..envs import load_env
from ..sim.mismatch import LEVELS, describe
from .results_catalog import Catalog, Folder
from .row_stats import StatsCache
from .table_render import DAGGER, MISSING, Ours, Row, Section, Table

ALPHA = 0.05
#: The catalogue's rule of each level ("none" reads the default folders).
LEVEL_RULES = {level: ("default" if level == "none" else f"robust_{level}") for level in LEVELS}


def _subset(f: Folder, ids: np.ndarray) -> Folder:
    """``f`` restricted to the scenario ids ``ids`` (a distinct ``rel``, so its statistics are its own)."""
    df = f.df[f.df["scenario_id"].isin(ids)].reset_index(drop=True)
    return dataclasses.replace(f, rel=f"{f.rel} (the {len(df)} scenarios of its mismatch rows)", df=df)


def _order_key(leaf: str, order: list[str]) -> tuple:
    head = leaf.split("__")[0]
    return (order.index(head) if head in order else len(order), leaf)


def robustness_leaves(cat: Catalog, envs: tuple[str, ...], planner_order: list[str]) -> list[str]:
    """The folder names with results at some mismatch level on some env, in the planners' order."""
    return sorted({f.leaf for env in envs for level in list(LEVELS)[1:] for f in cat.in_env(LEVEL_RULES[level], env)},
                  key=lambda s: _order_key(s, planner_order))


def level_folders(cat: Catalog, env: str, leaf: str) -> tuple[dict[str, Folder], Folder | None]:
    """(level -> folder, the folder without mismatch it was restricted from): the "none" entry is that
    folder restricted to the scenario ids of the level folders (absent when there is none)."""
    found = {lv: f for lv in list(LEVELS)[1:] if (f := cat.get(LEVEL_RULES[lv], env, leaf)) is not None}
    base = cat.get("default", env, leaf)
    if base is not None and found:
        ids = np.unique(np.concatenate([f.df["scenario_id"].to_numpy() for f in found.values()]))
        found = {"none": _subset(base, ids), **found}
    return found, base


def build(cat: Catalog, stats: StatsCache, envs: tuple[str, ...], planner_order: list[str],
          titles: dict[str, str]) -> tuple[Table, dict[str, Folder]]:
    """The table and the folders its cells rest on (its provenance)."""
    levels = list(LEVELS)
    used: dict[str, Folder] = {}
    leaves = robustness_leaves(cat, envs, planner_order)
    sec = Section(None)
    n_marked = n_tested = 0
    no_none = []
    for leaf in leaves:
        cells = []
        for env in envs:
            found, base = level_folders(cat, env, leaf)
            if base is not None and "none" in found:
                used[base.rel] = base
            elif found:
                no_none.append(f"`{env}/{leaf}`")
            row_cells = {}
            for metric in ("sr", "mtd"):
                for lv in levels:
                    f = found.get(lv)
                    if f is None:
                        row_cells[(metric, lv)] = Ours(None)
                        continue
                    if lv != "none":
                        used[f.rel] = f
                    est = getattr(stats.row((f,)), metric)
                    mark = ""
                    if metric == "sr" and lv != "none" and found.get("none") is not None:
                        b = found["none"]
                        c = stats.paired(f, b)
                        n_tested += 1
                        if c.n_shared > 0 and c.mcnemar_p < ALPHA:
                            mark, n_marked = DAGGER, n_marked + 1
                    row_cells[(metric, lv)] = Ours(est, 100.0 if metric == "sr" else 1.0, 1, mark,
                                                   count="n" if metric == "sr" else "succ.")
            cells += [row_cells[(m, lv)] for m in ("sr", "mtd") for lv in levels]
        sec.rows.append(Row(f"`{leaf}`", cells))
    cols = [f"SR (%), {lv}" for lv in levels] + [f"MTD (m), {lv}" for lv in levels]
    groups = [(titles.get(env, env), list(cols)) for env in envs]
    notes = [
        "How each planner degrades when the particle filter's plume model (and so every planner's, through "
        "`Task.plume`) is wrong while the readings come from the true plume (`ste_bench/sim/mismatch.py`, "
        "`docs/model_mismatch.md`).  Not in the paper, whose filter knows the true parameters.",
        "Levels (errors drawn per scenario, uniformly within ± the bound, from the scenario's own seed branch, "
        "so every planner meets the same wrong models): "
        + "; ".join(f"**{lv}**: {describe(load_env('env1').replace(**LEVELS[lv]))}" for lv in levels) + ".",
        "Folders: `results/robustness/<level>/<env>/<folder>` (`paper_tables/specs/robustness.toml`); the "
        "column *none* is the same planner's folder under `results/<env>/`, restricted to the scenario ids "
        "of its mismatch folders (the first frozen scenarios), so each row is paired scenario by scenario.  "
        "Learned planners are scored from their main checkpoints, trained without mismatch.",
        "Cells: value [95 % interval] n; SR Wilson, MTD over the successful episodes (succ. counts them), "
        "seeded bootstrap.",
        f"{DAGGER}: the SR differs from the same row's *none* at p < {ALPHA:g}, two-sided exact McNemar test on "
        f"the shared scenarios ({n_marked} of {n_tested} level cells marked).",
    ]
    if no_none:
        notes.append("No folder without mismatch for " + ", ".join(no_none) + ": its *none* cells are empty.")
    if any(isinstance(c, Ours) and c.est is None for r in sec.rows for c in r.cells):
        notes.append(f"{MISSING}: no results at that level yet.")
    if not sec.rows:
        notes.append("No results under a mismatch level yet: run `ste-bench sweep --spec "
                     "paper_tables/specs/robustness.toml`.")
    skipped = [n for n in cat.notes if n.startswith("`robustness/") or "model mismatch" in n]
    notes += [f"Skipped: {n}" for n in skipped]
    table = Table("robustness", "Robustness to model mismatch: SR and MTD as the filter's plume model gets wrong",
                  "SR (%) and MTD (m) per environment at each mismatch level (ours only; the paper has no such "
                  "table).", groups, [sec], notes)
    return table, used
