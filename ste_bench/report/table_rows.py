"""The row rules of `make tables`: which results folders make which rows of each table, and the
constants those rules and the layouts (``table_layouts``) share: the paper's planners and their order,
the floors, the training profiles, the ablations, the eta grid, the envs, the explanatory rows and the
sections beyond the paper (the training-free planners and the information state), the output files,
the metrics a cell shows (``_Metric``) and the paired SR test of a row (``_Test``).

Rules (also stated in each table's notes and in the index):

* **Main row of a planner.**  A training-free planner: its folder ``<env>/<planner>``.  A learned
  planner: its folders ``<env>/<planner>__<profile>[-seedN]`` of the default training variant,
  trained on that env, of the best profile available in the order ``PROFILE_ORDER`` (paper > long >
  short); their seeds are pooled (two-level bootstrap) and each seed is listed below.  An ablation or
  eta variant's row of Tables IV-V follows the same rule within its variant.  Every other trained
  folder is an explanatory row of Table III.
* **Significance.**  A row's SR is marked † when it differs from the reference at p < 0.05.  The
  reference is CIG-RL's main row on the same env and stop rule.  The test depends on the row's seeds:
  a row of one results folder (a training-free planner, one training seed, a seed row) takes the
  two-sided exact McNemar test on the shared frozen scenarios (``metrics.paired_comparison``) against
  the reference's lowest training seed (one folder against one, paired scenario by scenario); a row
  pooled over 2 or more training seeds takes the seed-aware paired test against every seed of the
  reference (``metrics.paired_pooled_comparison``: the 95 % two-level paired bootstrap interval of the
  SR difference, resampling the training seeds of both and then the shared scenarios, excludes 0), so
  the spread between training seeds counts.  The reference itself is not tested.  The Markdown files
  list every test with its interval of the difference.
"""

from __future__ import annotations

from dataclasses import dataclass

from .metrics import Estimate
from .results_catalog import Folder

#: Table III's planners in the paper's order, with the paper's names.
PAPER_PLANNERS = (("infotaxis", "Infotaxis"), ("entrotaxis", "Entrotaxis"), ("pc_dqn", "PC-DQN"),
                  ("mvg_rddpg", "MVG-RDDPG"), ("agdc", "AGDC"), ("aid_rl", "AID-RL"),
                  ("gmm_ig_rl", "GMM IG-RL"), ("cig_rl", "CIG-RL"))
FLOORS = (("random_heading", "Random heading"), ("head_to_estimate", "Head to the estimate"))


@dataclass(frozen=True)
class LabelledRow:
    """A row of a labelled variant (never the paper's method), pooled like a main row: the folders of
    ``planner`` trained as ``variant`` whose name ends in ``leaf_suffix`` (its evaluation mode)."""

    title: str
    planner: str
    variant: str
    leaf_suffix: str

    def variant_ok(self, variant: str | None) -> bool:
        return variant == self.variant

    def leaf_ok(self, leaf: str) -> bool:
        return leaf.endswith(self.leaf_suffix)


#: The CIG-RL study's chosen labelled variant (docs/cig_rl_study.md), in README's Table III.
STUDY_ROW = LabelledRow("CIG-RL `imitate1+prev_move`, supervised by Infotaxis (a labelled variant, not the paper's "
                        "method; sampled + feasible)", "cig_rl", "imitate1+prev_move", "-stoch-feasible")
#: The explanatory rows' heading counts of Infotaxis and Entrotaxis (the paper's score 4): ``<key>__h<n>``.
MORE_HEADINGS = (8, 16)
#: The leaf suffix of a planner's row on the public code's reading grid: ``<key>__legacy_grid``.
LEGACY_GRID_LEAF = "legacy_grid"
#: Training budget profiles that can give a main row, best first.
PROFILE_ORDER = ("paper", "long", "short")
#: Table IV's rows in the paper's order (CIG-RL's training variants).
ABLATIONS = (("wo_curiosity_active", "w/o curiosity & active reward"), ("wo_curiosity", "w/o curiosity"),
             ("wo_active_reward", "w/o active reward"), ("wo_pf_variance", "w/o particle filter variance"),
             ("wo_decoupled", "w/o decoupled sampling"), ("default", "CIG-RL"))
#: Table V's eta grid; eta = 5 is CIG-RL's default (its main row).
ETAS = (0.5, 1.0, 2.5, 5.0, 10.0)
DEFAULT_ETA = 5.0
SIM_ENVS = ("env1", "env2")
REAL_ENVS = ("real_a", "real_b")
ENV_TITLES = {"env1": "Env 1", "env2": "Env 2", "real_a": "Env A (`real_a`)", "real_b": "Env B (`real_b`)"}
ALPHA = 0.05
LEGACY_GRID = "public code's reading grid (20 values over z ± 3σ)"
#: Table III's rows of learned planners trained (and scored) under their public code's own episode rules:
#: (planner, training variant, row name).  Each is pooled over its seeds like a main row.
SOURCE_RULES = (("mvg_rddpg", "park_env", "MVG-RDDPG, Park's env rules"), ("agdc", "shi_env", "AGDC, Shi's env rules"))
SOURCE_RULES_TITLE = "the public codes' own training rules (clip at the edge, their goal tests)"
#: Table III's rows of the rewards that were the defaults until the reward audit's aligned readings
#: the defaults (docs/learned_planners.md, section 3): (planner, training variant, row name), pooled over
#: their seeds like a main row.
FORMER_DEFAULTS = (("pc_dqn", "mi_x1", "PC-DQN, I weighted 1"), ("aid_rl", "mi_x1", "AID-RL, I weighted 1"),
                   ("gmm_ig_rl", "ig_x1", "GMM IG-RL, gain weighted 1"))
FORMER_LEAVES = frozenset(f"{key}__{variant}" for key, variant, _ in FORMER_DEFAULTS)
FORMER_DEFAULTS_TITLE = "the former default rewards (weight 1: the defaults before the reward audit's aligned readings)"
#: One line per fixed explanatory row of Table III (its folder leaf -> what the row is).
EXPLAINED_ROWS = {
    "random_heading": "a uniformly random heading each step, redrawn when its move would leave the area; the floor "
                      "of a planner that ignores the readings",
    "head_to_estimate": "a step toward the filter's current estimate (the weighted particle mean, 0.3 rad of "
                        "jitter); the floor of a planner that uses the belief but no information measure",
    **{f"{k}__h{n}": f"{name} scoring {n} candidate headings instead of the paper's 4 (the same reading grid and "
                     "candidate rule)" for k, name in (("infotaxis", "Infotaxis"), ("entrotaxis", "Entrotaxis"))
       for n in MORE_HEADINGS},
    "infotaxis__legacy_grid": "Infotaxis on the public code's 20 future-reading values, linspace(max(0, z - 3s), "
                              "z + 3s, 20) around the current reading z, scoring sum_j S_j (H(w) - H(w'_j)) with S_j "
                              "unnormalised (`belief.information`, \"Legacy reading grid\")",
    "entrotaxis__legacy_grid": "Entrotaxis on the same 20 values, scoring the entropy (log2) of S_j normalised over "
                               "them (`belief.information`, \"Legacy reading grid\")",
    "mvg_rddpg__park_env": "MVG-RDDPG trained under Park's gym_ste_v2 rules (`park_env`: the position clipped at the "
                           "edge with no border penalty, +100 at a normalised std below 0.05 with the estimate "
                           "within 8 m) and scored under the same clip rule, with the suite's stop rule and 1 m "
                           "success like every row (method card)",
    "agdc__shi_env": "AGDC trained under Shi's boundary rule (`shi_env`: the position clipped at the edge, no "
                     "penalty beyond the -1 of every step) and scored under the same clip rule (method card)",
    **{f"{k}__mi_x1": f"{name} with CIG-RL's Eq. 19 as written (I weighted 1), its default until the training "
                      "protocol; the "
                      "reward audit ranks `head_to_estimate` above Infotaxis under it, so the default weights I "
                      "by 30 (method card)" for k, name in (("pc_dqn", "PC-DQN"), ("aid_rl", "AID-RL"))},
    "gmm_ig_rl__ig_x1": "GMM IG-RL with its information gain weighted 1, its default until the training protocol; "
                        "the reward "
                        "audit ranks `head_to_estimate` above Infotaxis under it, so the default weights the gain "
                        "by 10 (method card)",
}
#: Training-free planners beyond the paper (Table III's section of their own): registry key and name,
#: each at the paper's 4 headings (its own folder) and at 16 (``__h16``), paired against Infotaxis at the
#: same heading count.
BEYOND = (("space_aware_infotaxis", "Space-aware infotaxis"), ("dcee", "DCEE"))
BEYOND_TITLE = "training-free planners beyond the paper"
BEYOND_HEADINGS = (4, 16)
EXPLAINED_ROWS.update({
    "space_aware_infotaxis": "space-aware infotaxis (Loisy & Eloy 2022): the candidate minimising the expected "
                             "log2(D + 2^(H-1) - 1/2) after the next reading, D the mean distance to the source in "
                             "moves, H the posterior particle weights' entropy in bits "
                             "(`baselines/space_aware_infotaxis.py`)",
    "dcee": "DCEE (Chen, Rhodes & Liu 2021): the candidate minimising the squared distance to the estimate plus the "
            "expected posterior position variance after the next reading (`baselines/dcee.py`)",
    **{f"{k}__h16": f"{name} scoring 16 candidate headings" for k, name in BEYOND},
})


#: Learned planners with the information state (Table III's section of their own): registry key and name
#: of each agent trained as ``INFO_VARIANT``, seeds pooled like a main row, paired against the agent's
#: default row, head_to_estimate and Infotaxis at the information state's 8 headings.
INFO_STATE = (("pc_dqn", "PC-DQN"), ("aid_rl", "AID-RL"), ("gmm_ig_rl", "GMM IG-RL"), ("agdc", "AGDC"),
              ("mvg_rddpg", "MVG-RDDPG"), ("cig_rl", "CIG-RL"))
INFO_VARIANT = "info_obs"
#: The second reading of a learned row: each seed's point with the best SR on the validation curve
#: (``curve.csv``, 100 validation scenarios), scored on the frozen set.
BEST_ON_VALIDATION = "best on validation"
INFO_HEADINGS = 8
INFO_STATE_TITLE = ("learned planners that see each heading's expected information (`info_obs`: the method's "
                    "state plus 8 headings' expected information; not the paper's states)")


def _beyond_leaf(key: str, n: int) -> str:
    return key if n == 4 else f"{key}__h{n}"


def _infotaxis_leaf(n: int) -> str:
    return "infotaxis" if n == 4 else f"infotaxis__h{n}"


FILES = ("table3", "table4", "table5", "table6", "stop_rule", "robustness")


def _fmt_g(x: float) -> str:
    return f"{x:g}"


def _eta_of(variant: str | None) -> float | None:
    if not variant or not variant.startswith("eta_"):
        return None
    try:
        return float(variant[4:])
    except ValueError:
        return None


@dataclass
class _Metric:
    key: str        # RowStats attribute
    title: str
    scale: float
    digits: int
    paper_key: str | None   # None: the paper has no such column (no paper cell beside ours)


SR = _Metric("sr", "SR (%)", 100.0, 1, "sr")
MTD = _Metric("mtd", "MTD (m)", 1.0, 1, "mtd")
SN = _Metric("sn", "SN", 1.0, 1, "sn")
#: Table III's second reading of SR: the final estimate within the success radius, declared or not.
SR_END = _Metric("sr_end", "SR at end (%)", 100.0, 1, None)
CT = _Metric("ct", "CT (ms)", 1e3, 2, "ct_ms")
#: Table III's share of moves that reverse the move before (``move_stats.py``), from replays of the row's
#: own episodes stored in ``<results>/move_stats.csv``; not a ``RowStats`` attribute
#: (``table_layouts.Builder.reversal``).
REV = _Metric("reversal", "Rev. (%)", 100.0, 1, None)


#: The two paired SR tests against the reference (module docstring), as the Markdown lists them.
MCNEMAR = "exact McNemar"
SEED_AWARE = "seed-aware (two-level paired bootstrap)"


@dataclass(frozen=True)
class _Test:
    """One paired SR test of a row (its folders) against the reference (its folders)."""

    row: tuple[Folder, ...]
    ref: tuple[Folder, ...]
    kind: str                      # MCNEMAR (one folder each) or SEED_AWARE (a row of 2+ seeds)
    n_shared: int
    sr_diff: Estimate              # row - reference, with the test's paired bootstrap interval
    marked: bool
    discordant: tuple[int, int] | None = None   # McNemar's (row only, reference only)
    p: float | None = None                      # McNemar's p
