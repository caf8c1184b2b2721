"""``scripts/relabel_training.py``: a committed training folder and the results folders scored with its
checkpoint get another variant label, and nothing else changes; a relabel to a variant whose config
is not the one the checkpoint trained with, or onto an existing folder, is refused with nothing moved."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import shutil
from pathlib import Path

import pytest

from ste_bench.report.move_stats import MoveStats, read_move_stats, write_move_stats

from .smoke import smoke_checkpoint

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "relabel_training.py"


def _load():
    spec = importlib.util.spec_from_file_location("relabel_training", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


relabel_training = _load()


@pytest.fixture
def suite(tmp_path_factory, tmp_path):
    """A results root with PC-DQN's smoke checkpoint as its default training and one results folder
    (a manifest and two rows naming that checkpoint, as ``ste-bench run`` writes them) plus its
    move-stats line."""
    root = tmp_path / "results"
    train = root / "train" / "env1" / "pc_dqn" / "smoke-seed0"
    shutil.copytree(smoke_checkpoint(tmp_path_factory, "pc_dqn"), train)
    sha = json.loads((train / "manifest.json").read_text())["model_sha256"]
    folder = root / "env1" / "pc_dqn__smoke"
    folder.mkdir(parents=True)
    header = "planner,env,env_version,variant,scenario_id,error_m\n"
    (folder / "episodes.csv").write_text(header + "pc_dqn,env1,1,smoke,0,0.5\npc_dqn,env1,1,smoke,1,1.25\n")
    manifest = {"config": {"env": {"spec": {"name": "env1"}},
                           "planner": {"name": "pc_dqn", "config": {"variant": "default",
                                                                    "checkpoint": {"model_sha256": sha}}},
                           "variant": "smoke"},
                "runs": [{"planner_config_given": {"checkpoint": str(train)}}]}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    digest = hashlib.sha256((folder / "episodes.csv").read_bytes()).hexdigest()
    write_move_stats(root, {"env1/pc_dqn__smoke": MoveStats("env1/pc_dqn__smoke", digest, (0,), (10,), (3,))})
    return root, train, folder


def test_a_relabel_moves_the_folders_and_rewrites_only_the_label(suite):
    root, train, folder = suite
    # PC-DQN's default weights I by 30, so mi_x30 is the same config under another name
    done = relabel_training.relabel(train, "mi_x30", "a test", root, dry_run=False)
    assert len(done) == 2 and not train.exists() and not folder.exists()
    new_train = root / "train" / "env1" / "pc_dqn__mi_x30" / "smoke-seed0"
    new_folder = root / "env1" / "pc_dqn__mi_x30-smoke"
    m = json.loads((new_train / "manifest.json").read_text())
    assert m["variant"] == "mi_x30" and m["relabelled"] == {"from": "default", "to": "mi_x30", "why": "a test"}
    r = json.loads((new_folder / "manifest.json").read_text())
    assert r["config"]["variant"] == "mi_x30-smoke" and r["config"]["planner"]["config"]["variant"] == "mi_x30"
    assert r["runs"][0]["planner_config_given"]["checkpoint"] == str(new_train)
    assert (new_folder / "episodes.csv").read_text() == ("planner,env,env_version,variant,scenario_id,error_m\n"
                                                         "pc_dqn,env1,1,mi_x30-smoke,0,0.5\n"
                                                         "pc_dqn,env1,1,mi_x30-smoke,1,1.25\n")
    stats = read_move_stats(root)
    assert list(stats) == ["env1/pc_dqn__mi_x30-smoke"]
    line = stats["env1/pc_dqn__mi_x30-smoke"]
    assert line.csv_sha256 == hashlib.sha256((new_folder / "episodes.csv").read_bytes()).hexdigest()
    assert (line.pairs, line.reversals) == ((10,), (3,))


def test_a_relabel_to_another_config_is_refused_and_moves_nothing(suite):
    root, train, folder = suite
    before = sorted(p.relative_to(root) for p in root.rglob("*"))
    with pytest.raises(relabel_training.RelabelError, match="information_weight.*relabelling would lie"):
        relabel_training.relabel(train, "mi_x1", "a test", root, dry_run=False)
    assert sorted(p.relative_to(root) for p in root.rglob("*")) == before


def test_a_relabel_onto_an_existing_folder_is_refused(suite):
    root, train, _ = suite
    (root / "env1" / "pc_dqn__mi_x30-smoke").mkdir()
    with pytest.raises(relabel_training.RelabelError, match="exists; move it away first"):
        relabel_training.relabel(train, "mi_x30", "a test", root, dry_run=False)
    assert train.exists()
