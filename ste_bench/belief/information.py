"""Information measures on the particle belief: entropy, mutual information (paper Eq. IG) and the
entropy of the predictive reading distribution (Entrotaxis).

Notation: particles theta_i = (x_i, y_i, q_i) with normalised weights w_i (i = 1..N); a candidate
sensing position p_k (k = 1..K); C_ik = C(p_k | theta_i) the mean concentration of Eq. 1; the sensor
model of Eq. 2 makes a reading Gaussian, z ~ N(C_ik, sigma_T(C_ik)^2), sigma_T^2 = sigma_env^2 + beta^2 C^2.

Future readings are discretised (the paper's sum over z_hat in Eq. IG), and the discretisation is ONE
convention, shared by every function here and by every consumer (Infotaxis, Entrotaxis, the DRL
rewards): the reading grid of ``belief.reading_grid`` (one grid per decision for all candidates, open
end cells, exact Gaussian cell masses, edges uniform in the variance-stabilised reading, 50 cells by
default; stated in full there).  ``ReadingGrid`` and ``make_grid`` are re-exported here.

Mutual information (Eq. IG) is computed with the identity
    I(p_k) = H(Z_k) - sum_i w_i H(Z_k | theta_i),
    H(Z_k) = -sum_j pbar_kj log pbar_kj,   pbar_kj = sum_i w_i P_ikj,
    H(Z_k | theta_i) = -sum_j P_ikj log P_ikj,
which on the discretised reading equals the paper's literal form -- prior entropy -sum_i w_i log w_i
minus the expected entropy of the reweighted particles w'_i ∝ w_i P_ikj -- exactly (the NumPy twin in
``tests/reference/numpy_information.py`` evaluates the literal form; the tests compare them), but
needs no per-cell posterior pass.  Entropies are in nats.

Entrotaxis (Hutchinson et al. 2018) maximises H(Z_k), the first term, on the same grid.

Legacy reading grid (``reading_grid="legacy"``; an explanatory option, not the default)
    The lab's public code's scores on its 20 values around the current reading, neither H(Z) nor MI:
    stated and computed in ``belief.legacy_grid``.

Layout: this module is the public API (validation, shapes, units); the Numba kernels it calls are in
``belief._information_kernels``, the grid in ``belief.reading_grid``.
"""

from __future__ import annotations

import math

import numpy as np

from .._arrays import readonly_view
from ..sim.plume import PlumeParams
from ..sim.sensor import SensorModel
from ._information_kernels import (
    KERNEL_T_CUT,
    cell_scores_kernel,
    concentrations_kernel,
    entropy_kernel,
    hz_kernel,
    table_scores_kernel,
)
from .reading_grid import (
    DEFAULT_K_SIGMA,
    DEFAULT_N_CELLS,
    DEFAULT_READING_GRID,
    DEFAULT_SPACING,
    READING_GRIDS,
    ReadingGrid,
    make_grid,
    stabilise,
)
from .view import BeliefView

#: Default scoring method ("exact" or "table", see ``cell_scores``) and the table's node density.
DEFAULT_METHOD = "exact"
DEFAULT_NODES_PER_SIGMA = 20.0


def _as_arrays(belief_or_arrays):
    """(x, y, q, w) as contiguous, read-only float64 (N,) arrays from a BeliefView or a 4-tuple.

    Read-only because the kernels are then compiled once for every caller (``_arrays.readonly_view``
    says why that matters under fastmath): a tuple input gives the same bits as the equivalent view.
    """
    if isinstance(belief_or_arrays, BeliefView):
        b = belief_or_arrays
        arrs = (b.x, b.y, b.q, b.weights)
    else:
        try:
            arrs = tuple(belief_or_arrays)
        except TypeError:
            raise TypeError("belief must be a BeliefView or an (x, y, q, weights) tuple of arrays") from None
        if len(arrs) != 4:
            raise ValueError(f"belief arrays must be (x, y, q, weights), got {len(arrs)} arrays")
    x, y, q, w = (readonly_view(np.ascontiguousarray(a, dtype=np.float64)) for a in arrs)
    if x.ndim != 1 or not (x.shape == y.shape == q.shape == w.shape) or x.shape[0] == 0:
        raise ValueError(f"x, y, q, weights must be 1-D of equal non-zero length, got "
                         f"{x.shape}, {y.shape}, {q.shape}, {w.shape}")
    return x, y, q, w


def _as_weights(w) -> np.ndarray:
    w = readonly_view(np.ascontiguousarray(w, dtype=np.float64))
    if w.ndim != 1 or w.shape[0] == 0:
        raise ValueError(f"weights must be 1-D and non-empty, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights must be finite and >= 0")
    if abs(w.sum() - 1.0) > 1e-6:
        raise ValueError(f"weights must sum to 1 (got {w.sum():.9g}); normalise them first")
    return w


def _as_candidates(candidates) -> np.ndarray:
    cand = np.ascontiguousarray(np.asarray(candidates, dtype=np.float64).reshape(-1, 2))
    if not np.all(np.isfinite(cand)):
        raise ValueError("candidate positions must be finite")
    return cand


def belief_entropy(weights) -> float:
    """Shannon entropy -sum_i w_i log w_i of the normalised particle weights, nats (first term of Eq. IG).

    Args:
        weights: (N,) normalised weights (>= 0, summing to 1), or a BeliefView.
    """
    if isinstance(weights, BeliefView):
        weights = weights.weights
    return float(entropy_kernel(_as_weights(weights)))


def predicted_concentrations(belief_or_arrays, candidates, plume: PlumeParams) -> np.ndarray:
    """C_ik = C(p_k | theta_i) of Eq. 1 for every candidate and particle.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays.
        candidates: (K, 2) candidate sensing positions, m.
        plume: the plume parameters the filter assumes.

    Returns:
        (K, N) float64 concentrations.
    """
    x, y, q, _ = _as_arrays(belief_or_arrays)
    cand = _as_candidates(candidates)
    out = np.empty((cand.shape[0], x.shape[0]))
    concentrations_kernel(x, y, q, cand, plume.constants(), out)
    return out


def information_scores(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    grid: ReadingGrid | None = None,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    k_sigma: float = DEFAULT_K_SIGMA,
    spacing: str = DEFAULT_SPACING,
    want_mi: bool = True,
    method: str = DEFAULT_METHOD,
    nodes_per_sigma: float = DEFAULT_NODES_PER_SIGMA,
) -> tuple[np.ndarray, np.ndarray, ReadingGrid]:
    """H(Z_k) and I(p_k) (Eq. IG) for every candidate in one pass; the building block of the others.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays (weights
            normalised).
        candidates: (K, 2) candidate sensing positions, m.
        plume, sensor: the models the filter assumes.
        grid: the decision's reading grid; None builds the default one from the candidates' predicted
            concentrations with ``make_grid(C, sensor, n_cells, k_sigma, spacing)``.
        want_mi: False skips the conditional-entropy term (Entrotaxis needs H(Z) only); the returned
            MI is then all NaN.
        method, nodes_per_sigma: "exact" (default) or "table", see ``cell_scores``.

    Returns:
        (predictive_entropy (K,), mutual_information (K,), grid), entropies in nats.
    """
    if grid is not None and not isinstance(grid, ReadingGrid):
        raise TypeError(f"grid must be a ReadingGrid (see make_grid; the legacy values score with "
                        f"legacy_grid.legacy_candidate_scores), got {type(grid).__name__}")
    x, y, q, w = _as_arrays(belief_or_arrays)
    w = _as_weights(w)
    cand = _as_candidates(candidates)
    conc = np.empty((cand.shape[0], x.shape[0]))
    concentrations_kernel(x, y, q, cand, plume.constants(), conc)
    if grid is None:
        grid = make_grid(conc, sensor, n_cells=n_cells, k_sigma=k_sigma, spacing=spacing)
    hz, hcond = cell_scores(conc, w, sensor, grid, want_mi=want_mi, method=method,
                            nodes_per_sigma=nodes_per_sigma)
    mi = hz - hcond if want_mi else np.full_like(hz, np.nan)
    return hz, mi, grid


def _score_buffers(conc, weights):
    """The kernels' inputs and outputs: (K, N) contiguous float64 ``conc``, checked weights (N,), and
    empty (K,) ``hz`` / ``hcond``; a shape mismatch is a ValueError."""
    conc = np.ascontiguousarray(np.atleast_2d(conc), dtype=np.float64)
    w = _as_weights(weights)
    if conc.ndim != 2 or conc.shape[1] != w.shape[0]:
        raise ValueError(f"conc must be (K, N) with N = {w.shape[0]}, got {conc.shape}")
    return conc, w, np.empty(conc.shape[0]), np.empty(conc.shape[0])


def cell_scores(conc, weights, sensor: SensorModel, grid: ReadingGrid, want_mi: bool = True,
                method: str = DEFAULT_METHOD, nodes_per_sigma: float = DEFAULT_NODES_PER_SIGMA):
    """H(Z_k) and sum_i w_i H(Z_k | theta_i) from precomputed concentrations (for callers that have them).

    Args:
        conc: (K, N) predicted concentrations C_ik.
        weights: (N,) normalised weights.
        sensor: the sensor model (sigma_env, beta).
        grid: the reading grid.
        want_mi: False skips the conditional term (returned as zeros).
        method: "exact" (default: one erfc per particle and edge within 7.5 sigma) or "table" (cell
            probabilities tabulated per decision at nodes uniform in the variance-stabilised reading,
            ``nodes_per_sigma`` nodes per sigma_T, particles interpolated linearly between nodes;
            docs/design.md, section 8, lesson 2).  The table method's MI differs from the exact one
            by ~1e-4 relative (``tests/test_information.py`` measures it); it can then swap two
            candidates whose scores are that close, which is why "exact" stays the default.

    Returns:
        (hz (K,), hcond (K,)) in nats; I = hz - hcond.
    """
    conc, w, hz, hcond = _score_buffers(conc, weights)
    scratch = np.empty(grid.n_cells)
    if method == "exact":
        kernel = cell_scores_kernel if want_mi else hz_kernel
        kernel(conc, w, sensor.sigma_env, sensor.beta, grid.edges, hz, hcond, scratch)
    elif method == "table":
        if not (math.isfinite(nodes_per_sigma) and nodes_per_sigma > 0):
            raise ValueError(f"nodes_per_sigma={nodes_per_sigma!r} must be a finite number > 0")
        g = stabilise(conc, sensor)
        g_lo, g_hi = float(g.min()), float(g.max())
        dg = 1.0 / nodes_per_sigma
        n_nodes = max(int(math.ceil((g_hi - g_lo) / dg)) + 1, 2)
        table = np.empty((n_nodes, grid.n_cells))
        table_scores_kernel(conc, w, sensor.sigma_env, sensor.beta, grid.edges, g_lo, dg, bool(want_mi),
                            table, np.empty(n_nodes), np.empty(n_nodes), scratch, hz, hcond)
    else:
        raise ValueError(f"method={method!r} must be 'exact' or 'table'")
    return hz, hcond


def mutual_information(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    grid: ReadingGrid | None = None,
    **grid_options,
) -> np.ndarray:
    """Mutual information I(p_k) of paper Eq. IG between the source term and one future reading at each
    candidate: the expected reduction of the belief entropy, nats.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays.
        candidates: (K, 2) candidate sensing positions, m.
        plume, sensor: the models the filter assumes.
        grid: the decision's reading grid, or None for the default (``make_grid``; ``grid_options``
            n_cells, k_sigma, spacing and method / nodes_per_sigma are passed on).

    Returns:
        (K,) float64 MI values, 0 <= I <= min(H(w), H(Z)) up to rounding.
    """
    return information_scores(belief_or_arrays, candidates, plume, sensor, grid, **grid_options)[1]


def predictive_entropy(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    grid: ReadingGrid | None = None,
    **grid_options,
) -> np.ndarray:
    """Entropy H(Z_k) of the predictive distribution of one future reading at each candidate
    (Entrotaxis), on the decision's reading grid, nats.

    Arguments as for ``mutual_information``.  Returns (K,) float64, 0 <= H <= log(n_cells).
    """
    return information_scores(belief_or_arrays, candidates, plume, sensor, grid, want_mi=False,
                              **grid_options)[0]


__all__ = [
    "DEFAULT_K_SIGMA",
    "DEFAULT_METHOD",
    "DEFAULT_NODES_PER_SIGMA",
    "DEFAULT_N_CELLS",
    "DEFAULT_READING_GRID",
    "DEFAULT_SPACING",
    "KERNEL_T_CUT",
    "READING_GRIDS",
    "ReadingGrid",
    "belief_entropy",
    "cell_scores",
    "information_scores",
    "make_grid",
    "mutual_information",
    "predicted_concentrations",
    "predictive_entropy",
]
