"""Results folders: exact round trip, resume bookkeeping, refusals, --repair keeps a backup."""

import json

import pytest

from ste_bench import load_env
from ste_bench.runner import records
from ste_bench.runner.episode import ROW_COLUMNS, run_episode
from ste_bench.runner.records import ResultsError
from ste_bench.sim.scenario import frozen_eval_scenarios
from tests.planners_for_tests import ConstantHeading

ENV = load_env("env1").replace(n_particles=100, max_steps=5)


@pytest.fixture(scope="module")
def rows():
    """Rows of the planner the folders below are bound to (a row of another planner is another folder's)."""
    return [run_episode(ConstantHeading(), ENV, s) for s in frozen_eval_scenarios(ENV)[:3]]


def _config(**planner_cfg):
    p = ConstantHeading(**planner_cfg)
    return records.resolved_config(ENV, p, planner_cfg, "default", {"kind": "frozen"})


def _record():
    return records.run_record(3, 1)


def _fill(d, rows, config=None):
    records.prepare_run_dir(d, config or _config(), _record())
    with records.RowWriter(d / records.CSV_NAME) as w:
        for r in rows:
            w.write(r)


def test_run_dir_layout(tmp_path):
    assert records.run_dir(tmp_path, "env2", "infotaxis") == tmp_path / "env2" / "infotaxis"
    assert records.run_dir(tmp_path, "env2", "infotaxis", "fast") == tmp_path / "env2" / "infotaxis__fast"


def test_rows_round_trip_bit_for_bit(tmp_path, rows):
    _fill(tmp_path, rows)
    df = records.load_results(tmp_path)
    assert list(df.columns) == list(ROW_COLUMNS)
    for r, (_, back) in zip(rows, df.iterrows(), strict=True):
        for c in ROW_COLUMNS:
            assert back[c] == r[c] or (r[c] != r[c] and back[c] != back[c]), c  # NaN == NaN here
    assert df["success"].dtype == bool and df["steps"].dtype == "int64"


def test_manifest_has_config_and_metadata(tmp_path, rows):
    _fill(tmp_path, rows)
    m = json.loads((tmp_path / records.MANIFEST_NAME).read_text())
    assert m["config"]["env"]["fingerprint"] == ENV.fingerprint()
    assert m["config"]["planner"]["name"] == "constant_heading"
    assert m["config"]["planner"]["class"] == "tests.planners_for_tests:ConstantHeading"
    run = m["runs"][0]
    for key in ("git_commit", "versions", "threads", "started", "command"):
        assert key in run
    assert {"python", "numpy", "numba", "ste_bench"} <= set(run["versions"])


def test_resume_returns_done_ids_and_appends_a_run_record(tmp_path, rows):
    _fill(tmp_path, rows)
    done = records.prepare_run_dir(tmp_path, _config(), _record())
    assert done == {r["scenario_id"] for r in rows}
    m = json.loads((tmp_path / records.MANIFEST_NAME).read_text())
    assert len(m["runs"]) == 2


def test_different_config_is_refused_without_touching_files(tmp_path, rows):
    _fill(tmp_path, rows)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(ResultsError, match=r"different config \(field planner\.config\.heading\).*--out"):
        records.prepare_run_dir(tmp_path, _config(heading=0.0), _record())
    env_changed = records.resolved_config(ENV.replace(max_steps=6), ConstantHeading(), {}, "default",
                                          {"kind": "frozen"})
    with pytest.raises(ResultsError, match="field env"):
        records.prepare_run_dir(tmp_path, env_changed, _record())
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


@pytest.mark.parametrize("damage, message", [
    ("header", "is not a ste-bench episodes file"),
    ("row", "a row does not parse"),
    ("duplicate", "line 5: duplicate scenario_id 0"),
    ("no_manifest", "has no manifest.json beside it"),
])
def test_corrupt_or_foreign_files_are_refused(tmp_path, rows, damage, message):
    _fill(tmp_path, rows)
    csv_path = tmp_path / records.CSV_NAME
    text = csv_path.read_text()
    lines = text.splitlines(keepends=True)
    if damage == "header":
        csv_path.write_text("a,b,c\n" + "".join(lines[1:]))
    elif damage == "row":
        csv_path.write_text(text.replace(",True,", ",maybe,", 1).replace(",False,", ",maybe,", 1))
    elif damage == "duplicate":
        csv_path.write_text(text + lines[1])
    else:
        (tmp_path / records.MANIFEST_NAME).unlink()
    before = csv_path.read_bytes()
    with pytest.raises(ResultsError, match=message) as info:
        records.prepare_run_dir(tmp_path, _config(), _record(), repair=True)
    assert "\n" not in str(info.value)
    assert csv_path.read_bytes() == before


def test_truncated_row_needs_repair_and_repair_keeps_a_backup(tmp_path, rows):
    _fill(tmp_path, rows)
    csv_path = tmp_path / records.CSV_NAME
    full = csv_path.read_bytes()
    cut = full[:-25]  # a kill in the middle of writing the last row
    csv_path.write_bytes(cut)
    with pytest.raises(ResultsError, match="--repair"):
        records.prepare_run_dir(tmp_path, _config(), _record())
    with pytest.raises(ResultsError, match="--repair"):
        records.load_results(tmp_path)
    assert csv_path.read_bytes() == cut
    done = records.prepare_run_dir(tmp_path, _config(), _record(), repair=True)
    assert done == {r["scenario_id"] for r in rows[:-1]}
    backups = list(tmp_path.glob("episodes.csv.bak-*"))
    assert len(backups) == 1 and backups[0].read_bytes() == cut
    assert len(records.load_results(tmp_path)) == len(rows) - 1
    assert csv_path.read_bytes() == full[: full.rfind(b"\n", 0, len(full) - 1) + 1]


def test_load_results_sorts_by_scenario_id(tmp_path, rows):
    _fill(tmp_path, list(reversed(rows)))
    df = records.load_results(tmp_path / records.CSV_NAME)
    assert list(df["scenario_id"]) == sorted(r["scenario_id"] for r in rows)


def test_missing_results_is_a_clear_error(tmp_path):
    with pytest.raises(ResultsError, match="no episodes.csv"):
        records.load_results(tmp_path)


def test_first_difference():
    assert records.first_difference({"a": {"b": 1}}, {"a": {"b": 1}}) is None
    assert records.first_difference({"a": {"b": 1}}, {"a": {"b": 2}}) == "a.b"
    assert records.first_difference({"a": 1}, {"a": 1, "c": 2}) == "c"
