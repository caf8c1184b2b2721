"""Compile every cached Numba kernel once, so the first real use does not pay the compile time.

``make install`` runs ``python -m ste_bench.warm_kernels``.  Why: the kernels are compiled on first call
and cached next to their sources (``_jit.py``, ``cache=True``); in a fresh clone that compile is about
half of the first test run on 2 cores, and under pytest-xdist both workers can compile the same kernel
at once.  Compiling them here, in one process, makes the first test run, the first ``ste-bench run`` and
the first training as fast as later ones.  Nothing here is kept but Numba's cache files: no results, no
scenarios written; a rerun with a warm cache takes a few seconds.

What it drives (each on small inputs of the types the library passes, float64 C-contiguous):
* the first moves of one frozen env1 scenario for every training-free planner whose decision is a kernel
  (the plume, sensor, particle filter and resampling kernels come with them), with the exact and the
  tabulated information methods and the legacy reading grid under both likelihoods;
* the one-reading posteriors in each of their modes (particle weights, position cells, moments);
* the particle-cloud summaries the learned planners' states use: DBSCAN and the weighted GMM fit.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from .belief.dbscan import dbscan
from .belief.gmm import fit_weighted_gmm
from .belief.posterior import expected_posterior_trace, one_reading_posteriors
from .envs import load_env
from .registry import make_planner
from .runner.episode import warm_up
from .runner.stepper import make_filter, make_task
from .sim.scenario import frozen_eval_scenarios

#: (registry name, config) of each training-free planner run for its kernels.
PLANNERS: tuple[tuple[str, dict], ...] = (
    ("infotaxis", {}),
    ("infotaxis", {"method": "table"}),
    ("infotaxis", {"reading_grid": "legacy"}),
    ("infotaxis", {"reading_grid": "legacy", "legacy_likelihood": "public"}),
    ("entrotaxis", {}),
    ("entrotaxis", {"reading_grid": "legacy"}),
    ("space_aware_infotaxis", {}),
    ("dcee", {}),
    ("head_to_estimate", {}),
)

#: Moves of the scenario each planner makes: enough for a resampling and a non-trivial decision.
MOVES = 6


def _belief_kernels(env, scenario) -> None:
    """The posteriors and cloud summaries on a real belief after a few readings of ``scenario``."""
    task = make_task(env, scenario)
    pf = make_filter(task, np.random.default_rng(0))
    x0, y0 = task.start
    for k in range(3):
        pf.update((x0 + k, y0), 0.5 * k)
    belief = pf.view()
    cand = np.array([[x0 + 1.0, y0], [x0, y0 + 1.0], [x0 - 1.0, y0], [x0, y0 - 1.0]])
    for cell_size in (0.0, 0.5):
        one_reading_posteriors(belief, cand, task.plume, task.sensor, task.area, cell_size)
    expected_posterior_trace(belief, cand, task.plume, task.sensor)
    xy = np.column_stack([belief.x, belief.y])
    dbscan(xy, 2.0, 0.01, belief.weights)
    dbscan(xy, 2.0, 5)
    fit = fit_weighted_gmm(belief.x, belief.y, belief.q, belief.weights, 3, scales=(60.0, 60.0, 10.0))
    fit_weighted_gmm(belief.x, belief.y, belief.q, belief.weights, 3, scales=(60.0, 60.0, 10.0), init=fit)


def warm_kernels(report=print) -> float:
    """Compile (or load from the cache) the kernels listed in the module docstring; returns seconds taken.

    ``report``: called with one line per planner (``None``: quiet).
    """
    t0 = time.perf_counter()
    env = load_env("env1")
    scenario = frozen_eval_scenarios(env)[0]
    for name, config in PLANNERS:
        t = time.perf_counter()
        warm_up(make_planner(name, **config), env, scenario, moves=MOVES)
        if report is not None:
            label = name + "".join(f" {k}={v}" for k, v in config.items())
            report(f"  {label}: {time.perf_counter() - t:.1f} s")
    t = time.perf_counter()
    _belief_kernels(env, scenario)
    if report is not None:
        report(f"  posteriors, dbscan, gmm: {time.perf_counter() - t:.1f} s")
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ste_bench.warm_kernels", description=__doc__.splitlines()[0])
    parser.add_argument("--quiet", action="store_true", help="print only the total")
    args = parser.parse_args(argv)
    print("compiling the Numba kernels into their cache (once per checkout) ...")
    seconds = warm_kernels(report=None if args.quiet else print)
    print(f"kernels ready in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
