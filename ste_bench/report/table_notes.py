"""The prose of the tables' notes, as data: what ``table_layouts`` puts under each table.

Each constant is one note; a ``{name}`` field is filled by ``str.format`` where the note is used
(a count, a symbol, a list of folders), so the layouts hold the rules that pick notes and the words
live here.
"""

from __future__ import annotations

#: Every table with our cells: what a cell holds.
CELLS = ("Our cells: value [95 % interval] n=episodes; for a learned planner also its training profile and "
         "seeds.  SR: Wilson interval.  MTD (and SN): mean over the successful episodes, n counts them, "
         "seeded percentile bootstrap (10,000 resamples).  A row pooled over training seeds gives the pooled "
         "value over all their episodes with a two-level bootstrap (seeds, then scenarios within each seed; "
         "`metrics.stratified_bootstrap_ratio`), and each seed's own values below it; with two or three "
         "seeds its seed level is coarse (with two, a resample holds seed 0 twice, seed 1 twice, or both).")
#: A table beside the paper's: {paper_table}.
PAPER = ("*paper*: the CIG-RL paper's {paper_table} (`paper_tables/paper_numbers.toml`), not ours; "
         "blank where the paper has no such row.")
#: The main-row rule: {profiles} (best first, joined by " > ").
MAIN_ROW = ("Main row of a learned planner: its folders `<planner>__<profile>[-seedN]` of the default "
            "training variant, trained on that env, of the best profile available in the order "
            "{profiles}; their seeds are pooled.")
#: A table with an empty cell: {missing}.
NO_RESULTS_YET = "{missing}: no results yet (the cell fills in when its results folder lands)."
#: The significance mark: {dagger}, {alpha}, {level} (the interval's %), {refs} (each env's reference).
SIGNIFICANCE = ("{dagger}: the SR differs from the reference at p < {alpha:g}.  "
                "A row of one results folder (a training-free planner, one training seed, a seed row): two-sided "
                "exact McNemar test on the discordant pairs of the shared frozen scenarios "
                "(`metrics.paired_comparison`), against the reference's lowest training seed.  A row pooled over 2 "
                "or more training seeds: the seed-aware paired test, against every seed of the reference "
                "(`metrics.paired_pooled_comparison`): marked when the {level:g} % two-level paired "
                "bootstrap interval of the SR difference (training seeds of the row and of the reference "
                "resampled, then the shared scenarios, the same for both) excludes 0.  Reference: CIG-RL's main "
                "row on the same env ({refs}).  The reference itself is not tested.")

# ---- Table III
#: Table III's notes after the cells' ones: {reversal_deg}, {missing}.
TABLE3 = (
    "Ours: 1,000 frozen evaluation scenarios per env, success = converged (position std < 0.1 m) with "
    "the estimate within 1 m (`docs/conventions.md`).  The paper trains every DRL planner for 80,000 "
    "episodes; our `short` profile is about 1 % of that, so a `short` row says what that budget buys.",
    "SR at end (not in the paper): the share of episodes whose final estimate lies within 1 m of the "
    "source, whether or not the filter converged (an episode that hit the step limit or left the area "
    "counts when its estimate is close; Wilson interval; seeds pooled as for SR).  A row far above its "
    "SR finds the source but does not bring the filter to the stop rule.",
    "Rev. (not in the paper): the share of moves that reverse the move before (a turn beyond "
    "{reversal_deg:g} degrees; `report/move_stats.py`), over the moves of n evenly spaced episodes of "
    "the row's folders (n in the cell), each replayed and checked against its committed row "
    "(`scripts/move_stats.py`, `results/move_stats.csv`); two-level bootstrap over seeds and episodes.  "
    "A memoryless policy that shuttles between two cells scores high; "
    "{missing} where the folder has not been measured on its current rows.",
    "Explanatory rows (docs/results.md, \"Explanatory rows\"), one line each:",
)
#: The information-state section: {variant}, {headings}.
INFO_STATE = ("`<agent>__{variant}`: the agent's own state, reward and learner, its observation "
              "extended by the expected information of the next reading at each of {headings} "
              "headings (Infotaxis's kernels; `agents/common/information_state.py`): a labelled "
              "variant, not the paper's method (docs/learned_planners.md).")
#: The information state's second reading: {best} (its name in the rows).
BEST_ON_VALIDATION = ("`<agent>__{variant}`, {best}: per training seed, the point of its validation curve (the "
                      "snapshots at 50,000 and 100,000 env steps and the final model; 100 validation scenarios of "
                      "the eval branch, seed 7, `curve.csv`) with the highest SR, scored on the frozen scenarios: "
                      "chosen on validation, never on the frozen set; a labelled second reading beside the final "
                      "model (docs/learned_planners.md).")
#: Table III's main rows trained before the protocol: {folders}.
PRE_PROTOCOL_MAIN = ("Rows from checkpoints trained before the training protocol (the move out of the area refused "
                     "in training and the episode ended `out_of_area` in evaluation; epsilon or action noise "
                     "over the first 10 % of the run; no heading mask), not yet retrained under it: "
                     "{folders} (docs/learned_planners.md, section 1).")

# ---- Tables IV and V
#: A variant table's row rule: {profiles}.
VARIANT_ROW = ("A variant's row: its folders `cig_rl__<variant>-<profile>[-seedN]` (training variant read "
               "from the manifest) of the best profile available, {profiles}; compare rows of the same "
               "profile only (see each cell's tag).")
#: A variant table's rows trained before the protocol: {folders}.
PRE_PROTOCOL_VARIANT = ("Rows from checkpoints trained before the training protocol (the move out of the area "
                        "refused in training and the episode ended `out_of_area` in evaluation), not yet "
                        "retrained under it: {folders}; against a reference trained under the protocol they "
                        "differ in the boundary rule as well as in the variant (docs/learned_planners.md, "
                        "section 1).")

# ---- Table VI
TWINS = ("Our `real_a` / `real_b` are simulated twins of the paper's 8 m x 8 m gym layouts (start (0, 0), 0.5 m "
         "steps, success within 0.5 m) with isotropic-plume parameters we chose (`ste_bench/envs/README.md`), "
         "scored on 1,000 frozen scenarios each; the paper's numbers are 10 real CO2 trials per layout, so "
         "the two are not the same experiment.")
STEP_NUMBER = ("SN: the paper's \"step number\", the steps a search took (the paper does not say whether failed "
               "trials count); ours is the mean number of steps over the successful episodes (n counts them), "
               "i.e. MTD / 0.5 m.")
#: The prediction mark: {double_dagger}.
PREDICTION = ("{double_dagger}: a prediction.  Our twins carry a model mismatch (the filter's plume is wrong, and "
              "the wind meanders: `ste_bench/envs/real_a.toml`, `docs/model_mismatch.md`) whose one scale was "
              "chosen on validation scenarios so that Infotaxis's SR on real_a matches the paper's 70 %; that "
              "cell (Infotaxis, Env A) is therefore fitted, not predicted, and every other SR cell, real_b's "
              "Infotaxis included, is a prediction of the calibrated twin.")
DECISION_TIME = ("CT: mean decision time per step in ms (every decision weighs the same; bootstrap over episodes).  "
                 "The paper's CT is on an NVIDIA Jetson Xavier NX; ours is one single-threaded worker process on "
                 "the CPU that ran the evaluation (`versions.platform` in each manifest), so only ratios between "
                 "our rows are comparable.")

# ---- the stop-rule table
#: {strict}, {loose}: the two rules' texts.
STOP_RULES = ("Every results folder present under both stop rules: the default ({strict}, the paper's \"standard "
              "deviation of the particle filter below 0.1\", folders `results/<env>/`) and a looser one ({loose}, "
              "`results/stop_1m/<env>/`, made with `--env-set convergence_threshold=1.0`; trained planners are "
              "evaluated from the same checkpoints, without retraining).  The rule of each folder is read from its "
              "manifest; a folder whose manifest disagrees with where it lies is skipped (listed below).")
RANKS = ("rank: by SR among the rows of this table on that env under that rule (= marks a tie).  The looser "
         "rule stops episodes earlier: MTD falls, an estimate declared earlier is more often outside the "
         "1 m success radius, and an episode that ran out of moves under the strict rule may now converge.")
#: {dagger}, {alpha}, {refs}.
STOP_RULE_SIGNIFICANCE = ("{dagger}: SR differs from the reference under the same rule at p < {alpha:g}, two-sided "
                          "exact McNemar test on the shared frozen scenarios (every row here is one results folder; "
                          "a row pooled over training seeds would take the seed-aware test of the other tables).  "
                          "Reference: CIG-RL's main row (lowest seed) under that rule ({refs}).")
#: {missing}.
STOP_RULE_MISSING = "{missing}: no results under one of the rules on that env."
STOP_RULE_EMPTY = "No planner has results under both rules yet."
