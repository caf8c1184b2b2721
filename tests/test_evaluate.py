"""evaluate(): identical files for any worker count, resume after an interruption, Ctrl-C keeps rows."""

import pytest

from ste_bench import load_env
from ste_bench.runner import records
from ste_bench.runner.evaluate import Interrupted, evaluate
from ste_bench.sim.scenario import frozen_eval_scenarios

from .cli_harness import rows_without_timings

ENV = load_env("env1").replace(n_particles=150, max_steps=12)
SCENARIOS = frozen_eval_scenarios(ENV)[:6]
CIRCLER = "tests.planners_for_tests:Circler"


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    res = evaluate(CIRCLER, {}, ENV, SCENARIOS, workers=1, out_dir=out, progress=False)
    return res


def test_layout_and_counts(serial):
    assert serial.run_dir.parts[-2:] == ("env1", "circler")
    assert serial.n_new == 6 and serial.n_skipped == 0
    m = records.read_manifest(serial.run_dir)
    assert m["runs"][-1]["status"] == "complete" and m["runs"][-1]["n_new"] == 6


def test_workers_1_and_2_give_identical_non_timing_columns(serial, tmp_path):
    res = evaluate(CIRCLER, {}, ENV, SCENARIOS, workers=2, out_dir=tmp_path, progress=False)
    assert res.n_new == 6
    a, b = rows_without_timings(serial.run_dir), rows_without_timings(res.run_dir)
    assert a.equals(b)
    # Rows are written in scenario order whatever the worker count.
    ids = [line.split(",")[4] for line in (res.run_dir / "episodes.csv").read_text().splitlines()[1:]]
    assert ids == [str(s.scenario_id) for s in SCENARIOS]
    assert records.read_manifest(res.run_dir)["runs"][-1]["threads"]["NUMBA_NUM_THREADS"] == "1"


def test_resume_runs_only_the_missing_scenarios(serial, tmp_path):
    first = evaluate(CIRCLER, {}, ENV, SCENARIOS[:3], workers=1, out_dir=tmp_path, progress=False)
    assert first.n_new == 3
    second = evaluate(CIRCLER, {}, ENV, SCENARIOS, workers=1, out_dir=tmp_path, progress=False)
    assert second.n_new == 3 and second.n_skipped == 3
    assert rows_without_timings(second.run_dir).equals(rows_without_timings(serial.run_dir))
    again = evaluate(CIRCLER, {}, ENV, SCENARIOS, workers=1, out_dir=tmp_path, progress=False)
    assert again.n_new == 0


def test_ctrl_c_keeps_rows_and_rerun_resumes(serial, tmp_path):
    spec = "tests.planners_for_tests:InterruptAfter"
    with pytest.raises(Interrupted, match="rerun the same command to resume") as info:
        evaluate(spec, {"episodes": 2}, ENV, SCENARIOS, workers=1, out_dir=tmp_path, progress=False)
    d = info.value.run_dir
    assert info.value.n_new == 2 and len(records.load_results(d)) == 2
    assert records.read_manifest(d)["runs"][-1]["status"] == "interrupted"
    # Each rerun of the same command resumes; the fresh planner again lets 2 episodes through.
    with pytest.raises(Interrupted, match="interrupted: 2 new rows kept in .*rerun the same command to resume"):
        evaluate(spec, {"episodes": 2}, ENV, SCENARIOS, workers=1, out_dir=tmp_path, progress=False)
    assert len(records.load_results(d)) == 4
    res = evaluate(spec, {"episodes": 2}, ENV, SCENARIOS, workers=1, out_dir=tmp_path, progress=False)
    assert res.n_new == 2 and res.n_skipped == 4 and len(records.load_results(d)) == 6
    # InterruptAfter is a Circler, so apart from the name the table is Circler's uninterrupted one.
    cols = [c for c in rows_without_timings(d).columns if c != "planner"]
    assert rows_without_timings(d)[cols].equals(rows_without_timings(serial.run_dir)[cols])


def test_bad_arguments_fail_before_writing(tmp_path):
    with pytest.raises(ValueError, match="workers"):
        evaluate(CIRCLER, {}, ENV, SCENARIOS, workers=0, out_dir=tmp_path)
    with pytest.raises(ValueError, match="unknown planner"):
        evaluate("no_such_planner", {}, ENV, SCENARIOS, workers=1, out_dir=tmp_path)
    with pytest.raises(ValueError, match="rejected its config"):
        evaluate("tests.planners_for_tests:ConstantHeading", {"nope": 1}, ENV, SCENARIOS, workers=1,
                 out_dir=tmp_path)
    assert not any(tmp_path.iterdir())


def test_variant_goes_into_folder_and_rows(tmp_path):
    res = evaluate(CIRCLER, {}, ENV, SCENARIOS[:1], workers=1, out_dir=tmp_path, variant="fast",
                   progress=False)
    assert res.run_dir.name == "circler__fast"
    assert list(records.load_results(res.run_dir)["variant"]) == ["fast"]


def test_planner_error_in_a_worker_reaches_the_caller(tmp_path):
    from ste_bench.runner.episode import PlannerError

    env = ENV.replace(convergence_threshold=1e-9)
    with pytest.raises(PlannerError, match="nan_later"):
        evaluate("tests.planners_for_tests:ReturnsNaNLater", {}, env, SCENARIOS[:3], workers=2,
                 out_dir=tmp_path, progress=False)
    d = records.run_dir(tmp_path, "env1", "nan_later")
    assert records.read_manifest(d)["runs"][-1]["status"] == "failed"
    assert len(records.load_results(d)) == 0
