"""CIG-RL's learner: one SAC gradient step with the curiosity update (batch 256, FC 256 -> 64, curiosity
on, decoupled sampling): the original two-pass curiosity hook against the one-pass hook IN THE SAME RUN.

Group "SAC + curiosity gradient step" (conftest.py convention; the reference is "[numpy]" there):

* "[numpy]" -- the reference: stable-baselines3's ``SAC.train`` with the original curiosity hook
  (r_a by a no-grad forward, then the curiosity update's own forward over the same batch);
* "[numba-fast]" -- ours: the same ``SAC.train`` (CuriositySAC does not replace it) with the one-pass
  hook.  Both compute the same numbers (tests/drl/test_sac_learner.py).

Target ratio: 1.5x (the update itself is SB3's, so the hook is all that differs).  Single thread
(``torch.set_num_threads(1)``).

Run: ``NUMBA_NUM_THREADS=1 .venv/bin/pytest -n 0 benchmarks/test_bench_learner.py --benchmark-only``.
"""

import pytest

th = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from tests.drl.test_sac_learner import BATCH, build  # noqa: E402

IMPLS = {"numpy": True, "numba-fast": False}  # id -> reference?


@pytest.mark.parametrize("impl", list(IMPLS))
def test_learner_step(benchmark, impl):
    th.set_num_threads(1)
    benchmark.group = "SAC + curiosity gradient step"
    benchmark.extra_info.update(target_ratio=1.5)
    model = build(n=2000, reference=IMPLS[impl])
    for _ in range(20):  # warm-up: Adam states, allocator
        model.train(1, BATCH)
    benchmark.pedantic(model.train, args=(1, BATCH), rounds=60, iterations=5, warmup_rounds=2)
