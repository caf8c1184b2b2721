"""Belief encoders: turn (belief, agent position) into the fixed-length observation a policy sees.

An encoder is stateful within an episode (the GMM fit is warm-started from the previous step), so the
training environment and the evaluation planner each own one and call ``reset`` at episode start: the
same code builds the observation in training and in evaluation.

Layout contract shared with the curiosity module: the observation is ``[b_t, p_t]`` (paper Eq. 15),
the belief part first (``belief_dim`` values) and the normalised agent position last (2 values).
Extra features (``GMMFeatures``) belong to the belief part: the curiosity module sees them too.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..._arrays import readonly_view
from ...belief.dbscan import dbscan
from ...belief.gmm import GMMFit, fit_weighted_gmm, gmm_state_vector
from ...belief.view import BeliefView
from ...planner import Task


class BeliefEncoder(abc.ABC):
    """Maps a belief and the agent position to a float32 vector in [0, 1]^dim.

    Attributes:
        belief_dim: length of the belief part b_t; the position p_t (2 values) follows it.
    """

    name: str = "encoder"
    belief_dim: int = 0

    @property
    def dim(self) -> int:
        """Observation length: belief_dim + 2."""
        return self.belief_dim + 2

    def reset(self, task: Task) -> None:
        """Start of an episode: forget per-episode state (e.g. the warm start)."""
        self.task = task
        x0, x1, y0, y1 = task.area
        q0, q1 = task.q_prior
        self._offsets = np.array([x0, y0, q0])
        self._scales = np.array([x1 - x0, y1 - y0, q1 - q0])

    def position_part(self, position) -> np.ndarray:
        """(2,) agent position scaled to [0, 1] over the area."""
        return np.clip((np.asarray(position, dtype=np.float64)[:2] - self._offsets[:2]) / self._scales[:2], 0.0, 1.0)

    @abc.abstractmethod
    def belief_part(self, belief: BeliefView) -> np.ndarray:
        """(belief_dim,) features of the belief, each in [0, 1]."""

    def encode(self, belief: BeliefView, position, last_heading: float | None = None) -> np.ndarray:
        """(dim,) float32 observation s_t = [b_t, p_t].

        ``last_heading``: the heading (rad) of the move just taken (None at the start of an episode);
        the training env and the evaluation planner pass it, only encoders that feed it use it.
        """
        b = np.clip(self.belief_part(belief), 0.0, 1.0)
        return np.concatenate([b, self.position_part(position)]).astype(np.float32)


@dataclass(frozen=True)
class GMMFeatures:
    """Optional changes to the GMM state (CIG-RL study arms; all off: the state of Eq. 14-15 as fed so
    far, bit for bit).  Each value is mapped into [0, 1] like the rest of the state.

    Attributes:
        log_std: feed each component std (normalised coordinates) as clip((log10(std) + 4) / 4, 0, 1)
            (std 1e-4 -> 0, 1 -> 1) in place of the linear std.  Why: once the belief concentrates
            the stds fall to 1e-2 .. 1e-3 (the fit's floor), all crammed near 0 on the linear scale
            where the policy can hardly tell a converging belief from a converged one; the log
            spreads them out.
        relative: append (m_x - p_x) / Lx and (m_y - p_y) / Ly, the weighted particle mean (the
            estimate) minus the agent position over the area size, each mapped by (d + 1) / 2.  Why:
            the way to the estimate is a difference the MLP must otherwise learn from two absolute
            positions; given directly, the distance term of Eq. 19 is easy to follow.
        prev_move: append (cos h, sin h) of the previous heading h, each mapped by (v + 1) / 2, and
            (0.5, 0.5) at the start of an episode.  NOT in the paper's state (Eq. 14-15): a labelled
            variant.  Why: the state has no memory of the last move, so a policy cannot keep a
            direction (or avoid reversing it) except through the slow change of the belief.
    """

    log_std: bool = False
    relative: bool = False
    prev_move: bool = False

    #: Log scale of ``log_std``: log10 of the smallest std that is not 0 (maps to 0; std 1 maps to 1).
    LOG_STD_FLOOR: ClassVar[float] = -4.0

    @property
    def extra_dim(self) -> int:
        """Values appended to the belief part (2 for ``relative``, 2 for ``prev_move``)."""
        return 2 * int(self.relative) + 2 * int(self.prev_move)


#: The parameter sets a belief GMM can be fitted over (``fit_belief_gmm``): theta = (x, y, q), or (x, y).
GMM_DIMS: tuple[str, ...] = ("xyq", "xy")


def fit_belief_gmm(belief: BeliefView, n_components: int, scales, offsets, dims: str = "xyq",
                   init: GMMFit | None = None, n_iter: int = 5) -> GMMFit:
    """A weighted GMM of the particle belief, by the one EM kernel (``belief.gmm.fit_weighted_gmm``).

    For other agents too (MVG-RDDPG fits its GMM over the particles' (x, y) only): import this rather
    than writing a second fit.

    Args:
        belief: the particles (N,) x, y (m), q and their weights.
        n_components: L >= 1.
        scales, offsets: (3,) normalisation u = (theta - offsets) / scales, as ``fit_weighted_gmm``
            (``BeliefEncoder.reset`` makes them: the area and the q prior).
        dims: ``"xyq"`` fits theta = (x, y, q) (CIG-RL's Eq. 14); ``"xy"`` fits (x, y) only: q enters as
            the constant 0 with scale 1 and offset 0, so every component's q-mean is exactly 0, its
            q-variance exactly ``reg`` and its q-covariances exactly 0.  The q factor of each component
            density is then the same constant, the responsibilities are those of a 2-D fit, and the
            returned fit's (x, y) block is the 2-D fit (its log-likelihood carries the constant
            -0.5 log(2 pi reg) of the q factor, which cancels in any difference of two fits).
        init: the previous fit (same L, dims and normalisation) to warm-start from; None: cold start.
        n_iter: at most this many EM iterations.

    Returns:
        ``GMMFit`` in normalised coordinates, components heaviest first (see ``fit_weighted_gmm``).
    """
    if dims == "xyq":
        return fit_weighted_gmm(belief.x, belief.y, belief.q, belief.weights, n_components,
                                scales=scales, offsets=offsets, init=init, n_iter=n_iter)
    if dims == "xy":
        sc = np.asarray(scales, dtype=np.float64)
        off = np.asarray(offsets, dtype=np.float64)
        # Read-only like a BeliefView's x and y, so the kernel's compiled signature is the one of "xyq"
        # (a writable q would compile the kernel a second time, ~3 s).
        q = readonly_view(np.zeros(len(belief.weights)))
        return fit_weighted_gmm(belief.x, belief.y, q, belief.weights, n_components, scales=(sc[0], sc[1], 1.0),
                                offsets=(off[0], off[1], 0.0), init=init, n_iter=n_iter)
    raise ValueError(f"dims={dims!r}: choose one of {', '.join(GMM_DIMS)}")


class GMMBeliefEncoder(BeliefEncoder):
    """CIG-RL's state (paper Eq. 14-15): a weighted GMM with ``n_components`` (L = 3) over
    theta = (x, y, q), plus the weighted particle mean m_t, plus the agent position.

    b_t = [for each component l in a consistent order: mean (3), std = sqrt(diag Sigma_l) (3),
    weight pi_l (1)] + m_t (3), all in coordinates normalised to [0, 1] over the area and the q prior
    (so belief_dim = 7 L + 3 = 24 and dim = 26 for L = 3).  The paper feeds the covariance diagonals;
    we feed their square roots (same information, on the scale of the means: a std of 0.3 is a
    variance of 0.09, which an MLP would otherwise see as nearly constant).  Components are ordered by
    weight (``belief.gmm``), which removes label switching between steps.

    The fit is warm-started from the previous step's (5 EM iterations by default), the speed lesson of
    docs/design.md section 8: consecutive beliefs differ by one reading.

    ``features`` (``GMMFeatures``, all off by default) changes the stds to a log scale in place and
    appends, in this order, the estimate relative to the agent (2 values) and the previous heading
    (2 values) to the belief part: belief_dim = 7 L + 3 + features.extra_dim.

    ``dims="xy"`` (``fit_belief_gmm``) fits the mixture over the particles' (x, y) only, q left out (the
    GMM features of MVG-RDDPG and of our GMM IG-RL variant ``gmm_xy``): per component mean (2), std (2),
    weight (1), then the particle mean (x, y): belief_dim = 5 L + 2 + features.extra_dim.

    ``last_fit`` is the ``GMMFit`` of the belief encoded last (None after ``reset``): the training env's
    GMM information gain (``rewards.gmm_information_gain``) reuses it instead of fitting again.
    """

    name = "gmm"

    def __init__(self, n_components: int = 3, n_iter: int = 5, features: GMMFeatures | None = None,
                 dims: str = "xyq"):
        if n_components < 1:
            raise ValueError(f"n_components={n_components} must be >= 1")
        if dims not in GMM_DIMS:
            raise ValueError(f"dims={dims!r}: choose one of {', '.join(GMM_DIMS)}")
        self.n_components = int(n_components)
        self.n_iter = int(n_iter)
        self.features = features if features is not None else GMMFeatures()
        self.dims = dims
        per, mean = (7, 3) if dims == "xyq" else (5, 2)
        self.belief_dim = per * self.n_components + mean + self.features.extra_dim
        self._fit: GMMFit | None = None

    @property
    def last_fit(self) -> GMMFit | None:
        """The GMM fit of the belief encoded last (normalised coordinates); None before the first."""
        return self._fit

    def reset(self, task: Task) -> None:
        super().reset(task)
        self._fit = None

    def belief_part(self, belief: BeliefView) -> np.ndarray:
        fit = fit_belief_gmm(belief, self.n_components, self._scales, self._offsets, self.dims,
                             init=self._fit, n_iter=self.n_iter)
        self._fit = fit
        state = gmm_state_vector(fit).copy()
        L = self.n_components
        for l in range(L):  # variance -> std, in place (layout: mean 3, var 3, weight 1 per component)
            s = 7 * l + 3
            state[s:s + 3] = np.sqrt(np.maximum(state[s:s + 3], 0.0))
            if self.features.log_std:
                floor = GMMFeatures.LOG_STD_FLOOR
                log = np.log10(np.maximum(state[s:s + 3], 10.0 ** floor))
                state[s:s + 3] = np.clip((log - floor) / -floor, 0.0, 1.0)
        mean = (np.asarray(belief.mean) - self._offsets) / self._scales
        if self.dims == "xy":  # keep mean x, y, std x, std y, weight of each component; mean x, y
            keep = np.concatenate([7 * l + np.array([0, 1, 3, 4, 6]) for l in range(L)])
            return np.concatenate([state[keep], mean[:2]])
        return np.concatenate([state, mean])

    def encode(self, belief: BeliefView, position, last_heading: float | None = None) -> np.ndarray:
        """(dim,) float32 observation: the base layout, with the ``features`` appended to the belief
        part (``last_heading`` feeds ``prev_move``; ignored without it)."""
        f = self.features
        if not (f.relative or f.prev_move):
            return super().encode(belief, position)
        parts = [self.belief_part(belief)]
        if f.relative:
            d = (np.asarray(belief.mean[:2], dtype=np.float64) - np.asarray(position, dtype=np.float64)[:2])
            parts.append((d / self._scales[:2] + 1.0) / 2.0)
        if f.prev_move:
            if last_heading is None:
                parts.append(np.array([0.5, 0.5]))
            else:
                h = float(last_heading)
                parts.append((np.array([math.cos(h), math.sin(h)]) + 1.0) / 2.0)
        b = np.clip(np.concatenate(parts), 0.0, 1.0)
        return np.concatenate([b, self.position_part(position)]).astype(np.float32)


class MeanStdEncoder(BeliefEncoder):
    """A light encoder (no GMM): weighted mean and std of (x, y, q), normalised (belief_dim = 6).

    For tests and for planners whose papers use moment features; not the CIG-RL state.
    """

    name = "mean_std"
    belief_dim = 6

    def belief_part(self, belief: BeliefView) -> np.ndarray:
        mean = (np.asarray(belief.mean) - self._offsets) / self._scales
        std = np.sqrt(np.maximum(np.diag(belief.cov), 0.0)) / self._scales
        return np.concatenate([mean, std])


class DBSCANEncoder(BeliefEncoder):
    """PC-DQN's belief state (our reconstruction: the paper's feature list is not public): DBSCAN
    clusters of the particle positions.

    Clustering: the particles' (x, y), normalised over the area (x / Lx, y / Ly; q is not clustered:
    the policy moves in the plane), by ``belief.dbscan`` with radius ``eps`` and sample weights
    N w_i (N particles, w_i the filter's normalised weights).  So a particle counts by its posterior
    weight, and a point is core when the posterior mass within eps is at least ``min_samples`` / N:
    just after a resampling every weight is 1 / N (N w_i = 1) and this is plain DBSCAN over the
    particles, duplicates counting once each; between resamplings a particle the readings have made
    unlikely counts for little, so the clusters follow the posterior rather than the density of an
    outdated particle set.

    b_t = [for each of the ``n_clusters`` (K) heaviest clusters, by weight share descending (ties:
    the lower DBSCAN label, i.e. the lower-index core point): weighted centroid x, y (normalised,
    in [0, 1]), spread, weight share] + [number of clusters, noise share]; zeros for the clusters
    that are missing (a weight share of 0 marks them).  belief_dim = 4 K + 2 (14 for K = 3; dim 16).

    * spread: s = sqrt(var x + var y) of the cluster in normalised units (weighted), fed on a log scale
      clip((log10(s) + 3) / 3, 0, 1) (s = 1e-3, 6 cm on a 60 m area, maps to 0; 1 maps to 1): a
      cluster shrinks from tenths of the area to the filter's floor, and the log keeps those apart
      (the reason of CIG-RL's ``log_std`` arm).  A cluster of one point, or of coincident points, is 0.
    * weight share: the cluster's share of the posterior weight, sum of w_i (sums to 1 with the noise).
    * number of clusters: min(n, 10) / 10 (``COUNT_SCALE``), all clusters, not only the K fed.
    * noise share: the weight of the points DBSCAN calls noise (1 while the belief is still flat).

    Defaults: eps = 0.05 (3 m on env1's 60 m area, 1.5 moves); min_samples = 30: on a flat prior of
    N = 2000 particles an eps-disc holds pi 0.05^2 N = 15.7 on average, so the prior is noise (a
    Poisson count of mean 15.7 reaches 30 with probability ~1e-3) and a region twice as dense as the
    prior is a cluster.  min_samples is in particles (the mass threshold is min_samples / N): with
    fewer particles (the ``smoke`` profile's 300) it asks for more posterior mass.  Stateless within
    an episode (no warm start).
    """

    name = "dbscan"
    #: Cluster counts at or above this map to 1 in the count feature.
    COUNT_SCALE: ClassVar[int] = 10
    #: log10 of the spread that maps to 0 (the spread 1 maps to 1).
    LOG_SPREAD_FLOOR: ClassVar[float] = -3.0

    def __init__(self, n_clusters: int = 3, eps: float = 0.05, min_samples: float = 30.0):
        if isinstance(n_clusters, bool) or not (isinstance(n_clusters, int) and n_clusters >= 1):
            raise ValueError(f"n_clusters={n_clusters!r} must be an integer >= 1")
        if not (isinstance(eps, int | float) and math.isfinite(eps) and eps > 0):
            raise ValueError(f"eps={eps!r} must be a finite number > 0 (normalised units)")
        if not (isinstance(min_samples, int | float) and math.isfinite(min_samples) and min_samples > 0):
            raise ValueError(f"min_samples={min_samples!r} must be a finite number > 0")
        self.n_clusters = int(n_clusters)
        self.eps = float(eps)
        self.min_samples = float(min_samples)
        self.belief_dim = 4 * self.n_clusters + 2

    def _points(self, belief: BeliefView) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = (np.asarray(belief.x) - self._offsets[0]) / self._scales[0]
        v = (np.asarray(belief.y) - self._offsets[1]) / self._scales[1]
        return u, v, np.asarray(belief.weights, dtype=np.float64)

    def _cluster(self, u: np.ndarray, v: np.ndarray, w: np.ndarray):
        return dbscan(np.column_stack([u, v]), self.eps, self.min_samples, weights=w.shape[0] * w)

    def clusters(self, belief: BeliefView):
        """The ``dbscan.DBSCANResult`` of ``belief`` (normalised positions, sample weights N w_i)."""
        return self._cluster(*self._points(belief))

    def belief_part(self, belief: BeliefView) -> np.ndarray:
        u, v, w = self._points(belief)  # once per step: the clustering and the features share them
        res = self._cluster(u, v, w)
        out = np.zeros(self.belief_dim)
        n = res.n_clusters
        member = res.labels >= 0
        lab = res.labels[member]
        wm, um, vm = w[member], u[member], v[member]
        mass = np.bincount(lab, weights=wm, minlength=n)
        count = np.bincount(lab, minlength=n).astype(np.float64)
        # Weighted moments; a cluster of zero weight (possible with zero weights) falls back to equal ones.
        wt = np.where(mass[lab] > 0, wm, 1.0)
        norm = np.bincount(lab, weights=wt, minlength=n)
        cu = np.bincount(lab, weights=wt * um, minlength=n) / np.maximum(norm, 1e-300)
        cv = np.bincount(lab, weights=wt * vm, minlength=n) / np.maximum(norm, 1e-300)
        var = np.bincount(lab, weights=wt * ((um - cu[lab]) ** 2 + (vm - cv[lab]) ** 2), minlength=n)
        spread = np.sqrt(np.maximum(var / np.maximum(norm, 1e-300), 0.0))
        floor = self.LOG_SPREAD_FLOOR
        spread_f = np.clip((np.log10(np.maximum(spread, 10.0 ** floor)) - floor) / -floor, 0.0, 1.0)
        order = np.argsort(-mass, kind="stable")[: self.n_clusters]  # heaviest first, ties by label
        for k, c in enumerate(order):
            if count[c] == 0:
                continue
            out[4 * k:4 * k + 4] = (cu[c], cv[c], spread_f[c], mass[c])
        K = self.n_clusters
        out[4 * K] = min(n, self.COUNT_SCALE) / self.COUNT_SCALE
        out[4 * K + 1] = float(w[~member].sum())
        return out


ENCODERS = {"gmm": GMMBeliefEncoder, "mean_std": MeanStdEncoder, "dbscan": DBSCANEncoder}


def make_encoder(name: str, **kwargs) -> BeliefEncoder:
    """An encoder by name (``gmm``, ``mean_std`` or ``dbscan``)."""
    try:
        return ENCODERS[name](**kwargs)
    except KeyError:
        raise ValueError(f"unknown belief encoder {name!r}: choose one of {', '.join(ENCODERS)}") from None


__all__ = ["BeliefEncoder", "DBSCANEncoder", "GMMBeliefEncoder", "GMMFeatures", "GMM_DIMS", "MeanStdEncoder",
           "fit_belief_gmm", "make_encoder"]
