"""Dual control for exploitation and exploration, DCEE (Chen, Rhodes & Liu, Automatica 133:109851,
2021) on the particle belief.

Method card.

Public (the paper's abstract and its statement of the cost): at each step the source position is
estimated by Bayesian inference, and the control minimises the expected squared error between the
robot's next position and the estimate of the source that hypothesised measurements at that position
would give, with the current estimate as the prior.  Written out, for a next position p and the
posterior mean x_hat'_z after a hypothesised reading z,

    E_z[ ||p - x_hat'_z||^2 ] = ||p - x_hat||^2 + E_z[ tr Cov(x, y | b'_z) ],

(the law of total variance, x_hat = E_z[x_hat'_z] the current mean): the distance to the estimate
(exploitation) plus the expected posterior uncertainty of the source position (exploration), in m^2.
The paper implements it with a particle filter on a mobile robot; its extension to an unknown wind
adds the wind to the estimated state.

Ours:
* Candidates, feasibility and ties: the greedy candidate rule of ``baselines.greedy`` (n evenly spaced
  headings of one step; the paper's control set is the robot's next positions), score -cost.
* x_hat is the particles' weighted mean position (the estimate that makes the decomposition above
  exact; the filter's reported estimate is the same mean).
* The hypothesised readings: the decision's reading grid (``belief.reading_grid``), each cell weighted
  by its predictive probability pbar_j, exactly as Infotaxis averages over readings; b'_z is the
  reweighted belief (``belief.posterior``), before resampling.  E_z[tr Cov'] is computed as
  tr Cov - sum_j pbar_j |E'_j - x_hat|^2 (``expected_posterior_trace``).
* The covariance is of the position (x, y) only: the cost is a distance between positions, and q (the
  release rate, mg/s) has other units; the plume parameters are known here (the paper's unknown-wind
  extension does not apply).
No free constants: both terms are in m^2 and the paper weights them equally.

Why: DCEE is the STE line of the same group as Entrotaxis, and the one of its rules that trades
exploitation against exploration in closed form; it costs one posterior pass per candidate, like
Infotaxis.

Version history
* 1: first version.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..belief.posterior import expected_posterior_trace
from ..planner import Observation
from .greedy import GreedyCandidatePlanner
from .posterior_rules import PosteriorPlannerConfig


@dataclass(frozen=True)
class DCEEConfig(PosteriorPlannerConfig):
    """DCEE options: those of ``posterior_rules.PosteriorPlannerConfig``."""


def dcee_cost(candidates: np.ndarray, mean: np.ndarray, expected_trace: np.ndarray) -> np.ndarray:
    """(K,) ||p_k - x_hat||^2 + E_z[tr Cov(x, y | b'_z)] (m^2) for (K, 2) candidates, the (2,) current
    mean and the (K,) expected posterior traces."""
    d = np.asarray(candidates, dtype=np.float64) - np.asarray(mean)[None, :]
    return (d * d).sum(axis=1) + expected_trace


class DCEE(GreedyCandidatePlanner):
    """Move to the candidate minimising the squared distance to the estimate plus the expected
    posterior position variance (card above)."""

    name = "dcee"
    config_class = DCEEConfig

    def candidate_scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        """(K,) -cost of each feasible candidate, m^2 (higher is better, as the greedy rule wants)."""
        trace, mean = expected_posterior_trace(obs.belief, candidates, self.task.plume, self.task.sensor,
                                               n_cells=self.cfg.n_cells, k_sigma=self.cfg.k_sigma,
                                               spacing=self.cfg.spacing)
        return -dcee_cost(candidates, mean, trace)


__all__ = ["DCEE", "DCEEConfig", "dcee_cost"]
