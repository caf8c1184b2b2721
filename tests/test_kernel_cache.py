"""The information kernels are cached on disk, so the code loaded from Numba's cache must give the same
bits as freshly compiled code (``belief/_information_kernels.py`` says why that needs every callee
inlined).  A cold process (an empty ``NUMBA_CACHE_DIR``: compiles and writes the cache), a warm one
(loads it) and this test process (the repository's own cache) score the same beliefs with the
default planners' kernels (exact scores, H(Z) only, concentrations, entropy) and the legacy rule's
four (``reading_grid = "legacy"``, ``belief/_legacy_grid_kernels.py``); every value must agree
bit for bit.  The rule itself (kernels call only inline functions, no closures) is checked on every
kernel of the module from its source, which costs no compilation."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

SCORE_BELIEFS = textwrap.dedent(
    """
    import sys
    import numpy as np
    from ste_bench.belief.information import belief_entropy, information_scores
    from ste_bench.belief.legacy_grid import legacy_candidate_scores
    from ste_bench.belief.posterior import expected_posterior_trace, one_reading_posteriors
    from ste_bench.sim.plume import PlumeParams
    from ste_bench.sim.sensor import SensorModel

    def score_beliefs(n_beliefs=6, seed=123):
        out = {}
        rng = np.random.default_rng(seed)
        for b in range(n_beliefs):
            n = int(rng.integers(50, 1500))
            arrays = (rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, 5000, n),
                      rng.dirichlet(np.full(n, rng.uniform(0.05, 3))))
            cand = rng.uniform(0, 60, (int(rng.integers(1, 17)), 2))
            plume = PlumeParams(D=float(rng.uniform(1, 15)), tau=float(rng.uniform(100, 1500)),
                                V=float(rng.uniform(0, 5)), chi=float(rng.uniform(0, 6.28)), r_min=0.1)
            sensor = SensorModel(sigma_env=float(rng.choice([0.2, 0.4])), beta=float(rng.choice([0.0, 0.25])))
            for tag, kw in (("exact", {}), ("hz", {"want_mi": False})):
                hz, mi, _ = information_scores(arrays, cand, plume, sensor, **kw)
                out[f"{b}_{tag}_hz"] = hz
                if kw.get("want_mi", True):
                    out[f"{b}_{tag}_mi"] = mi
            out[f"{b}_entropy"] = np.array([belief_entropy(arrays[3])])
            for cell in (0.0, 2.0):
                post = one_reading_posteriors(arrays, cand, plume, sensor, (0.0, 60.0, 0.0, 60.0), cell)
                for name in ("pbar", "mean_x", "trace_cov", "mean_distance", "entropy_bits"):
                    out[f"{b}_posterior{cell}_{name}"] = getattr(post, name)
            out[f"{b}_posterior_trace"] = expected_posterior_trace(arrays, cand, plume, sensor)[0]
            z = float(rng.exponential(2.0))
            for score in ("infotaxis", "entrotaxis"):
                for likelihood in ("suite", "public"):
                    out[f"{b}_legacy_{score}_{likelihood}"] = legacy_candidate_scores(
                        arrays, cand, plume, sensor, z, score, likelihood)[0]
        return out

    if __name__ == "__main__":
        np.savez(sys.argv[1], **score_beliefs())
    """
)


def _score_in_subprocess(script: Path, out: Path, cache_dir: Path) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir), "NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, str(script), str(out)], env=env, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stderr
    with np.load(out) as data:
        return {k: data[k] for k in data.files}


@pytest.mark.slow
def test_cold_warm_and_in_process_kernels_give_the_same_bits(tmp_path):
    script = tmp_path / "score_beliefs.py"
    script.write_text(SCORE_BELIEFS)
    cache = tmp_path / "numba_cache"
    cold = _score_in_subprocess(script, tmp_path / "cold.npz", cache)
    assert any(p.suffix == ".nbi" and "_information_kernels" in p.name for p in cache.rglob("*")), \
        "the cold process wrote no cache for the information kernels"
    warm = _score_in_subprocess(script, tmp_path / "warm.npz", cache)
    namespace: dict = {}
    exec(compile(SCORE_BELIEFS, str(script), "exec"), namespace)  # noqa: S102 - our own test code
    here = namespace["score_beliefs"]()
    assert cold.keys() == warm.keys() == here.keys()
    for key in cold:
        # equal_nan: a posterior mean is NaN where a reading cell has no probability, alike in every process
        assert np.array_equal(cold[key], warm[key], equal_nan=True), f"{key}: the cached kernel differs"
        assert np.array_equal(cold[key], here[key], equal_nan=True), f"{key}: this process's kernel differs"


def _njit_decorator(node: ast.FunctionDef) -> str | None:
    for dec in node.decorator_list:
        text = ast.unparse(dec)
        if text.startswith("njit"):
            return text
    return None


@pytest.mark.parametrize("module, expected", [
    ("_information_kernels", {"cell_scores_kernel", "hz_kernel", "table_scores_kernel"}),
    ("_legacy_grid_kernels", {"legacy_infotaxis_kernel", "legacy_infotaxis_public_kernel", "legacy_entrotaxis_kernel",
                              "legacy_entrotaxis_public_kernel"}),
    ("_posterior_kernels", {"posterior_cells_kernel", "posterior_particles_kernel", "posterior_moments_kernel",
                            "space_aware_cost_kernel"}),
])
def test_every_information_kernel_calls_only_inline_functions_and_none_is_a_closure(module, expected):
    import importlib

    K = importlib.import_module(f"ste_bench.belief.{module}")
    module_names = vars(K)
    tree = ast.parse(Path(K.__file__).read_text())
    kernels = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef) and _njit_decorator(n)}
    assert expected <= kernels.keys()
    nested = [n.name for k in kernels.values() for n in ast.walk(k) if isinstance(n, ast.FunctionDef) and n is not k]
    assert not nested, f"kernels defined inside kernels (closures): {nested}"
    n_dispatcher_calls = 0
    for name, node in kernels.items():
        for call in (c for c in ast.walk(node) if isinstance(c, ast.Call) and isinstance(c.func, ast.Name)):
            target = module_names.get(call.func.id)
            if hasattr(target, "py_func"):  # a Numba dispatcher: it must be inlined at Numba's IR level
                assert target.targetoptions.get("inline") == "always", \
                    f"{name} calls the non-inline kernel {call.func.id}: cached and fresh code would differ"
                n_dispatcher_calls += 1
    assert n_dispatcher_calls > 0, "no kernel calls another kernel: the check above checked nothing"


BELIEF_KERNELS = textwrap.dedent(
    """
    import sys
    import numpy as np
    from ste_bench.belief.dbscan import dbscan
    from ste_bench.belief.gmm import fit_weighted_gmm, gmm_state_vector
    from ste_bench.envs import load_env
    from ste_bench.runner.episode import make_filter, make_task
    from ste_bench.sim.scenario import frozen_eval_scenarios

    def belief_kernels(seed=7):
        out = {}
        env = load_env("env1")
        scenario = frozen_eval_scenarios(env)[3]
        task = make_task(env, scenario)
        pf = make_filter(task, np.random.default_rng(seed))
        rng = np.random.default_rng(seed + 1)
        for t in range(25):  # readings at random points: updates, resamples and MH moves
            pf.update(rng.uniform(0, 60, 2), float(rng.exponential(2.0)) if t % 3 else 0.0)
        b = pf.view()
        out["filter"] = np.concatenate([b.x, b.y, b.q, b.weights, b.mean, b.cov.ravel()])
        fit = fit_weighted_gmm(b.x, b.y, b.q, b.weights, 3, scales=(60.0, 60.0, 5000.0), n_iter=20)
        out["gmm"] = gmm_state_vector(fit)
        pts = np.column_stack([b.x, b.y]) / 60.0
        res = dbscan(pts, 0.05, 5.0, weights=b.weights * len(b.weights))
        out["dbscan"] = np.concatenate([res.labels.astype(float), res.core.astype(float)])
        return out

    if __name__ == "__main__":
        np.savez(sys.argv[1], **belief_kernels())
    """
)


@pytest.mark.slow
def test_the_filter_gmm_and_dbscan_kernels_give_the_same_bits_cold_warm_and_in_process(tmp_path):
    """The learned planners' encoders (GMM, DBSCAN) and the filter's resample-move call other kernels:
    with those callees inlined, a cold process, a warm one and this one agree bit for bit (a cold
    compile of a non-inline callee changed CIG-RL rows in their last digits, and so some outcomes)."""
    script = tmp_path / "belief_kernels.py"
    script.write_text(BELIEF_KERNELS)
    cache = tmp_path / "numba_cache"
    cold = _score_in_subprocess(script, tmp_path / "cold.npz", cache)
    warm = _score_in_subprocess(script, tmp_path / "warm.npz", cache)
    namespace: dict = {}
    exec(compile(BELIEF_KERNELS, str(script), "exec"), namespace)  # noqa: S102 - our own test code
    here = namespace["belief_kernels"]()
    for key in ("filter", "gmm", "dbscan"):
        # equal_nan: a posterior mean is NaN where a reading cell has no probability, alike in every process
        assert np.array_equal(cold[key], warm[key], equal_nan=True), f"{key}: the cached kernel differs"
        assert np.array_equal(cold[key], here[key], equal_nan=True), f"{key}: this process's kernel differs"


def _package_kernels():
    """(module, kernel name, AST node, module namespace) of every njit function of ste_bench."""
    import importlib

    import ste_bench

    root = Path(ste_bench.__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        text = path.read_text()
        if "njit" not in text:
            continue
        parts = path.relative_to(root.parent).with_suffix("").parts
        module = importlib.import_module(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
        names = vars(module)
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef) and hasattr(names.get(node.name), "py_func"):
                yield module.__name__, node.name, node, names


def test_every_kernel_of_the_package_calls_only_inline_kernels():
    """The rule above for every module: a kernel that calls another compiled kernel must have it
    inlined at Numba's IR level (``inline="always"``), else the cached and the fresh machine code differ."""
    offenders, n_calls = [], 0
    for module, name, node, names in _package_kernels():
        for call in (c for c in ast.walk(node) if isinstance(c, ast.Call) and isinstance(c.func, ast.Name)):
            target = names.get(call.func.id)
            if hasattr(target, "py_func") and call.func.id != name:
                n_calls += 1
                if target.targetoptions.get("inline") != "always":
                    offenders.append(f"{module}.{name} calls the non-inline kernel {call.func.id}")
    assert n_calls > 20, f"only {n_calls} kernel-to-kernel calls found: the scan checked little"
    assert offenders == [], "\n".join(offenders)
