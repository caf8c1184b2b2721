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


# ----------------------------------------------------------------------------- all or nothing

def _tree(root: Path) -> dict[str, str]:
    """relative path -> sha256 of every file and "dir" for every folder below ``root``."""
    return {str(p.relative_to(root)): ("dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest())
            for p in sorted(root.rglob("*"))}


def _main(capsys, *args) -> tuple[int, str]:
    rc = relabel_training.main([str(a) for a in args])
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) <= 1 and "Traceback" not in err, err
    return rc, lines[0] if lines else ""


@pytest.mark.parametrize("case", ["no results root", "results root a file", "train dir outside the root",
                                  "train dir missing", "train dir a link"])
def test_a_bad_argument_is_rc_2_in_one_line_and_moves_nothing(suite, tmp_path, capsys, case):
    root, train, _ = suite
    results, target = root, train
    if case == "no results root":
        results = tmp_path / "nope"
    elif case == "results root a file":
        results = tmp_path / "a_file"
        results.write_text("x")
    elif case == "train dir outside the root":
        target = tmp_path / "elsewhere" / "smoke-seed0"
        shutil.copytree(train, target)
    elif case == "train dir missing":
        target = train.parent / "smoke-seed9"
    else:
        target = tmp_path / "link"
        target.symlink_to(train)
    before = _tree(tmp_path)
    rc, line = _main(capsys, target, "mi_x30", "--why", "a test", "--results", results)
    assert rc == 2 and line.startswith("relabel_training: "), line
    assert _tree(tmp_path) == before


def test_a_dot_train_dir_relabels_the_folder_it_names(suite, monkeypatch, capsys):
    root, train, folder = suite
    monkeypatch.chdir(train)
    rc, line = _main(capsys, ".", "mi_x30", "--why", "a test", "--results", root)
    assert rc == 0 and line == ""
    assert (root / "train" / "env1" / "pc_dqn__mi_x30" / "smoke-seed0" / "manifest.json").is_file()
    assert not train.exists() and not folder.exists()


CORRUPT = {
    "move stats": (lambda root, train, folder: root / "move_stats.csv", "folder,csv_sha256\nx,y\n", "move_stats.csv"),
    "results manifest a list": (lambda root, train, folder: folder / "manifest.json", "[1]", "manifest.json"),
    "results manifest truncated": (lambda root, train, folder: folder / "manifest.json", '{"config": {',
                                   "manifest.json"),
    "results manifest without runs": (lambda root, train, folder: folder / "manifest.json", None, "lacks"),
    "training manifest truncated": (lambda root, train, folder: train / "manifest.json", '{"schema', "manifest.json"),
    "training manifest without agent_config": (lambda root, train, folder: train / "manifest.json", None, "lacks"),
}


@pytest.mark.parametrize("case", sorted(CORRUPT))
def test_a_corrupt_input_is_one_line_naming_it_and_moves_nothing(suite, capsys, case):
    root, train, folder = suite
    where, text, expected = CORRUPT[case]
    path = where(root, train, folder)
    if text is None:  # drop a key the relabel rewrites
        data = json.loads(path.read_text())
        data.pop("runs" if "runs" in case else "agent_config")
        text = json.dumps(data)
    path.write_text(text)
    before = _tree(root)
    rc, line = _main(capsys, train, "mi_x30", "--why", "a test", "--results", root)
    assert rc == 1 and expected in line and str(path.parent) in line, line
    assert _tree(root) == before


def test_a_full_disk_while_staging_moves_nothing_and_leaves_no_temporary_file(suite, monkeypatch, capsys):
    root, train, _ = suite
    before = _tree(root)
    real_open = Path.open

    def full(self, *a, **k):
        if self.name.endswith(".relabel-new") and "episodes" in self.name:
            raise OSError(28, "No space left on device", str(self))
        return real_open(self, *a, **k)

    monkeypatch.setattr(Path, "open", full)
    rc, line = _main(capsys, train, "mi_x30", "--why", "a test", "--results", root)
    assert rc == 1 and "No space left on device" in line and "nothing was moved" in line, line
    assert _tree(root) == before


@pytest.mark.parametrize("fail_at", [1, 3, 6, 8])
def test_a_rename_failing_midway_undoes_every_change(suite, monkeypatch, capsys, fail_at):
    root, train, _ = suite
    before = _tree(root)
    real_rename = relabel_training.os.rename
    calls = []

    def flaky(src, dst):
        calls.append(src)
        if len(calls) == fail_at:
            raise OSError(30, "Read-only file system", str(src))
        return real_rename(src, dst)

    monkeypatch.setattr(relabel_training.os, "rename", flaky)
    rc, line = _main(capsys, train, "mi_x30", "--why", "a test", "--results", root)
    assert rc == 1 and "every change was undone" in line, line
    assert _tree(root) == before
