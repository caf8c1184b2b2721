"""The information state: each candidate heading's expected information, added to a learned planner's
observation (the ``info_obs`` variant of every learned planner).

A model-free learner on a belief summary (a GMM, DBSCAN clusters, mean and spread) has to discover from
it which move is informative: what Infotaxis computes in one pass and what the training env already
computes for the reward's information term (I(p_{t+1}), Eq. 16); given it, the policy has to learn only
how to trade it against the distance and the stop (a probe on PC-DQN at ``short``: 94-95 % validation SR
against 28.5 % for its default state).  ``InformationState`` wraps any belief
encoder and appends, for each of K candidate headings h_k from the agent's position p,

    f_k = I(p + l (cos h_k, sin h_k)) / I_max,   k = 0..K-1,   and   f_K = I_max / log(n_cells),

where I is the mutual information between the source and the next reading there (Eq. IG, nats), from
``belief.information.information_scores`` (the kernels and the default reading grid Infotaxis uses,
``n_cells`` = 50 cells), and I_max the largest I over the feasible candidates.  A move that would leave
the area scores f_k = 0 and is not scored (as Infotaxis excludes it); with I_max ~ 0 (below
``MIN_INFORMATION``) every f_k is 0.
Scaled so: the first K values say which heading is best and by how much relative to the others, the last
how much there is to learn at all (I <= H(Z) <= log n_cells, so f_K lies in [0, 1]).

Layout: the wrapped encoder's belief part, then the K + 1 information values, then the position
(``encoders``' contract ``[b_t, p_t]``: the information values belong to b_t, so CIG-RL's curiosity module
sees them as part of the state).  The same object builds the observation in training (``STEEnv``) and in
evaluation (``SB3Planner.act``), from the filter's belief and the agent's position only.

Cost: one ``information_scores`` call per step, K candidates (about 1 ms for K = 8 and 2,000 particles).
"""

from __future__ import annotations

import math

import numpy as np

from ...belief.information import DEFAULT_N_CELLS, information_scores
from ...belief.view import BeliefView
from ...planner import Task
from .encoders import BeliefEncoder

#: I_max below this (nats) counts as none: on a collapsed belief the scores are quadrature round-off
#: (~1e-16), whose ratios would be noise in [0, 1].
MIN_INFORMATION = 1e-9


def evenly_spaced_headings(n: int) -> np.ndarray:
    """(n,) headings 2 pi k / n, radians (k = 0..n-1): the candidates of ``DiscreteHeadings(n)``."""
    return 2.0 * math.pi * np.arange(n) / n


def information_features(task: Task, belief: BeliefView, position, headings: np.ndarray,
                         n_cells: int = DEFAULT_N_CELLS) -> np.ndarray:
    """(K + 1,) the information values of the module docstring for the K ``headings`` (rad) from
    ``position`` (m): K values I_k / I_max (0 for a move that leaves the area), then I_max / log(n_cells)."""
    headings = np.asarray(headings, dtype=np.float64)
    out = np.zeros(headings.size + 1)
    landing = np.array([task.next_position(position, h) for h in headings], dtype=np.float64).reshape(-1, 2)
    inside = np.array([task.contains(px, py) for px, py in landing], dtype=bool)
    if not inside.any():
        return out
    _, mi, _ = information_scores(belief, landing[inside], task.plume, task.sensor, n_cells=n_cells)
    mi = np.maximum(mi, 0.0)  # quadrature round-off can leave -1e-16
    best = float(mi.max())
    if best > MIN_INFORMATION:
        out[:-1][inside] = mi / best
        out[-1] = min(best / math.log(n_cells), 1.0)
    return out


class InformationState(BeliefEncoder):
    """``base``'s observation with each candidate heading's expected information in its belief part.

    Args:
        base: the planner's own belief encoder (its state is kept as it is).
        headings: (K,) candidate headings, radians: a discrete-heading agent's own; 8 evenly spaced
            for a continuous-heading one (``SB3Planner.information_headings``).
        n_cells: reading cells of the information's grid (Infotaxis's default, 50).

    ``last_fit`` (the GMM reward's fit) and ``readings`` (MVG-RDDPG's reading history) are the base's.
    """

    name = "information_state"

    def __init__(self, base: BeliefEncoder, headings, n_cells: int = DEFAULT_N_CELLS):
        self.base = base
        self.headings = np.asarray(headings, dtype=np.float64).reshape(-1)
        if self.headings.size < 1:
            raise ValueError("the information state needs at least one candidate heading")
        self.n_cells = int(n_cells)
        self.belief_dim = base.belief_dim + self.headings.size + 1

    @property
    def last_fit(self):
        """The base encoder's last GMM fit (AttributeError when it fits none, as for the base)."""
        return self.base.last_fit

    @property
    def readings(self):
        return self.base.readings

    @readings.setter
    def readings(self, value) -> None:
        self.base.readings = value

    def reset(self, task: Task) -> None:
        super().reset(task)
        self.base.reset(task)

    def belief_part(self, belief: BeliefView) -> np.ndarray:
        raise TypeError("the information state depends on the position too: call encode(belief, position)")

    def encode(self, belief: BeliefView, position, last_heading: float | None = None) -> np.ndarray:
        """(dim,) float32: [base belief part, K + 1 information values, position]."""
        state = self.base.encode(belief, position, last_heading=last_heading)
        info = information_features(self.task, belief, position, self.headings, self.n_cells)
        return np.concatenate([state[:-2], info.astype(np.float32), state[-2:]])


__all__ = ["InformationState", "evenly_spaced_headings", "information_features"]
