"""One Infotaxis / Entrotaxis decision (N = 2000 particles, 4 headings, 50 reading cells) against a
vectorised plain-NumPy implementation of the same decision in the same run.

Groups: "infotaxis decision" and "entrotaxis decision"; ids:

* "[numpy]": ``tests.reference.numpy_information.decision_np`` -- candidates, feasibility, the default
  asinh grid (``make_grid_np``), then ``scores_vectorised``: whole-array NumPy over (4 candidates x
  2000 particles x 49 edges) -- Eq. 1 concentrations, the normal CDF through ``erfc_np`` (the
  Numerical Recipes Chebyshev erfc, 28 coefficients, Clenshaw on arrays, relative error ~1e-14; NumPy
  has no erf ufunc and scipy is not a dependency), cell probabilities with open end cells, one einsum
  for p(z) and, for Infotaxis only, the sum_i w_i H(Z | theta_i) term (Entrotaxis skips its logs, as
  the kernel does); no Python loop over particles, edges or cells.  (The literal ``math.erfc`` twins
  stay in tests/reference for the correctness tests; they are not timed here.)
* "[numba]": the planner's default exact kernel; "[numba-table]": the tabulated method.

Targets: >= 10x over NumPy and <= 1 ms.

Groups "infotaxis decision, legacy grid" and "entrotaxis decision, legacy grid":
the same decision with ``reading_grid="legacy"`` (the public code's rule on its 20 values around the
current reading, here z = 1.0) -- "[numpy]": ``tests.reference.numpy_legacy_grid.legacy_decision_np``
(the literal rule: a loop over 4 candidates x 20 values, NumPy across the 2000 particles), "[numba]":
the planner's legacy kernel.  Compare its "[numba]" with the default groups' "[numba]" for the cost of
the grid itself.  Targets: <= 1 ms and >= 4x over its NumPy twin (the twin has no erfc, so it is
cheaper than the default decision's).

Groups "space_aware_infotaxis decision" and "dcee decision": the same decision by the two planners
on the one-reading posteriors (``belief.posterior``) -- "[numpy]": ``tests.reference.numpy_posterior
.decision_np`` (whole-array NumPy over (4 candidates x 2000 particles x 50 cells), the NR erfc, the
binned entropy as one einsum over a one-hot cell matrix), "[numba]": the planner.  Targets: >= 10x over
NumPy, and (second table) a decision within 1.5x of Infotaxis's "[numba]" in the same run.

Run: ``make bench`` or ``NUMBA_NUM_THREADS=1 .venv/bin/pytest -n 0 benchmarks/test_bench_information.py``.
"""

import numpy as np
import pytest

from ste_bench.baselines.entrotaxis import Entrotaxis
from ste_bench.baselines.infotaxis import Infotaxis
from ste_bench.belief.information import make_grid, predicted_concentrations
from ste_bench.belief.view import BeliefView
from ste_bench.planner import Observation, Task
from ste_bench.sim.plume import PlumeParams
from ste_bench.sim.sensor import SensorModel
from tests.reference import numpy_information as ref
from tests.reference import numpy_legacy_grid as legacy_ref

N = 2000


def _setup():
    rng = np.random.default_rng(0)
    task = Task(env_name="bench", area=(0.0, 60.0, 0.0, 60.0), step_length=2.0, max_steps=300,
                success_radius=1.0, plume=PlumeParams(D=5.0, tau=500.0, V=2.0, chi=0.7),
                sensor=SensorModel(0.5, 0.4), n_particles=N, q_prior=(0.0, 5000.0), start=(30.0, 30.0),
                convergence_metric="position_std_m", convergence_threshold=0.1)
    # A partly converged belief (a few steps into an episode): a cloud of a few metres plus a flat tail.
    x = np.r_[rng.normal(36, 4, N // 2), rng.uniform(0, 60, N // 2)]
    y = np.r_[rng.normal(38, 4, N // 2), rng.uniform(0, 60, N // 2)]
    q = rng.uniform(0, 5000, N)
    w = rng.dirichlet(np.ones(N))
    belief = BeliefView(x, y, q, w, np.array([60.0, 60.0, 5000.0]))
    pos = np.array([30.0, 30.0])
    obs = Observation(step=5, position=pos, reading=0.0, positions=pos[None], readings=np.zeros(1),
                      belief=belief)
    return task, obs


@pytest.mark.parametrize("impl", ["numpy", "numba", "numba-table"])
@pytest.mark.parametrize("planner_cls", [Infotaxis, Entrotaxis], ids=["infotaxis", "entrotaxis"])
def test_decision(benchmark, planner_cls, impl):
    task, obs = _setup()
    benchmark.group = f"{planner_cls.name} decision"
    score = "mi" if planner_cls is Infotaxis else "hz"
    expected = ref.decision_np(task, obs, score)
    if impl == "numpy":
        heading = benchmark(ref.decision_np, task, obs, score)
    else:
        planner = planner_cls(method="table" if impl == "numba-table" else "exact")
        planner.reset(task, np.random.default_rng(0))
        planner.act(obs)  # compile outside the timing
        heading = benchmark(planner.act, obs)
    assert heading == pytest.approx(expected)


@pytest.mark.parametrize("impl", ["numpy", "numba"])
@pytest.mark.parametrize("planner_cls", [Infotaxis, Entrotaxis], ids=["infotaxis", "entrotaxis"])
def test_decision_legacy_grid(benchmark, planner_cls, impl):
    task, obs = _setup()
    obs = Observation(step=obs.step, position=obs.position, reading=1.0, positions=obs.positions,
                      readings=np.ones(1), belief=obs.belief)
    benchmark.group = f"{planner_cls.name} decision, legacy grid"
    benchmark.extra_info.update({"target_ratio": 4.0, "target_max_s": 1e-3})
    score = "mi" if planner_cls is Infotaxis else "hz"
    expected = legacy_ref.legacy_decision_np(task, obs, score)
    if impl == "numpy":
        heading = benchmark(legacy_ref.legacy_decision_np, task, obs, score)
    else:
        planner = planner_cls(reading_grid="legacy")
        planner.reset(task, np.random.default_rng(0))
        planner.act(obs)  # compile outside the timing
        heading = benchmark(planner.act, obs)
    assert heading == pytest.approx(expected)


def test_grid_is_the_same_in_both():
    task, obs = _setup()
    b = obs.belief
    cand = np.array([[32.0, 30.0], [30.0, 32.0], [28.0, 30.0], [30.0, 28.0]])
    c = predicted_concentrations(b, cand, task.plume)
    assert np.allclose(make_grid(c, task.sensor).edges, ref.make_grid_np(c, task.sensor), rtol=1e-10)


@pytest.mark.parametrize("impl", ["numpy", "numba"])
@pytest.mark.parametrize("planner_name", ["space_aware_infotaxis", "dcee"])
def test_posterior_decision(benchmark, planner_name, impl):
    from ste_bench.registry import make_planner
    from tests.reference import numpy_posterior as post_ref

    task, obs = _setup()
    benchmark.group = f"{planner_name} decision"
    planner = make_planner(planner_name)
    planner.reset(task, np.random.default_rng(0))
    tag = "sai" if planner_name == "space_aware_infotaxis" else "dcee"
    cell = getattr(planner.cfg, "cell_size", None)
    expected = post_ref.decision_np(task, obs, tag, cell_size=cell)
    benchmark.extra_info["target_ratio"] = 10.0
    if impl == "numpy":
        heading = benchmark(post_ref.decision_np, task, obs, tag, cell_size=cell)
    else:
        benchmark.extra_info["relative_to"] = "infotaxis decision"
        benchmark.extra_info["target_max_relative"] = 1.5
        planner.act(obs)  # compile outside the timing
        heading = benchmark(planner.act, obs)
    assert heading == pytest.approx(expected)
