"""`python -m ste_bench.warm_kernels` (run by `make install`): every planner it drives is registered and
configured as it says, and a run reports one line per planner and the belief kernels."""

from __future__ import annotations

from ste_bench import warm_kernels
from ste_bench.registry import make_planner


def test_every_planner_it_drives_is_registered_and_configured_as_listed():
    for name, config in warm_kernels.PLANNERS:
        planner = make_planner(name, **config)
        assert planner.name == name
        recorded = planner.config()
        assert all(recorded.get(k) == v for k, v in config.items()), (name, config, recorded)


def test_a_run_reports_each_planner_and_the_belief_kernels(capsys):
    assert warm_kernels.main([]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("compiling the Numba kernels")
    assert len(out) == len(warm_kernels.PLANNERS) + 3 and out[-1].startswith("kernels ready in ")
    assert "posteriors, dbscan, gmm" in out[-2]
