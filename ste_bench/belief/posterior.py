"""The particle belief after one hypothetical reading: its moments and binned position entropy, for
every candidate sensing position and every cell of the decision's reading grid.

Notation as in ``belief.information``: particles theta_i = (x_i, y_i, q_i) with normalised weights
w_i; candidates p_k; the decision's reading grid (``belief.reading_grid``: one grid for all
candidates, open end cells, exact Gaussian cell masses, 50 cells by default); P_ikj the probability
that particle i's reading at p_k falls in cell j (Eq. 2's Gaussian sensor model).  A reading in cell j
at p_k reweights the belief to

    w'_i = w_i P_ikj / pbar_kj,   pbar_kj = sum_i w_i P_ikj   (the predictive probability of cell j),

the Bayes update the filter would make, before its resampling and move (a one-step look-ahead, as in
Infotaxis).  For each (k, j) with pbar_kj > 0 this module returns, for the posterior w':

* ``mean_x``, ``mean_y``: E'[x], E'[y], m;
* ``trace_cov``: tr Cov'(x, y) = E'[(x - E'x)^2 + (y - E'y)^2], m^2 (the source position's
  uncertainty; q is not part of it);
* ``mean_distance``: E'[||(x, y) - p_k||], m, the expected Euclidean distance from the candidate to
  the source;
* ``entropy_bits``: an entropy of the posterior in bits, H' = -sum_c P'_c log2 P'_c.  With
  ``cell_size`` = 0 (the default of space-aware infotaxis) the c are the particles and P'_c = w'_c:
  the entropy of the posterior's particle weights over (x, y, q), the same entropy whose expected drop
  is Infotaxis's score; with ``cell_size`` > 0 the c are square position cells of that side aligned
  with the area's lower-left corner and P'_c = sum_{i in c} w'_i: the binned (x, y) marginal.

and ``pbar`` itself, (K, J).  Positions are summed relative to the current mean (x_bar, y_bar), so
the variance's E[r^2] - |E r|^2 cancels on numbers of the belief's own size, not of the area's.
Cells with pbar_kj = 0 get NaN statistics (they carry no probability; every expectation over j
weights by pbar).

The kernel (``belief._posterior_kernels``) computes the P_ikj of the exact information kernel and the
sums sum_i w_i P_ikj f_i; the NumPy twin ``tests/reference/numpy_posterior.py`` evaluates each
posterior literally, and the tests compare them on random beliefs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sim.plume import PlumeParams
from ..sim.sensor import SensorModel
from ._posterior_kernels import (
    N_SUMS,
    posterior_cells_kernel,
    posterior_moments_kernel,
    posterior_particles_kernel,
    space_aware_cost_kernel,
)
from .information import _as_arrays, _as_candidates, _as_weights, predicted_concentrations
from .reading_grid import ReadingGrid, make_grid

#: At most this many position cells (an accumulator of this many doubles per decision: 32 MB).
MAX_POSITION_CELLS = 4_000_000


@dataclass(frozen=True)
class Posteriors:
    """The one-reading posteriors of every (candidate, reading cell) pair (module docstring).

    Attributes:
        pbar: (K, J) predictive probability of each reading cell at each candidate (rows sum to 1).
        mean_x, mean_y: (K, J) posterior mean position, m.
        trace_cov: (K, J) posterior tr Cov(x, y), m^2.
        mean_distance: (K, J) posterior mean distance from the candidate to the source, m.
        entropy_bits: (K, J) binned position entropy, bits.
        prior_mean: (2,) the current belief's mean position, m.
        prior_trace_cov: the current belief's tr Cov(x, y), m^2.
        grid: the decision's reading grid.
    """

    pbar: np.ndarray
    mean_x: np.ndarray
    mean_y: np.ndarray
    trace_cov: np.ndarray
    mean_distance: np.ndarray
    entropy_bits: np.ndarray
    prior_mean: np.ndarray
    prior_trace_cov: float
    grid: ReadingGrid


def cell_grid(area, cell_size: float) -> np.ndarray:
    """(5,) float64 (x_min, y_min, cell_size, nx, ny): the square position cells of side ``cell_size``
    (m) covering the area from its lower-left corner, as the kernels take them; cell size 0 (no
    cells: the entropy of the particle weights) gives (x_min, y_min, 0, 0, 0)."""
    if not (isinstance(cell_size, (int, float)) and math.isfinite(cell_size) and cell_size >= 0):
        raise ValueError(f"cell_size={cell_size!r} must be a finite number >= 0 (m)")
    x0, x1, y0, y1 = (float(v) for v in area)
    if cell_size == 0:
        return np.array([x0, y0, 0.0, 0.0, 0.0])
    nx = max(int(math.ceil((x1 - x0) / cell_size)), 1)
    ny = max(int(math.ceil((y1 - y0) / cell_size)), 1)
    if nx * ny > MAX_POSITION_CELLS:
        raise ValueError(f"cell_size={cell_size!r} m makes {nx} x {ny} position cells on the area; use "
                         f"cells of at least {math.sqrt((x1 - x0) * (y1 - y0) / MAX_POSITION_CELLS):.3g} m")
    return np.array([x0, y0, float(cell_size), float(nx), float(ny)])


def spatial_cells(x, y, area, cell_size: float) -> tuple[np.ndarray, int]:
    """Index of each particle's square cell (``cell_grid``), row-major from the lower-left corner;
    particles outside the area count in the nearest border cell (the kernels compute the same index).

    Returns:
        ((N,) int64 cell indices in [0, n_cells), n_cells).
    """
    x0, y0, size, nx, ny = cell_grid(area, cell_size)
    if size == 0:
        raise ValueError("spatial_cells needs a cell_size > 0 (m)")
    nx, ny = int(nx), int(ny)
    ix = np.clip(np.floor((np.asarray(x) - x0) / size), 0, nx - 1).astype(np.int64)
    iy = np.clip(np.floor((np.asarray(y) - y0) / size), 0, ny - 1).astype(np.int64)
    return np.ascontiguousarray(iy * nx + ix), nx * ny


def _prepare(belief_or_arrays, candidates, plume, sensor, grid, grid_options):
    """Checked arrays, the candidates' predictions and the decision's grid; positions relative to the
    belief's mean position (returned too)."""
    x, y, q, w = _as_arrays(belief_or_arrays)
    w = _as_weights(w)
    cand = _as_candidates(candidates)
    conc = predicted_concentrations((x, y, q, w), cand, plume)
    if grid is None:
        grid = make_grid(conc, sensor, **grid_options)
    elif not isinstance(grid, ReadingGrid):
        raise TypeError(f"grid must be a ReadingGrid (see make_grid), got {type(grid).__name__}")
    mean = np.array([w @ x, w @ y])
    return x, y, w, cand, conc, grid, mean, x - mean[0], y - mean[1]


def _stats_sums(x, w, dx, dy, y, cand, conc, grid, sensor, cells):
    """Every sum and the entropy sums: of the particle weights when ``cells`` (``cell_grid``) has cell
    size 0, else of the position cells."""
    sums = np.empty((cand.shape[0], grid.n_cells, N_SUMS))
    ent = np.empty((cand.shape[0], grid.n_cells))
    kernel = posterior_particles_kernel if cells[2] == 0.0 else posterior_cells_kernel
    kernel(conc, w, dx, dy, x, y, cand, cells, sensor.sigma_env, sensor.beta, grid.edges, sums, ent)
    return sums, ent


def one_reading_posteriors(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    area,
    cell_size: float,
    grid: ReadingGrid | None = None,
    **grid_options,
) -> Posteriors:
    """The posterior after one reading in each cell of the decision's grid, at each candidate.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays (weights
            normalised).
        candidates: (K, 2) candidate sensing positions, m.
        plume, sensor: the models the filter assumes.
        area: (x_min, x_max, y_min, y_max), m: where the entropy's position cells lie.
        cell_size: side of the entropy's square position cells, m; 0 for the entropy of the particle
            weights (module docstring, ``entropy_bits``).
        grid: the decision's reading grid; None builds the default from the candidates' predictions
            (``make_grid``; ``grid_options`` n_cells, k_sigma, spacing are passed on).

    Returns:
        ``Posteriors``; every (K, J) array has J = grid.n_cells.
    """
    x, y, w, cand, conc, grid, mean, dx, dy = _prepare(belief_or_arrays, candidates, plume, sensor, grid,
                                                       grid_options)
    sums, ent = _stats_sums(x, w, dx, dy, y, cand, conc, grid, sensor, cell_grid(area, cell_size))
    pbar = sums[..., 0]
    live = pbar > 0.0
    inv = np.where(live, 1.0 / np.where(live, pbar, 1.0), np.nan)
    ex, ey = sums[..., 1] * inv, sums[..., 2] * inv
    trace = np.maximum(sums[..., 3] * inv - ex * ex - ey * ey, 0.0)
    h_nats = np.log(np.where(live, pbar, 1.0)) - ent * inv
    return Posteriors(pbar=pbar, mean_x=ex + mean[0], mean_y=ey + mean[1], trace_cov=trace,
                      mean_distance=sums[..., 4] * inv, entropy_bits=np.maximum(h_nats, 0.0) / math.log(2.0),
                      prior_mean=mean, prior_trace_cov=float(w @ (dx * dx + dy * dy)), grid=grid)


def expected_posterior_trace(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    grid: ReadingGrid | None = None,
    **grid_options,
) -> tuple[np.ndarray, np.ndarray]:
    """E_z[tr Cov(x, y | b'_z)] at each candidate: the expected position uncertainty after one
    reading, m^2, and the current mean position.

    By the law of total variance, E_z[tr Cov'] = tr Cov - sum_j pbar_j |E'_j[(x, y)] - (x_bar, y_bar)|^2
    (the current uncertainty less the spread of the posterior means), so only pbar and the posterior
    means are summed (the kernel's mean-only pass); the twin evaluates sum_j pbar_j tr Cov'_j literally.

    Args:
        as for ``one_reading_posteriors`` (no area, no cell size).

    Returns:
        ((K,) expected posterior trace, m^2; (2,) current mean position, m).
    """
    x, y, w, cand, conc, grid, mean, dx, dy = _prepare(belief_or_arrays, candidates, plume, sensor, grid,
                                                       grid_options)
    sums = np.empty((cand.shape[0], grid.n_cells, N_SUMS))
    ent = np.empty((cand.shape[0], grid.n_cells))
    posterior_moments_kernel(conc, w, dx, dy, x, y, cand, np.zeros(5), sensor.sigma_env, sensor.beta, grid.edges,
                             sums, ent)
    pbar = sums[..., 0]
    spread = (sums[..., 1] ** 2 + sums[..., 2] ** 2) / np.where(pbar > 0.0, pbar, 1.0)
    prior = float(w @ (dx * dx + dy * dy))
    return np.maximum(prior - spread.sum(axis=1), 0.0), mean


def space_aware_costs(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    area,
    cell_size: float,
    step_length: float,
    threshold: float,
    grid: ReadingGrid | None = None,
    **grid_options,
) -> np.ndarray:
    """(K,) space-aware infotaxis' expected cost E_j[J(b'_kj)] (``baselines.space_aware_infotaxis``)
    straight from the kernel's sums: the planner's path, without the (K, J) statistics of
    ``one_reading_posteriors`` (the tests check that both give the same cost)."""
    x, y, w, cand, conc, grid, _, dx, dy = _prepare(belief_or_arrays, candidates, plume, sensor, grid,
                                                    grid_options)
    sums, ent = _stats_sums(x, w, dx, dy, y, cand, conc, grid, sensor, cell_grid(area, cell_size))
    out = np.empty(cand.shape[0])
    space_aware_cost_kernel(sums, ent, float(step_length), float(threshold), out)
    return out


__all__ = ["MAX_POSITION_CELLS", "Posteriors", "cell_grid", "expected_posterior_trace", "one_reading_posteriors",
           "space_aware_costs", "spatial_cells"]
