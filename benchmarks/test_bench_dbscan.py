"""DBSCAN of a particle belief (PC-DQN's encoder) against scikit-learn in the same run (N = 2000).

Group (conftest.py convention: one group per operation, ids "[numpy]" / "[numba]"):

* "DBSCAN, 2000 particles": the (x, y) positions of a partly converged belief (three clusters of
  different weight, a flat 20 % tail, filter-like log-normal weights), normalised to the unit square,
  clustered with the ``dbscan`` encoder's defaults (eps 0.05, min_samples 30, sample weights N w_i).
  "[numpy]" is scikit-learn's ``DBSCAN`` (the reference: the NumPy twin ``dbscan_numpy`` is O(N^2) and
  for tests only), "[numba]" the grid kernel ``ste_bench.belief.dbscan.dbscan`` (input checks
  included).  Both give the same labels (asserted).  Target: >= 10x and <= 0.5 ms (scikit-learn
  takes ~10 ms on an idle machine like this one).

Run: ``make bench`` or ``NUMBA_NUM_THREADS=1 .venv/bin/pytest -n 0 benchmarks/test_bench_dbscan.py``.
"""

import numpy as np
import pytest

from ste_bench.belief.dbscan import dbscan

N = 2000
EPS, MIN_SAMPLES = 0.05, 30


def _belief():
    rng = np.random.default_rng(0)
    centres = np.array([[15.0, 15.0], [45.0, 40.0], [25.0, 50.0]])
    k = rng.choice(3, N, p=[0.5, 0.3, 0.2])
    xy = centres[k] + 3.0 * rng.standard_normal((N, 2))
    tail = rng.random(N) < 0.2
    xy[tail] = rng.uniform(0.0, 60.0, (int(tail.sum()), 2))
    w = np.exp(rng.normal(0.0, 1.0, N))
    return xy / 60.0, N * w / w.sum()


def _sklearn(points, weights):
    cluster = pytest.importorskip("sklearn.cluster")
    return cluster.DBSCAN(eps=EPS, min_samples=MIN_SAMPLES).fit(points, sample_weight=weights).labels_


def _numba(points, weights):
    return dbscan(points, EPS, MIN_SAMPLES, weights).labels


IMPLS = {"numpy": _sklearn, "numba": _numba}


@pytest.mark.parametrize("impl", list(IMPLS))
def test_dbscan_belief(benchmark, impl):
    benchmark.group = "DBSCAN, 2000 particles"
    benchmark.extra_info.update(target_ratio=10.0, target_max_s=0.5e-3)
    points, weights = _belief()
    np.testing.assert_array_equal(_numba(points, weights), _sklearn(points, weights))  # and the compile
    labels = benchmark(IMPLS[impl], points, weights)
    assert labels.max() >= 2
