"""The grid DBSCAN kernel (ste_bench.belief.dbscan) against its NumPy twin and scikit-learn.

Labels must be equal, not only equal up to renaming: both number clusters by their lowest-index core
point and give a border point the lowest label among its core neighbours' clusters, which is what
scikit-learn's expansion does (the module docstring says why).  scikit-learn is asked for its KD
tree: its brute-force path (its default under 12 points) computes distances another way, which can
round differently exactly at eps.
"""

import numpy as np
import pytest

from ste_bench.belief.dbscan import dbscan, dbscan_numpy


def _sklearn(points, eps, min_samples, weights=None):
    from sklearn.cluster import DBSCAN  # the dev extra (with pytest): a test dependency, never skipped

    fit = DBSCAN(eps=eps, min_samples=min_samples, algorithm="kd_tree").fit(points, sample_weight=weights)
    core = np.zeros(len(points), bool)
    core[fit.core_sample_indices_] = True
    return fit.labels_, core


def _assert_same(points, eps, min_samples, weights=None, sklearn=True):
    """Kernel == twin (labels, core, count), and == scikit-learn when asked; returns the kernel's result."""
    got = dbscan(points, eps, min_samples, weights)
    ref = dbscan_numpy(points, eps, min_samples, weights)
    np.testing.assert_array_equal(got.labels, ref.labels)
    np.testing.assert_array_equal(got.core, ref.core)
    assert got.n_clusters == ref.n_clusters == (got.labels.max() + 1 if len(got.labels) else 0)
    if sklearn and len(points):
        labels, core = _sklearn(points, eps, min_samples, weights)
        np.testing.assert_array_equal(got.labels, labels)
        np.testing.assert_array_equal(got.core, core)
    return got


def _cloud(rng, n, kind):
    if kind == "uniform":
        return rng.uniform(0.0, 1.0, (n, 2))
    if kind == "blobs":  # a few blobs about eps wide plus a flat tail: many border points
        centres = rng.uniform(0.0, 1.0, (4, 2))
        pts = centres[rng.integers(0, 4, n)] + 0.04 * rng.standard_normal((n, 2))
        tail = rng.random(n) < 0.2
        pts[tail] = rng.uniform(0.0, 1.0, (int(tail.sum()), 2))
        return pts
    if kind == "rounded":  # coordinates on a 0.01 grid: duplicates and many distances near eps
        return np.round(rng.normal(0.5, 0.1, (n, 2)), 2)
    raise ValueError(kind)


@pytest.mark.parametrize("kind", ["uniform", "blobs", "rounded"])
def test_random_clouds_equal_sklearn_and_the_twin(kind):
    rng = np.random.default_rng(["uniform", "blobs", "rounded"].index(kind))
    for _ in range(12):
        n = int(rng.integers(1, 700))
        eps = float(rng.choice([0.01, 0.03, 0.05, 0.1]))
        min_samples = int(rng.integers(1, 25))
        weights = rng.integers(0, 4, n).astype(float) if rng.random() < 0.4 else None
        _assert_same(_cloud(rng, n, kind), eps, min_samples, weights)


def test_real_valued_weights_equal_sklearn():
    # Ties of a weight sum with min_samples have probability 0 here (sums are taken in another order).
    rng = np.random.default_rng(3)
    for _ in range(6):
        pts = _cloud(rng, 600, "blobs")
        weights = rng.lognormal(0.0, 1.0, 600)
        weights *= 600 / weights.sum()  # N w_i, as the encoder clusters a filter's belief
        _assert_same(pts, 0.05, int(rng.integers(5, 40)), weights)


def test_a_belief_sized_cloud_equals_sklearn():
    rng = np.random.default_rng(4)
    _assert_same(_cloud(rng, 2000, "blobs"), 0.05, 30)


def test_empty_input_and_one_point():
    empty = dbscan(np.zeros((0, 2)), 0.1, 3)
    assert empty.labels.shape == (0,) and empty.core.shape == (0,) and empty.n_clusters == 0
    assert dbscan_numpy(np.zeros((0, 2)), 0.1, 3).n_clusters == 0
    one = np.array([[0.3, 0.7]])
    assert _assert_same(one, 0.1, 1).labels.tolist() == [0]  # the point counts itself
    assert _assert_same(one, 0.1, 2).labels.tolist() == [-1]
    assert _assert_same(one, 0.1, 2, weights=[2.0]).labels.tolist() == [0]


def test_all_points_identical():
    pts = np.full((50, 2), 0.25)
    res = _assert_same(pts, 1e-9, 50)
    assert res.n_clusters == 1 and res.core.all()
    res = _assert_same(pts, 1e-9, 51)
    assert res.n_clusters == 0 and (res.labels == -1).all()


def test_a_grid_exactly_eps_apart():
    # Integer coordinates, eps = 1: distances are exact, so eps itself is tested (it counts).  With
    # min_samples = 5 an interior point (itself + 4 at distance 1) is core, an edge point (4) is a
    # border point, a corner (3, and its neighbours are edge points) is noise.
    g = np.arange(6.0)
    pts = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    res = _assert_same(pts, 1.0, 5)
    on_edge = (pts == 0) | (pts == 5)
    corner, inner = on_edge.all(axis=1), ~on_edge.any(axis=1)
    edge = ~corner & ~inner
    assert (res.labels[corner] == -1).all() and (res.labels[edge] == 0).all() and (res.labels[inner] == 0).all()
    assert res.core.tolist() == inner.tolist()
    # A 0.1 grid (inexact binary fractions, distances just above or below eps): the same rounding as
    # scikit-learn's KD tree and the twin.
    for eps in (0.1, 0.2, 0.30000000000000004):
        _assert_same(pts * 0.1, eps, 5)
        _assert_same(pts * 0.1 + 0.7, eps, 3)


def test_a_border_point_between_two_clusters_takes_the_lower_label():
    # Two lines of points 1/8 apart; a bridge point at exactly eps from the end of each: within eps of
    # a core of both clusters, with 3 neighbours itself (not core at min_samples = 5).
    a = np.stack([-np.arange(16) / 8.0, np.zeros(16)], axis=1)
    b = np.stack([2.0 + np.arange(16) / 8.0, np.zeros(16)], axis=1)
    bridge = np.array([[1.0, 0.0]])
    c = a + [100.0, 0.0]  # a third cluster, far away
    for parts, bridge_label in [((a, bridge, b), 0), ((b, bridge, a), 0), ((c, a, bridge, b), 1),
                                ((c, b, a, bridge), 1), ((bridge, c, b, a), 1)]:
        pts = np.vstack(parts)
        res = _assert_same(pts, 1.0, 5)
        i = int(np.flatnonzero((pts == bridge).all(axis=1))[0])
        assert res.n_clusters == len(parts) - 1 and not res.core[i] and res.labels[i] == bridge_label
    # Clusters are numbered by their lowest-index core point.
    res = _assert_same(np.vstack([b, a, bridge]), 1.0, 5)
    assert res.labels[:16].tolist() == [0] * 16 and res.labels[16:32].tolist() == [1] * 16 and res.labels[32] == 0


def test_duplicates_count_like_integer_weights():
    rng = np.random.default_rng(5)
    unique = _cloud(rng, 300, "blobs")
    counts = rng.integers(1, 4, 300)
    dup = np.repeat(unique, counts, axis=0)
    weighted = _assert_same(unique, 0.04, 8, counts.astype(float))
    repeated = _assert_same(dup, 0.04, 8)
    np.testing.assert_array_equal(np.repeat(weighted.core, counts), repeated.core)
    np.testing.assert_array_equal(np.repeat(weighted.labels, counts), repeated.labels)
    # Zero weights: such points count for nothing, yet are core when their neighbours weigh enough.
    w = np.where(rng.random(300) < 0.5, 0.0, 2.0)
    _assert_same(unique, 0.04, 6, w)


def test_sparse_grids_and_tiny_eps():
    rng = np.random.default_rng(6)
    # A grid too large for the dense index (a cell key search instead).
    pts = rng.uniform(0.0, 1e6, (400, 2))
    pts[:200] = pts[0] + rng.normal(0.0, 1.0, (200, 2))
    _assert_same(pts, 1.0, 3)
    # eps so small against the extent that the cell side is capped (2^30 cells per axis).
    pts = np.vstack([rng.uniform(0.0, 1e6, (100, 2)), np.full((5, 2), 3.0), [[3.0, 3.0 + 1e-12]]])
    res = _assert_same(pts, 2e-12, 6)
    assert res.n_clusters == 1 and res.core[100:].all()


@pytest.mark.parametrize("bad, match", [
    ({"points": np.zeros((3, 3))}, "shape"),
    ({"points": np.array([[0.0, np.nan]])}, "finite"),
    ({"eps": 0.0}, "eps"),
    ({"eps": np.inf}, "eps"),
    ({"min_samples": 0}, "min_samples"),
    ({"weights": [1.0, -1.0]}, "weights"),
    ({"weights": [1.0]}, "shape"),
])
@pytest.mark.parametrize("impl", [dbscan, dbscan_numpy])
def test_bad_input_is_refused(bad, match, impl):
    args = {"points": np.zeros((2, 2)), "eps": 0.1, "min_samples": 2, "weights": None, **bad}
    with pytest.raises(ValueError, match=match):
        impl(**args)
