"""Space-aware infotaxis (Loisy & Eloy, Proc. R. Soc. A 478:20220118, 2022) on the particle belief.

Method card.

Public (the paper and its code, OTTO's ``heuristicpolicy.py`` and policy docs): on a grid world, move
to the neighbour a minimising the expected value over the next observation of

    J(s') = log2( D(s') + 2^(H(s') - 1) - 1/2 ),   J(s_terminal) = 0,

with D(s') the belief's mean Manhattan distance from the agent to the source, in moves, and H(s') the
Shannon entropy (bits) of the belief over the source cell.  2^(H-1) - 1/2 = (2^H - 1) / 2 is the mean
number of moves to sweep 2^H equally likely cells, so D + 2^(H-1) - 1/2 estimates the moves still
needed: exploitation (D) and exploration (H) in one unit.  The terminal state is finding the source.

Ours (how the grid-world quantities map onto this suite's particle belief over (x, y, q)):
* Candidates, feasibility and ties: the greedy candidate rule of ``baselines.greedy`` (n evenly spaced
  headings, moves that leave the area excluded, rng tie-break); the score is -E[J].
* The next observation: one reading on the decision's reading grid, as for Infotaxis; b' is the
  reweighted belief w'_i ∝ w_i P_ij (``belief.posterior``), before resampling.
* D in moves: E'[||(x, y) - p||_2] / step_length, the Euclidean distance from the candidate p.  The
  Manhattan distance is the move count on OTTO's 4-neighbour lattice; here the heading set is 4, 8 or
  16 directions, and the Euclidean distance over the step is the move count along a free heading (the
  same for every heading count and offset).
* H: the entropy in bits of the posterior's particle weights, over (x, y, q) (``cell_size`` = 0, the default):
  the entropy whose expected drop is Infotaxis's score, so with D = 0 the rule is Infotaxis on a log2
  scale of 2^H.  OTTO's H is of a grid belief over source cells, and the literal mapping would bin
  the posterior's (x, y) marginal on cells of one move (``cell_size`` > 0 does that).  Chosen on validation
  scenarios (``--seed 7``, 100 of env1 / env2, SR %): cell_size 0 -> 100 / 96; 0.05 m -> 88 / 80;
  0.1 m -> 76 / 65; 0.5 m -> 43 / 26; 2 m (one move) -> 34 / 37.  Why the cells lose: this task ends
  when the position's std falls below 0.1 m, so a belief already inside one cell still has most of the
  search ahead while its binned H is 0, and the readings confound q with distance, so the q spread
  that a position marginal ignores is what keeps the position uncertain.
* The terminal belief: the episode ends when the filter converges (the task's stop rule,
  sqrt(tr Cov(x, y)) below ``convergence_threshold``), not when the agent reaches the source, so
  J = 0 where b' meets that rule.  Only ``position_std_m`` is supported (a task with another
  convergence metric is refused at ``reset``).
* A floor: J = log2(max(D + 2^(H-1) - 1/2, 1)).  On OTTO's lattice a non-terminal belief has D >= 1
  (the agent's own cell was just searched), so J >= 0 = J(terminal); the continuous D can fall below
  one move, and without the floor a non-terminal belief would cost less than a terminal one.
One choice made on validation (the cells of H, above); the move and the terminal rule are the task's.

Why: Loisy & Eloy measured it beating infotaxis on search time in most of their settings; on this
suite's task, where the episode ends on a converged estimate rather than on arrival, D still pulls the
searcher toward the likely source, where readings are strongest, and H toward where it is uncertain.

Version history
* 1: first version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..belief.posterior import cell_grid, space_aware_costs
from ..planner import Observation, Task
from .greedy import GreedyCandidatePlanner
from .posterior_rules import PosteriorPlannerConfig

#: The one convergence metric whose terminal test the planner evaluates (card, "The terminal belief").
TERMINAL_METRIC = "position_std_m"


#: Side of the entropy's square position cells, m; 0 = the entropy of the particle weights (card, "H";
#: chosen on validation scenarios).
DEFAULT_CELL_SIZE = 0.0


@dataclass(frozen=True)
class SpaceAwareInfotaxisConfig(PosteriorPlannerConfig):
    """Space-aware infotaxis options: those of ``posterior_rules.PosteriorPlannerConfig``, and

    Attributes:
        cell_size: 0 (default) for H = the entropy of the particle weights, or the side (m) of the
            square cells the position marginal is binned on (card, "H").
    """

    cell_size: float = DEFAULT_CELL_SIZE

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (isinstance(self.cell_size, (int, float)) and math.isfinite(self.cell_size) and self.cell_size >= 0):
            raise ValueError(f"cell_size={self.cell_size!r} must be 0 (the particle weights) or a finite number "
                             "> 0 (m)")


class SpaceAwareInfotaxis(GreedyCandidatePlanner):
    """Move to the candidate with the smallest expected log2(moves to the source + moves to search
    its uncertainty) after the next reading (card above)."""

    name = "space_aware_infotaxis"
    config_class = SpaceAwareInfotaxisConfig

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        if task.convergence_metric != TERMINAL_METRIC:
            raise ValueError(f"space_aware_infotaxis needs convergence_metric={TERMINAL_METRIC!r} for its "
                             f"terminal belief (got {task.convergence_metric!r}); run it on an env with that "
                             "stop rule")
        if not (math.isfinite(task.step_length) and task.step_length > 0):
            raise ValueError(f"step_length={task.step_length!r} must be > 0 (it is the unit of D)")
        cell_grid(task.area, float(self.cfg.cell_size))  # refuses a cell size too small for this area
        super().reset(task, rng)

    def candidate_scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        """(K,) -E[J] of each feasible candidate (higher is better, as the greedy rule wants)."""
        return -space_aware_costs(obs.belief, candidates, self.task.plume, self.task.sensor, self.task.area,
                                  float(self.cfg.cell_size), self.task.step_length, self.task.convergence_threshold,
                                  n_cells=self.cfg.n_cells, k_sigma=self.cfg.k_sigma, spacing=self.cfg.spacing)


__all__ = ["SpaceAwareInfotaxis", "SpaceAwareInfotaxisConfig"]
