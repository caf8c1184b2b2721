"""The training protocol's name and version (``ste_bench/protocol.py``): recorded by every new training,
read from the agent config of a manifest that predates the record."""

from __future__ import annotations

import json
from pathlib import Path

from ste_bench import protocol

ROOT = Path(__file__).resolve().parents[1]


def test_a_recorded_version_wins_and_an_absent_one_is_read_from_the_agent_config():
    assert protocol.version_of({"protocol": protocol.record()}) == protocol.VERSION == 1
    assert protocol.version_of({"protocol": {"name": "x", "version": 7}, "agent_config": {}}) == 7
    assert protocol.version_of({"agent_config": {"env_rules": {"boundary": "clip"}}}) == 1
    assert protocol.version_of({"agent_config": {"gamma": 0.99}}) == protocol.BEFORE == 0
    assert protocol.version_of(agent_config={"env_rules": {}}) == 1 and protocol.version_of(agent_config={}) == 0


def test_the_committed_trainings_read_as_the_rows_tables_treat_them():
    from ste_bench.report.results_catalog import scan

    versions = {}
    for path in (ROOT / "results" / "train").glob("*/*/*/manifest.json"):
        m = json.loads(path.read_text())
        versions[path.parent.relative_to(ROOT / "results" / "train").as_posix()] = protocol.version_of(m)
    assert set(versions.values()) <= {0, 1} and list(versions.values()).count(1) > 40
    cat = scan(ROOT / "results", ("env1",))
    learned = [f for f in cat.in_env("default", "env1") if f.learned]
    assert learned and any(f.pre_protocol for f in learned) is (0 in versions.values())


def test_a_new_training_records_the_protocol(tmp_path_factory):
    from .drl.smoke import smoke_checkpoint

    manifest = json.loads((smoke_checkpoint(tmp_path_factory, "pc_dqn") / "manifest.json").read_text())
    assert manifest["protocol"] == {"name": protocol.NAME, "version": protocol.VERSION}
