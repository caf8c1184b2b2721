"""DBSCAN of 2-D points (particle positions): a grid-based njit kernel with scikit-learn's partition.

``dbscan(points, eps, min_samples, weights=None) -> DBSCANResult(labels, core, n_clusters)`` gives the
labels ``sklearn.cluster.DBSCAN(eps, min_samples=min_samples).fit(points, sample_weight=weights)``
gives, label for label (not only up to renaming), for the Euclidean metric; scikit-learn is never
imported here (it is a test and benchmark dependency only).  ``dbscan_numpy`` is the plain-NumPy twin
(O(N^2) memory and time) the kernel is tested against.

Definitions (scikit-learn's):

* j is a neighbour of i when |p_i - p_j|^2 <= eps^2, computed as dx*dx + dy*dy (dx = x_i - x_j), the
  rule of scikit-learn's KD tree (``rdist`` against ``eps * eps``); i is its own neighbour.
* i is a **core** point when the weight of its neighbours, itself included, is at least ``min_samples``
  (weights all 1 without ``weights``: the neighbour count).
* Clusters are the connected components of core points under the neighbour relation, **numbered in
  order of their lowest-index core point** (cluster 0 holds core point min{i : core}).
* A non-core point with core neighbours (a **border** point) takes the **lowest label** among the
  clusters of its core neighbours; any other point is noise, -1.

Why this is exactly scikit-learn's labelling, border points included: ``dbscan_inner`` starts a new
cluster at the lowest-index core point not yet labelled and runs its depth-first expansion to the end
before the next cluster starts; the expansion pushes every unlabelled neighbour of every core point of
the cluster, so a border point within eps of cores of clusters a < b is labelled during a's expansion
and keeps a.  The order inside one expansion (the neighbour order of the tree) decides nothing.
Where the results can differ: only on floating-point ties, (a) a distance equal to eps up to rounding
computed another way (scikit-learn's brute-force path, taken for fewer than 12 points or with
``algorithm="brute"``, uses |x|^2 - 2 x.y + |y|^2; the KD-tree path, its default from 12 points on,
uses our formula), and (b) a neighbour weight equal to ``min_samples`` up to rounding of a sum of
non-integer weights (sums are taken in another order).  Integer weights sum exactly.  Unlike
scikit-learn, negative weights are refused (the early exits below need sums that only grow).

Algorithm (grid DBSCAN, Gunawan's cells; all steps O(N) for a fixed point density, none O(N^2)):

* Cells of side s = eps / sqrt(2) (so a cell's diagonal is eps), keyed by (floor((x - x_min) / s),
  floor((y - y_min) / s)); points sorted by cell (stable).  Points within eps lie in cells at most 2
  apart per axis: each cell looks at the 5 x 5 block around it.  (Cells of side eps with a 3 x 3
  block would be as correct, but a converged belief puts all N particles in one or a few cells, and
  those cells would then need N^2 distance tests; with side eps / sqrt(2) a cell is itself within eps
  and needs none.)  Where eps is so small that a side of eps / sqrt(2) would give more than 2^30
  cells per axis, the side grows to extent / 2^30 (a longer side only widens what the 5 x 5 block
  covers; cells are then no longer compact, which the box tests below handle).
* Exactness does not rest on the geometry: every shortcut uses the bounding box of a cell's points,
  whose bounds are themselves point coordinates, and rounding is monotone, so the lower / upper bound
  dx_lo^2 + dy_lo^2 (dx_hi^2 + dy_hi^2) computed from the box is <= (>=) the d^2 computed for every
  pair; a shortcut applies only where the bound decides the test for all pairs.  A cell is
  **compact** when its box diagonal passes the test (every pair in it is a neighbour pair; true for
  all cells of side eps / sqrt(2) up to rounding).
* Core points: a compact cell of weight >= ``min_samples`` is all core, no distance computed.
  Otherwise each point adds the weight of every neighbouring cell whose box lies within eps of it,
  tests the points of the cells its box only partly reaches, skips the others, and stops as soon as
  the sum reaches ``min_samples`` (weights are >= 0, so the sum only grows).
* Clusters: union-find over core points.  A compact cell's cores are one set; two neighbouring
  cells' cores are joined when their boxes are within eps of each other throughout, or at the first
  pair of cores found within eps (compact cells; a pair of cells already in one set is skipped).
* Labels: each set gets the rank of its lowest original index; border points scan their 5 x 5 block
  for the lowest label of a core within eps.

Speed (``benchmarks/test_bench_dbscan.py``, N = 2000 weighted particles of a partly converged
belief, eps 0.05, min_samples 30): 1.7-1.9 ms against scikit-learn's 46-71 ms, 28-37x, measured with
both cores of the 2-core machine busy with two trainings (the GMM benchmark ran 7.5x slower than its
committed figure in the same run, so about 0.25 ms idle); target <= 0.5 ms and >= 10x.  The kernel
does ~44k distance tests on that belief; a converged belief (all particles within eps) takes ~0.1 ms.
Compiled without ``fastmath`` (``_jit.njit`` overridden): the distance test must not be contracted
into a fused multiply-add, or it would round differently from scikit-learn's and the twin's.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._jit import njit

#: Most cells per axis (sparse grids key a cell by cx * 2^31 + cy in an int64).
_MAX_CELLS = 2**30
_SHIFT = 2**31
_BLOCK = 2  # cells of side eps / sqrt(2): neighbours lie within 2 cells per axis
_BOX_TEST_MIN = 8  # cells with at least this many points are tested by their box first


class DBSCANResult(NamedTuple):
    """What ``dbscan`` returns.

    Attributes:
        labels: (N,) int64 cluster of each point, 0 .. n_clusters - 1 (numbered by lowest-index core
            point), -1 for noise.
        core: (N,) bool, True for core points (scikit-learn's ``core_sample_indices_`` as a mask).
        n_clusters: number of clusters.
    """

    labels: np.ndarray
    core: np.ndarray
    n_clusters: int


def _check(points, eps, min_samples, weights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must be an (N, 2) array, got shape {pts.shape}")
    if not np.isfinite(pts).all():
        raise ValueError("points must be finite (no NaN or inf)")
    if isinstance(eps, bool) or not (isinstance(eps, int | float | np.floating | np.integer)
                                     and math.isfinite(eps) and eps > 0):
        raise ValueError(f"eps={eps!r} must be a finite number > 0")
    if isinstance(min_samples, bool) or not (isinstance(min_samples, int | float | np.floating | np.integer)
                                             and math.isfinite(min_samples) and min_samples > 0):
        raise ValueError(f"min_samples={min_samples!r} must be a finite number > 0")
    n = pts.shape[0]
    if weights is None:
        w = np.ones(n)
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (n,):
            raise ValueError(f"weights must have shape ({n},), got {w.shape}")
        if not (np.isfinite(w).all() and (w >= 0).all()):
            raise ValueError("weights must be finite and >= 0")
    return np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), np.ascontiguousarray(w)


@njit(fastmath=False, inline="always")
def _find(parent, p):
    root = p
    while parent[root] != root:
        root = parent[root]
    while parent[p] != root:  # path compression
        nxt = parent[p]
        parent[p] = root
        p = nxt
    return root


@njit(fastmath=False, inline="always")
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra != rb:
        if ra < rb:
            parent[rb] = ra
        else:
            parent[ra] = rb


@njit(fastmath=False, inline="always")
def _box_d2(x0, x1, y0, y1, u0, u1, v0, v1):
    """Lower and upper bounds of the computed d^2 between a point of box [x0, x1] x [y0, y1] and one of
    box [u0, u1] x [v0, v1] (a point is a box with x0 = x1), exact under monotone rounding."""
    lo_x = 0.0
    if u0 - x1 > lo_x:
        lo_x = u0 - x1
    if x0 - u1 > lo_x:
        lo_x = x0 - u1
    lo_y = 0.0
    if v0 - y1 > lo_y:
        lo_y = v0 - y1
    if y0 - v1 > lo_y:
        lo_y = y0 - v1
    hi_x = u1 - x0
    if x1 - u0 > hi_x:
        hi_x = x1 - u0
    hi_y = v1 - y0
    if y1 - v0 > hi_y:
        hi_y = y1 - v0
    return lo_x * lo_x + lo_y * lo_y, hi_x * hi_x + hi_y * hi_y


@njit(fastmath=False)
def _dbscan_kernel(x, y, w, eps, min_samples, labels, core):
    """Fills ``labels`` (N,) int64 and ``core`` (N,) bool; returns the number of clusters."""
    n = x.shape[0]
    if n == 0:
        return 0
    eps2 = eps * eps
    # ---- grid: cell keys, points sorted by cell -------------------------------------------------
    xmin = x[0]
    xmax = x[0]
    ymin = y[0]
    ymax = y[0]
    for i in range(n):
        xmin = min(xmin, x[i])
        xmax = max(xmax, x[i])
        ymin = min(ymin, y[i])
        ymax = max(ymax, y[i])
    side = eps / math.sqrt(2.0)
    extent = max(xmax - xmin, ymax - ymin)
    if extent / side > _MAX_CELLS:
        side = extent / _MAX_CELLS
    nx = np.int64((xmax - xmin) / side) + 1
    ny = np.int64((ymax - ymin) / side) + 1
    cxs = np.empty(n, np.int64)
    cys = np.empty(n, np.int64)
    for i in range(n):
        cxs[i] = min(np.int64((x[i] - xmin) / side), nx - 1)
        cys[i] = min(np.int64((y[i] - ymin) / side), ny - 1)
    dense = nx * ny <= max(8 * n, 4096)  # a dense grid index: counting sort and O(1) cell lookup
    order = np.empty(n, np.int64)
    ks = np.empty(n, np.int64)
    if dense:
        slot = np.zeros(nx * ny + 1, np.int64)
        for i in range(n):
            slot[cxs[i] * ny + cys[i] + 1] += 1
        for g in range(nx * ny):
            slot[g + 1] += slot[g]
        for i in range(n):  # stable: ascending index inside a cell
            g = cxs[i] * ny + cys[i]
            order[slot[g]] = i
            ks[slot[g]] = g
            slot[g] += 1
    else:
        key = np.empty(n, np.int64)
        for i in range(n):
            key[i] = cxs[i] * _SHIFT + cys[i]
        order = np.argsort(key, kind="mergesort")
        for p in range(n):
            ks[p] = key[order[p]]
    xs = np.empty(n)
    ys = np.empty(n)
    ws = np.empty(n)
    for p in range(n):
        o = order[p]
        xs[p] = x[o]
        ys[p] = y[o]
        ws[p] = w[o]
    # ---- cells: ranges, boxes, weights ------------------------------------------------------------
    start = np.empty(n + 1, np.int64)
    cell_x = np.empty(n, np.int64)
    cell_y = np.empty(n, np.int64)
    ncell = 0
    for p in range(n):
        if p == 0 or ks[p] != ks[p - 1]:
            start[ncell] = p
            cell_x[ncell] = cxs[order[p]]
            cell_y[ncell] = cys[order[p]]
            ncell += 1
    start[ncell] = n
    bx0 = np.empty(ncell)
    bx1 = np.empty(ncell)
    by0 = np.empty(ncell)
    by1 = np.empty(ncell)
    wsum = np.zeros(ncell)
    compact = np.zeros(ncell, np.bool_)
    cell_of = np.empty(n, np.int64)
    for c in range(ncell):
        s = start[c]
        lx = hx = xs[s]
        ly = hy = ys[s]
        ww = 0.0
        for p in range(s, start[c + 1]):
            lx = min(lx, xs[p])
            hx = max(hx, xs[p])
            ly = min(ly, ys[p])
            hy = max(hy, ys[p])
            ww += ws[p]
            cell_of[p] = c
        bx0[c], bx1[c], by0[c], by1[c], wsum[c] = lx, hx, ly, hy, ww
        dx = hx - lx
        dy = hy - ly
        compact[c] = dx * dx + dy * dy <= eps2
    # ---- neighbour cells: the 5 x 5 block (the dense grid lists them ring by ring) -----------------
    width = 2 * _BLOCK + 1
    nbr = np.empty((ncell, width * width), np.int64)
    nnbr = np.zeros(ncell, np.int64)
    if dense:
        cell_at = np.full(nx * ny, -1, np.int64)
        for c in range(ncell):
            cell_at[cell_x[c] * ny + cell_y[c]] = c
        for c in range(ncell):
            m = 0
            for r in range(_BLOCK + 1):  # rings around the cell, nearest first: early exits come sooner
                for gx in range(max(cell_x[c] - r, 0), min(cell_x[c] + r + 1, nx)):
                    edge = gx == cell_x[c] - r or gx == cell_x[c] + r
                    step = 1 if edge or r == 0 else 2 * r
                    for gy in range(cell_y[c] - r, cell_y[c] + r + 1, step):
                        if 0 <= gy < ny:
                            b = cell_at[gx * ny + gy]
                            if b >= 0:
                                nbr[c, m] = b
                                m += 1
            nnbr[c] = m
    else:  # cells sorted by (cx, cy): one binary search per column of the block
        cell_key = np.empty(ncell, np.int64)
        for c in range(ncell):
            cell_key[c] = cell_x[c] * _SHIFT + cell_y[c]
        for c in range(ncell):
            m = 0
            for gx in range(max(cell_x[c] - _BLOCK, 0), cell_x[c] + _BLOCK + 1):
                lo = gx * _SHIFT + max(cell_y[c] - _BLOCK, 0)
                hi = gx * _SHIFT + cell_y[c] + _BLOCK
                b = np.searchsorted(cell_key, lo)
                while b < ncell and cell_key[b] <= hi:
                    nbr[c, m] = b
                    m += 1
                    b += 1
            nnbr[c] = m
    # ---- core points ------------------------------------------------------------------------------
    core_s = np.zeros(n, np.bool_)
    for c in range(ncell):
        if compact[c] and wsum[c] >= min_samples:
            for p in range(start[c], start[c + 1]):
                core_s[p] = True
            continue
        reach = 0.0  # the most any point of c can gather: the cells whose box comes within eps of c's
        for t in range(nnbr[c]):
            b = nbr[c, t]
            lo2, hi2 = _box_d2(bx0[c], bx1[c], by0[c], by1[c], bx0[b], bx1[b], by0[b], by1[b])
            if lo2 <= eps2:
                reach += wsum[b]
        if reach < min_samples * (1.0 - 1e-9):
            continue
        for p in range(start[c], start[c + 1]):
            px = xs[p]
            py = ys[p]
            acc = 0.0
            for t in range(nnbr[c]):
                b = nbr[c, t]
                s = start[b]
                e = start[b + 1]
                if e - s >= _BOX_TEST_MIN:  # a box test pays off only for a populous cell
                    lo2, hi2 = _box_d2(px, px, py, py, bx0[b], bx1[b], by0[b], by1[b])
                    if lo2 > eps2:
                        continue
                    if hi2 <= eps2:
                        acc += wsum[b]
                        if acc >= min_samples:
                            break
                        continue
                for q in range(s, e):
                    dx = px - xs[q]
                    dy = py - ys[q]
                    if dx * dx + dy * dy <= eps2:
                        acc += ws[q]
                if acc >= min_samples:
                    break
            core_s[p] = acc >= min_samples
    # ---- clusters: union-find over core points ----------------------------------------------------
    parent = np.arange(n)
    first = np.full(ncell, -1, np.int64)  # first core point of each cell
    for c in range(ncell):
        for p in range(start[c], start[c + 1]):
            if not core_s[p]:
                continue
            if first[c] < 0:
                first[c] = p
            if compact[c]:
                parent[p] = first[c]
            else:
                for q in range(start[c], p):
                    if core_s[q] and _find(parent, p) != _find(parent, q):
                        dx = xs[p] - xs[q]
                        dy = ys[p] - ys[q]
                        if dx * dx + dy * dy <= eps2:
                            _union(parent, p, q)
    for c in range(ncell):
        if first[c] < 0:
            continue
        for t in range(nnbr[c]):
            b = nbr[c, t]
            if b <= c or first[b] < 0:
                continue
            lo2, hi2 = _box_d2(bx0[c], bx1[c], by0[c], by1[c], bx0[b], bx1[b], by0[b], by1[b])
            if lo2 > eps2:
                continue
            both = compact[c] and compact[b]
            if both and _find(parent, first[c]) == _find(parent, first[b]):
                continue
            if hi2 <= eps2:  # every pair within eps: all cores of c and b in one set
                for p in range(start[c], start[c + 1]):
                    if core_s[p]:
                        _union(parent, p, first[b])
                for q in range(start[b], start[b + 1]):
                    if core_s[q]:
                        _union(parent, q, first[c])
                continue
            joined = False
            for p in range(start[c], start[c + 1]):
                if not core_s[p]:
                    continue
                for q in range(start[b], start[b + 1]):
                    if not core_s[q] or _find(parent, p) == _find(parent, q):
                        continue
                    dx = xs[p] - xs[q]
                    dy = ys[p] - ys[q]
                    if dx * dx + dy * dy <= eps2:
                        _union(parent, p, q)
                        if both:
                            joined = True
                            break
                if joined:
                    break
    # ---- labels: clusters by lowest original index, border points by lowest label -------------------
    low = np.full(n, n, np.int64)
    for p in range(n):
        if core_s[p]:
            r = _find(parent, p)
            if order[p] < low[r]:
                low[r] = order[p]
    nclu = 0
    for p in range(n):
        if core_s[p] and parent[p] == p:
            nclu += 1
    roots = np.empty(nclu, np.int64)
    lows = np.empty(nclu, np.int64)
    k = 0
    for p in range(n):
        if core_s[p] and parent[p] == p:
            roots[k] = p
            lows[k] = low[p]
            k += 1
    rank = np.argsort(lows)
    root_label = np.full(n, -1, np.int64)
    for k in range(nclu):
        root_label[roots[rank[k]]] = k
    lab_s = np.full(n, -1, np.int64)
    for p in range(n):
        if core_s[p]:
            lab_s[p] = root_label[_find(parent, p)]
    for p in range(n):
        if core_s[p]:
            continue
        c = cell_of[p]
        px = xs[p]
        py = ys[p]
        best = nclu
        for t in range(nnbr[c]):
            b = nbr[c, t]
            if first[b] < 0:
                continue
            if start[b + 1] - start[b] >= _BOX_TEST_MIN:
                lo2, hi2 = _box_d2(px, px, py, py, bx0[b], bx1[b], by0[b], by1[b])
                if lo2 > eps2:
                    continue
                if compact[b] and hi2 <= eps2:  # all its cores are neighbours, and in one cluster
                    best = min(best, lab_s[first[b]])
                    continue
            for q in range(start[b], start[b + 1]):
                if core_s[q] and lab_s[q] < best:
                    dx = px - xs[q]
                    dy = py - ys[q]
                    if dx * dx + dy * dy <= eps2:
                        best = lab_s[q]
        if best < nclu:
            lab_s[p] = best
    for p in range(n):
        labels[order[p]] = lab_s[p]
        core[order[p]] = core_s[p]
    return nclu


def dbscan(points, eps: float, min_samples: float, weights=None) -> DBSCANResult:
    """DBSCAN of (N, 2) ``points`` (the grid kernel; see the module docstring for the exact rules).

    Args:
        points: (N, 2) finite coordinates (N may be 0).
        eps: neighbourhood radius, > 0 (a point at exactly eps is a neighbour).
        min_samples: weight a point's neighbourhood (itself included) needs to be core, > 0; with no
            ``weights`` the number of neighbours (scikit-learn's ``min_samples``).
        weights: (N,) finite weights >= 0 (scikit-learn's ``sample_weight``), or None for all 1.

    Raises:
        ValueError: a bad shape, a non-finite value, eps or min_samples <= 0, a negative weight.
    """
    x, y, w = _check(points, eps, min_samples, weights)
    labels = np.empty(x.shape[0], np.int64)
    core = np.empty(x.shape[0], np.bool_)
    n_clusters = _dbscan_kernel(x, y, w, float(eps), float(min_samples), labels, core)
    return DBSCANResult(labels, core, int(n_clusters))


def dbscan_numpy(points, eps: float, min_samples: float, weights=None) -> DBSCANResult:
    """The plain-NumPy twin of ``dbscan`` (same arguments and rules; O(N^2) memory: tests only)."""
    x, y, w = _check(points, eps, min_samples, weights)
    n = x.shape[0]
    labels = np.full(n, -1, np.int64)
    if n == 0:
        return DBSCANResult(labels, np.zeros(0, bool), 0)
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    adj = dx * dx + dy * dy <= eps * eps
    core = np.where(adj, w[None, :], 0.0).sum(axis=1) >= min_samples
    k = 0
    for i in np.flatnonzero(core):  # ascending: a cluster per unlabelled core point, breadth first
        if labels[i] != -1:
            continue
        labels[i] = k
        frontier = np.array([i])
        while frontier.size:
            reached = adj[frontier].any(axis=0) & core & (labels == -1)
            labels[reached] = k
            frontier = np.flatnonzero(reached)
        k += 1
    border = np.flatnonzero(~core & (adj & core[None, :]).any(axis=1))
    if border.size:
        core_idx = np.flatnonzero(core)
        lab = np.where(adj[np.ix_(border, core_idx)], labels[core_idx][None, :], k)
        labels[border] = lab.min(axis=1)
    return DBSCANResult(labels, core, k)


__all__ = ["DBSCANResult", "dbscan", "dbscan_numpy"]
